"""Trigger points (Algorithm 1, §3.5) and the target staircase they define.

**Exact (§3.5).** :func:`find_triggers` keeps the start and the end of the
track and every sample where the sign of the forward difference
``values[i + 1] - values[i]`` changes. The sign has three values (−, 0, +), so
a plateau (zero differences) gets a trigger where it starts and one where it
ends, and the staircase holds the plateau's value while the angle holds.

**Robust.** :func:`find_triggers_robust` is for noisy 120 fps motion capture,
where the exact rule fires every few frames on sensor noise. It (1) smooths
the track with a Gaussian of standard deviation ``smooth_s`` seconds
(:func:`scipy.ndimage.gaussian_filter1d`, edges held), (2) finds extrema with
hysteresis: a candidate extremum is confirmed only once the smoothed angle has
moved at least ``h = max(min_excursion * range, min_excursion_rad)`` back from
it (``range`` = max − min of the raw track), and (3) moves each confirmed
extremum to the raw track's extremum within ±2σ, so trigger values are real
samples. Plateaus get one trigger where the extreme value is first reached.

Defaults (``smooth_s=0.01``, ``min_excursion=0.05``, ``min_excursion_rad=
0.5°``) were chosen by measuring on the bundled CMU clip (4 s at 120 fps, 93
DOFs): the exact rule gives a median of 17.5 triggers/s per DOF (up to 51.9/s),
the robust one 2.8/s (up to 9.8/s). On the DeepMimic clips (30 fps, smooth)
every exact extremum whose excursion on both sides is at least twice the
threshold ``h`` is kept within one frame (walk 59/59, run 96/96, walker clips
52-64 of 52-64); see ``docs/motion.md``.

**Choosing by the signal.** :func:`detect_triggers` takes ``mode`` in
:data:`TRIGGER_MODES`: ``"exact"``, ``"robust"`` or ``"auto"``, which calls
:func:`choose_trigger_mode`. That measures the track's noise level as the
*spurious-trigger ratio* (:func:`trigger_noise_ratio`): the number of exact
triggers divided by the number of robust ones, i.e. how many times the sign of
the derivative changes per extremum that survives 10 ms of smoothing and the
minimum excursion. On a clean track every sign change is a real extremum (a
plateau counts twice, its start and end), so the ratio stays near 1-2; sensor
noise adds sign changes every few frames. ``auto`` picks ``"robust"`` when the
ratio exceeds :data:`AUTO_ROBUST_RATIO` (4). Measured per DOF: the bundled and
shared DeepMimic clips (30 and 60.0024 fps) have median ratios 1.1-2.0 and at
most 6 % of DOFs above 4; CMU 01_01 (120 fps) has medians 5.1 (bundled 4 s)
and 8.8 (full clip), 65-89 % of DOFs above 4; a clean synthetic sine has 1.0,
a 17° sine with 0.2° of white noise at 120 fps 5.0-6.7 (five seeds). The decision
depends on the frame *times* only through the smoothing width in seconds, so
60 and 60.0024 fps decide alike.

The target between trigger ``k`` and ``k + 1`` is the angle at trigger
``k + 1``; at and after the last trigger it is the last value (and before the
first, the first value).

Examples
--------
>>> import numpy as np
>>> t = np.linspace(0.0, 1.0, 5)
>>> tr = find_triggers(t, np.array([0.0, 1.0, 2.0, 1.0, 0.0]))
>>> tr.indices.tolist(), tr.values.tolist()
([0, 2, 4], [0.0, 2.0, 0.0])
>>> target_staircase(tr, t).tolist()
[2.0, 2.0, 0.0, 0.0, 0.0]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d

from snnctl.errors import MotionError
from snnctl.motion.resample import check_track

__all__ = [
    "Triggers",
    "find_triggers",
    "find_triggers_robust",
    "detect_triggers",
    "choose_trigger_mode",
    "trigger_noise_ratio",
    "TRIGGER_MODES",
    "AUTO_ROBUST_RATIO",
    "target_staircase",
    "add_trigger",
    "move_trigger",
    "remove_trigger",
    "DEFAULT_SMOOTH_S",
    "DEFAULT_MIN_EXCURSION",
    "DEFAULT_MIN_EXCURSION_RAD",
]

DEFAULT_SMOOTH_S = 0.01
DEFAULT_MIN_EXCURSION = 0.05
DEFAULT_MIN_EXCURSION_RAD = float(np.deg2rad(0.5))


@dataclass(frozen=True, eq=False)
class Triggers:
    """Trigger points of one track.

    Attributes
    ----------
    times : ndarray of float
        Strictly increasing times (s); the first and last are the clip's start and end.
    values : ndarray of float
        The target angle at each trigger (radians).
    indices : ndarray of int
        Frame index each trigger was found at, or -1 for a user-placed or moved trigger.

    Examples
    --------
    >>> tr = Triggers([0.0, 0.5, 1.0], [0.0, 1.0, 0.0], [0, 5, 10])
    >>> len(tr), tr.values.tolist()
    (3, [0.0, 1.0, 0.0])
    >>> Triggers([0.0, 1.0], [1.0, 2.0, 3.0], [0, 1])
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionError: triggers: times, values and indices must have the same length, got 2, 3, 2
    """

    times: np.ndarray
    values: np.ndarray
    indices: np.ndarray

    def __post_init__(self):
        times = np.array(self.times, dtype=float).reshape(-1)
        values = np.array(self.values, dtype=float).reshape(-1)
        indices = np.array(self.indices, dtype=int).reshape(-1)
        if not (times.size == values.size == indices.size):
            raise MotionError(f"triggers: times, values and indices must have the same length, got "
                              f"{times.size}, {values.size}, {indices.size}")
        if times.size < 2:
            raise MotionError("triggers: need at least the start and the end (2 triggers)")
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(values))):
            raise MotionError("triggers: times and values must be finite")
        if np.any(np.diff(times) <= 0):
            k = int(np.argmax(np.diff(times) <= 0)) + 1
            raise MotionError(f"triggers: times must be strictly increasing; trigger {k} at {times[k]!r} s "
                              f"is not after trigger {k - 1} at {times[k - 1]!r} s")
        for name, arr in (("times", times), ("values", values), ("indices", indices)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    def __len__(self):
        return int(self.times.size)


def _check_track(times, values):
    return check_track(times, values, "triggers", one_d=True, min_samples=2)


def _make(times, values, idx):
    idx = np.asarray(idx, dtype=int)
    return Triggers(times[idx], values[idx], idx)


def find_triggers(times: np.ndarray, values: np.ndarray) -> Triggers:
    """Algorithm 1 exactly: start, end and every change of sign of the derivative.

    Parameters
    ----------
    times, values : ndarray, shape (n,)
        Frame times (s, strictly increasing) and the angle track, n >= 2.

    Returns
    -------
    Triggers

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 9)
    >>> tr = find_triggers(t, np.sin(2 * np.pi * t))
    >>> tr.indices.tolist(), tr.values.round(3).tolist()
    ([0, 2, 6, 8], [0.0, 1.0, -1.0, -0.0])
    """
    times, values = _check_track(times, values)
    s = np.sign(np.diff(values))
    inner = np.flatnonzero(s[1:] != s[:-1]) + 1
    return _make(times, values, np.concatenate([[0], inner, [times.size - 1]]))


def _zigzag(s, h):
    """Indices and kinds (+1 max, -1 min) of extrema of ``s`` confirmed by a reversal of at least ``h``.

    Next to the start and the end, where one side of the extremum is cut off, half of ``h`` suffices.
    """
    pivots = []
    direction, cand, lo, hi = 0, 0, 0, 0
    for i in range(1, s.size):
        v = s[i]
        if direction == 0:
            if v > s[hi]:
                hi = i
            if v < s[lo]:
                lo = i
            if v - s[lo] >= h:
                if lo and s[0] - s[lo] >= h / 2:
                    pivots.append((lo, -1))
                direction, cand = 1, hi
            elif s[hi] - v >= h:
                if hi and s[hi] - s[0] >= h / 2:
                    pivots.append((hi, 1))
                direction, cand = -1, lo
        elif direction > 0:
            if v > s[cand]:
                cand = i
            elif s[cand] - v >= h:
                pivots.append((cand, 1))
                direction, cand = -1, i
        else:
            if v < s[cand]:
                cand = i
            elif v - s[cand] >= h:
                pivots.append((cand, -1))
                direction, cand = 1, i
    if direction and cand < s.size - 1 and abs(s[cand] - s[-1]) >= h / 2:
        pivots.append((cand, direction))
    return pivots


def find_triggers_robust(times: np.ndarray, values: np.ndarray, *, smooth_s: float = DEFAULT_SMOOTH_S,
                         min_excursion: float = DEFAULT_MIN_EXCURSION,
                         min_excursion_rad: float = DEFAULT_MIN_EXCURSION_RAD) -> Triggers:
    """Trigger points for noisy tracks: Gaussian smoothing plus a minimum excursion (hysteresis).

    Parameters
    ----------
    times, values : ndarray, shape (n,)
    smooth_s : float
        Standard deviation of the Gaussian smoothing, in seconds (0: none).
    min_excursion : float
        Minimum reversal as a fraction of the track's range.
    min_excursion_rad : float
        Minimum reversal in radians; the larger of the two applies.

    Returns
    -------
    Triggers
        Start, end and the confirmed extrema, with the raw track's values.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 121)
    >>> clean = 0.3 * np.sin(2 * np.pi * t)
    >>> noisy = clean + np.random.default_rng(0).normal(0.0, np.deg2rad(0.2), t.size)
    >>> len(find_triggers(t, noisy)), find_triggers_robust(t, noisy).indices.tolist()
    (18, [0, 29, 90, 120])
    """
    times, values = _check_track(times, values)
    for label, v in (("smooth_s", smooth_s), ("min_excursion", min_excursion),
                     ("min_excursion_rad", min_excursion_rad)):
        if not (np.isfinite(v) and v >= 0):
            raise MotionError(f"find_triggers_robust: {label} must be a number >= 0, got {v!r}")
    dt = float(np.median(np.diff(times)))
    sigma = smooth_s / dt
    smooth = gaussian_filter1d(values, sigma, mode="nearest") if sigma > 0 else values
    h = max(min_excursion * float(np.ptp(values)), min_excursion_rad)
    if h <= 0:
        h = np.finfo(float).tiny
    pivots = _zigzag(smooth, h)
    reach = int(np.ceil(2 * sigma))
    idx = [0]
    for k, (i, kind) in enumerate(pivots):
        lo = max(idx[-1] + 1, i - reach)
        nxt = pivots[k + 1][0] if k + 1 < len(pivots) else values.size - 1
        hi = min(nxt - 1, i + reach, values.size - 2)
        if lo > hi:
            continue
        window = values[lo:hi + 1]
        j = lo + int(np.argmax(window) if kind > 0 else np.argmin(window))
        if 0 < j < values.size - 1:
            idx.append(j)
    idx.append(values.size - 1)
    return _make(times, values, idx)


TRIGGER_MODES = ("exact", "robust", "auto")
"""The trigger detectors :func:`detect_triggers` accepts: Algorithm 1 exactly, the robust variant, or chosen."""

AUTO_ROBUST_RATIO = 4.0
"""``auto`` uses the robust detector when exact triggers outnumber robust ones by more than this factor."""


def trigger_noise_ratio(times: np.ndarray, values: np.ndarray) -> float:
    """The track's noise level: exact triggers per robust trigger (1 for a clean track; see the module notes).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 2.0, 241)
    >>> trigger_noise_ratio(t, np.sin(2 * np.pi * t))
    1.0
    """
    return len(find_triggers(times, values)) / len(find_triggers_robust(times, values))


def choose_trigger_mode(times: np.ndarray, values: np.ndarray) -> str:
    """``"robust"`` if :func:`trigger_noise_ratio` exceeds :data:`AUTO_ROBUST_RATIO`, else ``"exact"``.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 2.0, 241)
    >>> clean = 0.3 * np.sin(2 * np.pi * t)  # 17° amplitude at 120 fps
    >>> noisy = clean + np.random.default_rng(0).normal(0.0, np.deg2rad(0.2), t.size)
    >>> choose_trigger_mode(t, clean), choose_trigger_mode(t, noisy)
    ('exact', 'robust')
    """
    return "robust" if trigger_noise_ratio(times, values) > AUTO_ROBUST_RATIO else "exact"


def detect_triggers(times: np.ndarray, values: np.ndarray, *, mode: str = "auto") -> Triggers:
    """Trigger points of a track with the detector ``mode`` (one of :data:`TRIGGER_MODES`).

    ``"auto"`` asks :func:`choose_trigger_mode`; use that function to learn which detector was used.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 121)
    >>> noisy = 0.3 * np.sin(2 * np.pi * t) + np.random.default_rng(0).normal(0.0, np.deg2rad(0.2), t.size)
    >>> len(detect_triggers(t, noisy, mode="exact")), len(detect_triggers(t, noisy))
    (18, 4)
    >>> detect_triggers(t, noisy, mode="smooth")
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionError: trigger mode 'smooth' is unknown; allowed: exact, robust, auto
    """
    if mode not in TRIGGER_MODES:
        raise MotionError(f"trigger mode {mode!r} is unknown; allowed: {', '.join(TRIGGER_MODES)}")
    if mode == "auto":
        mode = choose_trigger_mode(times, values)
    return find_triggers(times, values) if mode == "exact" else find_triggers_robust(times, values)


def target_staircase(triggers: Triggers, t: np.ndarray) -> np.ndarray:
    """The target angle at times ``t``: between trigger k and k+1, the value at trigger k+1.

    Examples
    --------
    >>> tr = Triggers([0.0, 0.5, 1.0], [0.0, 1.0, 0.0], [0, 5, 10])
    >>> target_staircase(tr, np.array([0.0, 0.25, 0.5, 0.75, 2.0])).tolist()
    [1.0, 1.0, 0.0, 0.0, 0.0]
    """
    t = np.asarray(t, dtype=float)
    k = np.searchsorted(triggers.times, t, side="right")
    return triggers.values[np.minimum(k, len(triggers) - 1)]


def _value_at(time, value, times, values, fallback):
    if value is not None:
        value = float(value)
        if not np.isfinite(value):
            raise MotionError(f"trigger value must be finite, got {value!r}")
        return value
    if times is not None and values is not None:
        times, values = _check_track(times, values)
        return float(np.interp(time, times, values))
    if fallback is None:
        raise MotionError("a trigger value is required when no track (times=, values=) is given to interpolate")
    return fallback


def _check_index(tr, index):
    if not isinstance(index, (int, np.integer)) or isinstance(index, bool):
        raise MotionError(f"trigger index must be an integer, got {index!r}")
    k = int(index) + (len(tr) if index < 0 else 0)
    if not 0 <= k < len(tr):
        raise MotionError(f"trigger index {index} out of range: there are {len(tr)} triggers")
    return k


def add_trigger(tr: Triggers, time: float, value: float | None = None, *, times: np.ndarray | None = None,
                values: np.ndarray | None = None) -> Triggers:
    """A new :class:`Triggers` with a trigger at ``time`` (strictly inside the clip, not on an existing one).

    ``value`` defaults to the track (``times``, ``values``) interpolated at ``time``; without a track it is
    required.

    Examples
    --------
    >>> tr = Triggers([0.0, 0.5, 1.0], [0.0, 1.0, 0.0], [0, 5, 10])
    >>> tr2 = add_trigger(tr, 0.25, 0.4)
    >>> tr2.times.tolist(), tr2.values.tolist(), tr2.indices.tolist()
    ([0.0, 0.25, 0.5, 1.0], [0.0, 0.4, 1.0, 0.0], [0, -1, 5, 10])
    >>> add_trigger(tr, 0.75, times=np.array([0.0, 1.0]), values=np.array([0.0, 2.0])).values.tolist()
    [0.0, 1.0, 1.5, 0.0]
    >>> add_trigger(tr, 1.0, 0.0)
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionError: add_trigger: time 1.0 s must be strictly inside the clip (0.0, 1.0) s; the start ...
    """
    time = float(time)
    t0, t1 = float(tr.times[0]), float(tr.times[-1])
    if not (np.isfinite(time) and t0 < time < t1):
        raise MotionError(f"add_trigger: time {time!r} s must be strictly inside the clip ({t0!r}, {t1!r}) s; "
                          "the start and end are always triggers")
    if np.any(tr.times == time):
        raise MotionError(f"add_trigger: there is already a trigger at {time!r} s; use move_trigger to change it")
    v = _value_at(time, value, times, values, None)
    k = int(np.searchsorted(tr.times, time))
    return Triggers(np.insert(tr.times, k, time), np.insert(tr.values, k, v), np.insert(tr.indices, k, -1))


def move_trigger(tr: Triggers, index: int, time: float | None = None, value: float | None = None, *,
                 times: np.ndarray | None = None, values: np.ndarray | None = None) -> Triggers:
    """A new :class:`Triggers` with trigger ``index`` moved to ``time`` and/or given ``value``.

    The new time must lie strictly between the neighbouring triggers; the first and last triggers keep their
    times (the clip's start and end) but may take a new value. ``value=None`` interpolates the track if given,
    else keeps the old value.

    Examples
    --------
    >>> tr = Triggers([0.0, 0.5, 1.0], [0.0, 1.0, 0.0], [0, 5, 10])
    >>> tr2 = move_trigger(tr, 1, time=0.6)
    >>> tr2.times.tolist(), tr2.values.tolist(), tr2.indices.tolist()
    ([0.0, 0.6, 1.0], [0.0, 1.0, 0.0], [0, -1, 10])
    >>> move_trigger(tr, -1, value=0.2).values.tolist()
    [0.0, 1.0, 0.2]
    >>> move_trigger(tr, 0, time=0.1)
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionError: move_trigger: trigger 0 is the clip's start; its time cannot move (its value can)
    """
    k = _check_index(tr, index)
    old_t = float(tr.times[k])
    new_t = old_t if time is None else float(time)
    if not np.isfinite(new_t):
        raise MotionError(f"move_trigger: time must be finite, got {time!r}")
    if new_t != old_t:
        if k in (0, len(tr) - 1):
            raise MotionError(f"move_trigger: trigger {k} is the clip's {'start' if k == 0 else 'end'}; its time "
                              "cannot move (its value can)")
        lo, hi = float(tr.times[k - 1]), float(tr.times[k + 1])
        if not lo < new_t < hi:
            raise MotionError(f"move_trigger: time {new_t!r} s must lie strictly between the neighbouring triggers "
                              f"({lo!r}, {hi!r}) s; remove it and add a new one to go further")
    v = _value_at(new_t, value, times, values, float(tr.values[k]))
    t_new, v_new, i_new = tr.times.copy(), tr.values.copy(), tr.indices.copy()
    t_new[k], v_new[k] = new_t, v
    if new_t != old_t:
        i_new[k] = -1
    return Triggers(t_new, v_new, i_new)


def remove_trigger(tr: Triggers, index: int) -> Triggers:
    """A new :class:`Triggers` without trigger ``index`` (never the first or the last).

    Examples
    --------
    >>> tr = Triggers([0.0, 0.5, 1.0], [0.0, 1.0, 0.0], [0, 5, 10])
    >>> remove_trigger(tr, 1).times.tolist()
    [0.0, 1.0]
    >>> remove_trigger(tr, 0)
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionError: remove_trigger: trigger 0 is the clip's start and cannot be removed
    """
    k = _check_index(tr, index)
    if k in (0, len(tr) - 1):
        raise MotionError(f"remove_trigger: trigger {k} is the clip's {'start' if k == 0 else 'end'} and cannot "
                          "be removed")
    return Triggers(np.delete(tr.times, k), np.delete(tr.values, k), np.delete(tr.indices, k))
