"""The drive: the desired-angle signal θd a controller receives, made from the trigger points alone.

The paper's Algorithm 1 gives the controller a **staircase**: from trigger k to trigger k + 1 the target is the
angle at trigger k + 1 (:func:`snnctl.motion.target_staircase`). The staircase keeps only *where* the joint
goes next and drops *when* it must be there: the time of the next trigger, which every interpolator through the
same points uses. A controller driven by it cannot know how long a segment is, so it moves every segment of the
same amplitude with the same time course. We measured what that costs (``docs/model.md``, "The drive"): the
best possible such response — a free per-DOF shape h(τ) of the time since the trigger, fitted by least squares
on the very clip it is scored on, each segment starting exactly at its trigger — beats PCHIP on only 29 % of the
257 held-out DOFs and linear on 22 %; with a free shape per amplitude quartile, 55 % and 45 %. The same free
shape of the *fraction* of the segment, h(τ / T), beats them on 90 % and 97 %.

So the interpolant drives give the network the same information as the interpolators: θd is the PCHIP
interpolant through the trigger points (``"pchip"``; ``"linear"`` is the piecewise-linear one), read
``lead`` seconds ahead, so that the controller's own delay (a few tens of milliseconds of spikes and pool
integration) lands it on the trigger at the trigger's time. ``"staircase"`` with lead 0 is Algorithm 1 as
printed; the paper's search (``--search paper``) uses it.

**The default drive, ``"ease"``, learns how the DOF moves between its keys.** Between triggers k and k + 1
(times t_k, t_{k+1}, angles θ_k, θ_{k+1}) it is the cubic Hermite segment

    θd = θ_k + (θ_{k+1} - θ_k) h(τ),  τ = (t - t_k) / (t_{k+1} - t_k),
    h(τ) = (3τ² - 2τ³) + m_out (τ³ - 2τ² + τ) + m_in (τ³ - τ²),

whose tangents ``m_out`` and ``m_in`` are the segment's speed as it leaves key k and as it arrives at key
k + 1, in units of the segment's mean speed: (1, 1) is linear, (0, 0) smoothstep, (0, 1) eases out of the key
only. ``ease`` holds one pair for every segment, ``(m_out, m_in)``, or one for the rising segments (the angle
grows from key to key) and one for the falling ones, ``(m_out, m_in, m_out', m_in')``: a joint need not bend
the way it straightens (gravity helps one and not the other). They are an animator's tangent handles, learned
per DOF: the least-squares fit of the DOF's own motion between all its triggers (:func:`fit_ease`, pooled
over the members of a family), bounded to 0 ≤ m ≤ 3, where every segment is monotone (Fritsch & Carlson
1980), as the motion between turning points is. The controller file keeps them (``ease``), and a controller
that drives another motion keeps its own, as it keeps its scale: transfer never refits them to the new clip.

**Co-articulation** (six numbers: the two pairs and the gains ``(k_out, k_in)``, :func:`segment_tangents`):
each segment's tangents also follow the speed of its neighbours, so that speed carries across a key as it
does in motion with inertia. Fitted by :func:`fit_ease` with ``coarticulated=True`` (a ridge regression
pulled toward linear), it is what the default search fits (``ease="coarticulated"``): on takes the
controllers were not fitted on, that drive beats linear through the same keys on 82 % of the calibration
DOFs, against 63 % for one pair (``docs/model.md``, "Co-articulation"). One pair (``--ease own``) was the
default before; a pair per direction without the gains is ``--ease directional``.

The SNN still makes the motion: θ is the integral of motor-neuron spikes, driven by the error θd − θ through
facilitating, range-adapting synapses, so its velocity is smooth where the drive's has corners (every
trigger for linear and ease, the knots for PCHIP), and it deviates from the drive exactly as the fitted
dynamics make it.

The lead of 0.03 s was chosen on the calibration clips (walk and jump: 0, 0.015, 0.03 and 0.05 s measured;
``docs/model.md``); the search then tunes each controller's lead.

Examples
--------
>>> import numpy as np
>>> from snnctl.motion import Triggers
>>> tr = Triggers(np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 0.0]), np.array([0, 10, 20]))
>>> t = np.array([0.0, 0.5, 1.0, 1.5])
>>> drive_signal(tr, t, "staircase").tolist()
[1.0, 1.0, 0.0, 0.0]
>>> drive_signal(tr, t, "linear").tolist()
[0.0, 0.5, 1.0, 0.5]
>>> drive_signal(tr, t, "linear", lead=0.5).tolist()
[0.5, 1.0, 0.5, 0.0]
>>> drive_signal(tr, t, "ease", ease=(0.0, 0.0)).tolist()  # smoothstep: half-way at mid-segment
[0.0, 0.5, 1.0, 0.5]
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from snnctl.errors import ParameterError

if TYPE_CHECKING:
    from snnctl.motion.triggers import Triggers

__all__ = ["DRIVES", "DEFAULT_DRIVE", "DEFAULT_LEAD", "MAX_LEAD", "EASE_LINEAR", "EASE_RANGE", "COARTICULATION_RANGE",
           "COARTICULATION_RIDGE", "drive_signal", "check_drive", "check_ease", "fit_ease", "ease_interpolant",
           "segment_tangents"]

#: The drive signals, by name: Algorithm 1's staircase, or an interpolant through the same trigger points.
DRIVES = ("staircase", "pchip", "linear", "ease")
#: The default drive (the ``refine`` search's).
DEFAULT_DRIVE = "ease"
#: The ease of a straight line: leave and reach every key at the segment's mean speed.
EASE_LINEAR = (1.0, 1.0)
#: The bounds of each ease tangent: every segment of the interpolant is monotone inside them.
EASE_RANGE = (0.0, 3.0)
#: The bounds of each co-articulation gain (the fifth and sixth numbers of a six-number ease).
COARTICULATION_RANGE = (-1.0, 1.0)
#: How strongly :func:`fit_ease` with ``coarticulated=True`` pulls its six numbers toward linear (ridge weight,
#: relative to the data's own weight; chosen on the calibration pairs of ``validation/carry.py``, docs/model.md).
COARTICULATION_RIDGE = 0.3
#: The largest speed ratio between neighbouring segments that co-articulation reads, as ``log`` (e³ ≈ 20).
_LOG_RATIO_BOUND = 3.0
#: The default lead (s): how far ahead the interpolant is read.
DEFAULT_LEAD = 0.03
#: The largest lead allowed (s).
MAX_LEAD = 0.5


def check_drive(drive: Any, lead: Any) -> tuple[str, float]:
    """``(drive, lead)`` checked: a name in :data:`DRIVES` and a lead from 0 to :data:`MAX_LEAD` seconds.

    Examples
    --------
    >>> check_drive("pchip", 0.03)
    ('pchip', 0.03)
    """
    if drive not in DRIVES:
        raise ParameterError(f"drive {drive!r} is unknown; allowed: {', '.join(DRIVES)}")
    if isinstance(lead, bool) or not isinstance(lead, (int, float)) or not math.isfinite(lead) \
            or not 0.0 <= lead <= MAX_LEAD:
        raise ParameterError(f"lead {lead!r} is out of range; allowed: 0 to {MAX_LEAD} seconds")
    return str(drive), float(lead)


def check_ease(drive: str, ease: Any) -> tuple[float, ...] | None:
    """``ease`` checked for ``drive``: two, four or six numbers for ``"ease"``, ``None`` otherwise.

    Two numbers ``(m_out, m_in)`` ease every segment alike; four ``(m_out, m_in, m_out', m_in')`` ease the
    rising segments (the angle grows from key to key) with the first pair and the falling ones with the second.
    Six add the co-articulation gains ``(k_out, k_in)`` (:func:`segment_tangents`): how much the speed of the
    neighbouring segment carries across the key. Tangents lie in :data:`EASE_RANGE`, gains in
    :data:`COARTICULATION_RANGE`.

    Examples
    --------
    >>> check_ease("ease", [0.5, 1])
    (0.5, 1.0)
    >>> check_ease("ease", (0.5, 1, 0, 0.25))
    (0.5, 1.0, 0.0, 0.25)
    >>> check_ease("ease", (1, 1, 1, 1, 0.25, -0.1))
    (1.0, 1.0, 1.0, 1.0, 0.25, -0.1)
    >>> check_ease("pchip", None) is None
    True
    """
    if drive != "ease":
        if ease is not None:
            raise ParameterError(f"an ease ({ease!r}) belongs to the 'ease' drive only, not to {drive!r}")
        return None
    lo, hi = EASE_RANGE
    klo, khi = COARTICULATION_RANGE
    if (not isinstance(ease, (tuple, list)) or len(ease) not in (2, 4, 6)
            or not all(isinstance(m, (int, float)) and not isinstance(m, bool) and math.isfinite(m) for m in ease)
            or not all(lo <= m <= hi for m in ease[:4]) or not all(klo <= k <= khi for k in ease[4:])):
        raise ParameterError(f"ease {ease!r} is not allowed; allowed: two numbers (leaving, arriving tangent), "
                             f"four (rising segments' pair, falling segments' pair), each from {lo:g} to {hi:g}, "
                             f"or those four and two co-articulation gains from {klo:g} to {khi:g}")
    return tuple(float(m) for m in ease)


def _segments(triggers: Triggers, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each time's segment index k (clipped to the triggers' span) and its fraction τ of that segment."""
    times = np.asarray(triggers.times, dtype=float)
    t = np.clip(t, times[0], times[-1])
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    return k, (t - times[k]) / np.diff(times)[k]


def _log_speed_ratios(times: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per segment k: log(speed of segment k − 1 / speed of k) and log(speed of k + 1 / speed of k), bounded
    by ±:data:`_LOG_RATIO_BOUND`; 0 where a neighbour is missing or a segment does not move."""
    speed = np.abs(np.diff(values)) / np.diff(times)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.log(speed[:-1] / speed[1:]) if len(speed) > 1 else np.zeros(0)
    ratio = np.where(np.isfinite(ratio), np.clip(ratio, -_LOG_RATIO_BOUND, _LOG_RATIO_BOUND), 0.0)
    return np.concatenate([[0.0], ratio]), np.concatenate([-ratio, [0.0]])


def segment_tangents(triggers: Triggers, ease: Any) -> tuple[np.ndarray, np.ndarray]:
    """Each segment's two tangents ``(m_out, m_in)`` under ``ease``, in units of its mean speed.

    With two or four numbers every segment of a direction has the same pair. With six, the last two are the
    **co-articulation** gains: segment k leaves key k with ``m_out + k_out · log(v_{k−1} / v_k)`` and reaches
    key k + 1 with ``m_in + k_in · log(v_{k+1} / v_k)`` (v: a segment's mean speed, the ratio bounded to
    e^±3; the first and last segments have no neighbour there), each tangent then bounded to
    :data:`EASE_RANGE`. With positive gains, a segment that follows a faster one leaves its key faster than a
    straight line would: speed carries across the key, as it does in motion with inertia.

    Examples
    --------
    >>> import numpy as np
    >>> from snnctl.motion import Triggers
    >>> tr = Triggers(np.array([0.0, 0.5, 1.5]), np.array([0.0, 1.0, 0.0]), np.array([0, 5, 15]))
    >>> [m.tolist() for m in segment_tangents(tr, (1.0, 1.0))]
    [[1.0, 1.0], [1.0, 1.0]]
    >>> [np.round(m, 3).tolist() for m in segment_tangents(tr, (1, 1, 1, 1, 0.5, 0.5))]  # v = 2, then 1
    [[1.0, 1.347], [0.653, 1.0]]
    """
    pairs = check_ease("ease", ease)
    assert pairs is not None  # the 'ease' drive's check returns the numbers or raises
    times = np.asarray(triggers.times, dtype=float)
    values = np.asarray(triggers.values, dtype=float)
    falling = np.diff(values) < 0
    m_out = np.where(falling, pairs[2 % len(pairs)], pairs[0])
    m_in = np.where(falling, pairs[3 % len(pairs)], pairs[1])
    if len(pairs) == 6:
        before, after = _log_speed_ratios(times, values)
        m_out = np.clip(m_out + pairs[4] * before, *EASE_RANGE)
        m_in = np.clip(m_in + pairs[5] * after, *EASE_RANGE)
    return m_out, m_in


def ease_interpolant(triggers: Triggers, t: ArrayLike, ease: Any) -> np.ndarray:
    """The ``"ease"`` interpolant through ``triggers`` at times ``t`` (the end values hold outside them).

    A piecewise cubic whose segment k leaves θ_k at ``m_out`` times and reaches θ_{k+1} at ``m_in`` times the
    segment's mean speed (:func:`segment_tangents`).

    Examples
    --------
    >>> import numpy as np
    >>> from snnctl.motion import Triggers
    >>> tr = Triggers(np.array([0.0, 2.0]), np.array([0.0, 1.0]), np.array([0, 2]))
    >>> ease_interpolant(tr, [0.0, 0.5, 1.0, 2.0], (1.0, 1.0)).tolist()
    [0.0, 0.25, 0.5, 1.0]
    """
    pairs = check_ease("ease", ease)
    assert pairs is not None  # the 'ease' drive's check returns the numbers or raises
    times = np.asarray(triggers.times, dtype=float)
    values = np.asarray(triggers.values, dtype=float)
    t = np.asarray(t, dtype=float)
    if len(times) < 2:
        return np.full(t.shape, values[0] if len(values) else np.nan)
    span, rise = np.diff(times), np.diff(values)
    m_out, m_in = segment_tangents(triggers, pairs)
    # h(τ) = a τ³ + b τ² + m_out τ in the local variable s = t - t_k = τ T
    coef = np.vstack([rise * (m_out + m_in - 2.0) / span ** 3, rise * (3.0 - 2.0 * m_out - m_in) / span ** 2,
                      rise * m_out / span, values[:-1]])
    # evaluated as scipy.interpolate.PPoly(coef, times) does, operation for operation (the same values, bit for
    # bit, tests/motion/test_drive_ease.py): importing scipy.interpolate costs more than a whole reconstruction
    x = np.clip(t, times[0], times[-1])
    k = np.clip(np.searchsorted(times, x, side="right") - 1, 0, len(times) - 2)
    s = x - times[k]
    a, b, m, v = coef[:, k]
    return (0.0 + v) + m * s + b * (s * s) + a * (s * s * s)


def fit_ease(tracks: Any, *, directional: bool = False, coarticulated: bool = False) -> tuple[float, ...]:
    """The ease that fits ``tracks`` best: least squares, bounded to :data:`EASE_RANGE`.

    One pair ``(m_out, m_in)`` for every segment, or with ``directional`` four numbers: the rising segments'
    pair, then the falling ones' (:func:`check_ease`; a direction without a segment takes the other's pair).
    With ``coarticulated`` six: those four and the co-articulation gains (:func:`segment_tangents`), fitted as
    a ridge regression pulled toward linear (rising pair 1, falling pair equal to the rising one, gains 0) with
    the weight :data:`COARTICULATION_RIDGE`, so a DOF whose segments say little keeps close to a straight line.
    ``tracks``: ``(triggers, t, reference)`` triples (one per motion; a family pools them), with ``t`` on the
    triggers' clock. Every sample between the first and last trigger counts once. Tracks whose triggers do
    not move get the linear ease.

    Examples
    --------
    >>> import numpy as np
    >>> from snnctl.motion import Triggers
    >>> tr = Triggers(np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 0.0]), np.array([0, 10, 20]))
    >>> t = np.linspace(0.0, 2.0, 201)
    >>> [round(m, 6) for m in fit_ease([(tr, t, ease_interpolant(tr, t, (0.4, 2.0)))])]
    [0.4, 2.0]
    >>> x = ease_interpolant(tr, t, (0.4, 2.0, 0.0, 1.5))
    >>> [round(m, 6) for m in fit_ease([(tr, t, x)], directional=True)]
    [0.4, 2.0, 0.0, 1.5]
    >>> len(fit_ease([(tr, t, x)], coarticulated=True))
    6
    """
    from scipy.optimize import lsq_linear

    rows, rhs = [], []
    for triggers, t, reference in tracks:
        t = np.asarray(t, dtype=float)
        ref = np.asarray(reference, dtype=float)
        times = np.asarray(triggers.times, dtype=float)
        if len(times) < 2:
            continue
        values = np.asarray(triggers.values, dtype=float)
        inside = (t >= times[0]) & (t <= times[-1])
        k, tau = _segments(triggers, t[inside])
        start = values[k]
        rise = np.diff(values)[k]
        pair = np.column_stack([rise * (tau ** 3 - 2 * tau ** 2 + tau), rise * (tau ** 3 - tau ** 2)])
        falling = (rise < 0)[:, None]
        if coarticulated:
            before, after = _log_speed_ratios(times, values)
            rows.append(np.hstack([pair, pair * falling, pair * np.column_stack([before[k], after[k]])]))
        else:
            rows.append(np.hstack([pair * ~falling, pair * falling]))
        rhs.append(ref[inside] - start - rise * (3 * tau ** 2 - 2 * tau ** 3))
    if coarticulated:
        return _fit_coarticulated(rows, rhs)
    linear = (*EASE_LINEAR, *EASE_LINEAR) if directional else EASE_LINEAR
    if not rows:
        return linear
    a, b = np.vstack(rows), np.concatenate(rhs)
    if not directional:  # one pair: the rising and falling columns summed
        a = a[:, :2] + a[:, 2:]
    used = [bool(np.any(a[:, :2])), directional and bool(np.any(a[:, 2:]))]
    if not any(used):
        return linear
    cols = [c for c in range(a.shape[1]) if used[c // 2]]
    m = np.empty(a.shape[1])
    m[cols] = np.clip(lsq_linear(a[:, cols], b, bounds=EASE_RANGE, method="bvls").x, *EASE_RANGE)
    if not directional:
        return float(m[0]), float(m[1])
    if not used[0]:
        m[:2] = m[2:]
    if not used[1]:
        m[2:] = m[:2]
    return float(m[0]), float(m[1]), float(m[2]), float(m[3])


def _fit_coarticulated(rows: list[np.ndarray], rhs: list[np.ndarray]) -> tuple[float, ...]:
    """The six numbers of :func:`fit_ease` with ``coarticulated``: ridge toward linear, then bounded.

    The unknowns are (rising pair, falling pair − rising pair, gains); the ridge weight is
    :data:`COARTICULATION_RIDGE` times the samples' count times the mean squared design entry, so that it means
    the same on any clip length, range and frame rate."""
    linear = (*EASE_LINEAR, *EASE_LINEAR, 0.0, 0.0)
    if not rows:
        return linear
    a, b = np.vstack(rows), np.concatenate(rhs)
    weight = COARTICULATION_RIDGE * len(b) * float(np.mean(a * a))
    if not weight > 0.0:
        return linear
    prior = np.array([1.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    x = np.linalg.solve(a.T @ a + weight * np.eye(6), a.T @ b + weight * prior)
    tangents = np.clip([x[0], x[1], x[0] + x[2], x[1] + x[3]], *EASE_RANGE)
    gains = np.clip(x[4:], *COARTICULATION_RANGE)
    return (*(float(m) for m in tangents), *(float(g) for g in gains))


def drive_signal(triggers: Triggers, t: ArrayLike, drive: str = "staircase", lead: float = 0.0,
                 ease: Any = None) -> np.ndarray:
    """The desired angle θd at times ``t`` (same clock as ``triggers``), read ``lead`` seconds ahead.

    ``"staircase"``: the angle at the next trigger (Algorithm 1); ``"pchip"`` / ``"linear"``: the
    interpolant through the triggers; ``"ease"``: the eased interpolant of ``ease`` (:func:`ease_interpolant`;
    required for it, refused for the others). Before the first trigger and after the last, the end values hold.

    Examples
    --------
    >>> from snnctl.motion.triggers import Triggers
    >>> tr = Triggers([0.0, 1.0, 2.0], [0.0, 1.0, 0.0], [0, 1, 2])
    >>> t = np.array([0.0, 0.5, 1.5])
    >>> drive_signal(tr, t).tolist(), drive_signal(tr, t, "linear").tolist()
    ([1.0, 1.0, 0.0], [0.0, 0.5, 0.5])
    >>> drive_signal(tr, t, "linear", lead=0.25).tolist()
    [0.25, 0.75, 0.25]
    >>> drive_signal(tr, t, "ease")
    Traceback (most recent call last):
    ...
    snnctl.errors.ParameterError: ease None is not allowed; allowed: two numbers (leaving, arriving tangent), four ...
    """
    from snnctl.motion.triggers import target_staircase

    drive, lead = check_drive(drive, lead)
    ease = check_ease(drive, ease)
    t = np.asarray(t, dtype=float) + lead
    if drive == "staircase":
        return target_staircase(triggers, t)
    if drive == "ease":
        return ease_interpolant(triggers, t, ease)
    from snnctl.motion.baselines import linear, pchip

    return pchip(triggers, t) if drive == "pchip" else linear(triggers, t)
