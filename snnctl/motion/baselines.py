"""Interpolation baselines through the same trigger points (the paper's Fig. 6 comparison).

Each function reconstructs a track on times ``t`` from a
:class:`~snnctl.motion.triggers.Triggers` alone, as the SNN controller does:

* :func:`cubic` — :class:`scipy.interpolate.CubicSpline`, the paper's "cubic
  polynomial interpolation" [Pullen and Bregler 2002]. Boundary condition:
  ``"natural"`` (zero second derivative at the ends), the textbook cubic
  spline. We measured the choices on the bundled clips (mean per-sample ERR
  over every DOF, robust triggers on CMU): not-a-knot 0.170 / 0.102 / 0.296
  (walk / run / CMU), natural 0.103 / 0.072 / 0.164, clamped 0.097 / 0.072 /
  0.145. Not-a-knot, scipy's default, overshoots badly where triggers bunch up
  near the clip's end, so it would be a straw man; natural is the standard
  and close to the best. Pass ``bc_type=`` to compare. With two triggers it is
  a straight line.
* :func:`pchip` — monotone cubic (no overshoot between triggers).
* :func:`linear` — straight lines between triggers.

Two more in-betweeners that animators use, in :data:`INBETWEENERS` (not in :data:`BASELINES`, so every report,
table and studio view that iterates the baselines is unchanged):

* :func:`auto_clamped_bezier` — Blender's "Auto Clamped" F-curve handles, each key's handles set from its
  neighbours and flat at a local extreme and at the ends.
* :func:`minimum_jerk` — the quintic 10τ³ − 15τ⁴ + 6τ⁵ between consecutive keys (zero velocity and
  acceleration at every key; Flash & Hogan 1985).

Outside the triggers' time span the first/last value is held.

Examples
--------
>>> import numpy as np
>>> from snnctl.motion.triggers import Triggers
>>> tr = Triggers([0.0, 1.0, 2.0], [0.0, 1.0, 0.0], [0, 1, 2])
>>> linear(tr, np.array([0.5, 1.5])).tolist()
[0.5, 0.5]
>>> float(cubic(tr, np.array([1.0]))[0])
1.0
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from snnctl.errors import MotionError

if TYPE_CHECKING:
    from snnctl.motion.triggers import Triggers

__all__ = ["cubic", "pchip", "linear", "BASELINES", "auto_clamped_bezier", "minimum_jerk", "INBETWEENERS"]


def _times(triggers, t):
    t = np.asarray(t, dtype=float)
    if not np.all(np.isfinite(t)):
        raise MotionError("baseline: times t must be finite")
    return np.clip(t, triggers.times[0], triggers.times[-1])


def cubic(triggers: Triggers, t: ArrayLike, *, bc_type: str = "natural") -> np.ndarray:
    """Cubic spline through the trigger points, evaluated at ``t``.

    Examples
    --------
    >>> from snnctl.motion.triggers import Triggers
    >>> tr = Triggers([0.0, 1.0, 2.0], [0.0, 1.0, 0.0], [0, 1, 2])
    >>> cubic(tr, np.array([0.5, 1.0, 3.0])).tolist()
    [0.6875, 1.0, 0.0]
    >>> cubic(tr, [0.5], bc_type="quadratic")
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionError: cubic: bc_type must be 'not-a-knot', 'natural', 'clamped' or 'periodic', got 'quadratic'
    """
    if bc_type not in ("not-a-knot", "natural", "clamped", "periodic"):
        raise MotionError(f"cubic: bc_type must be 'not-a-knot', 'natural', 'clamped' or 'periodic', got {bc_type!r}")
    if bc_type == "periodic" and triggers.values[0] != triggers.values[-1]:
        raise MotionError("cubic: bc_type='periodic' needs the first and last trigger values to be equal")
    from scipy.interpolate import CubicSpline  # here: scipy.interpolate takes longer to import than a reconstruction

    return CubicSpline(triggers.times, triggers.values, bc_type=bc_type)(_times(triggers, t))


def pchip(triggers: Triggers, t: ArrayLike) -> np.ndarray:
    """Shape-preserving piecewise cubic (PCHIP) through the trigger points.

    Examples
    --------
    >>> from snnctl.motion.triggers import Triggers
    >>> tr = Triggers([0.0, 1.0, 2.0], [0.0, 1.0, 1.0], [0, 1, 2])
    >>> pchip(tr, np.array([0.5, 1.5])).round(4).tolist()
    [0.6875, 1.0]
    """
    from scipy.interpolate import PchipInterpolator

    return PchipInterpolator(triggers.times, triggers.values)(_times(triggers, t))


def linear(triggers: Triggers, t: ArrayLike) -> np.ndarray:
    """Piecewise-linear interpolation through the trigger points.

    Examples
    --------
    >>> from snnctl.motion.triggers import Triggers
    >>> tr = Triggers([0.0, 1.0, 2.0], [0.0, 1.0, 0.0], [0, 1, 2])
    >>> linear(tr, np.array([-1.0, 0.25, 1.5])).tolist()
    [0.0, 0.25, 0.5]
    """
    return np.interp(_times(triggers, t), triggers.times, triggers.values)


BASELINES = {"cubic": cubic, "pchip": pchip, "linear": linear}
"""The baselines by name, in report order: the one definition that reports, validation and the studio import."""


#: Blender's auto handle: a key's handle reaches ``2 / (2 × 2.5614)`` of the adjacent key interval in time (the
#: constant of Blender's ``calchandleNurb_intern`` for F-curves without auto smoothing), about 0.39.
_AUTO_HANDLE = 2.0 / (2.0 * 2.5614)
#: ... of an interval at most this many times the other adjacent one (Blender's limit on lopsided handles).
_AUTO_LOPSIDED = 5.0


def _auto_clamped_handles(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Each key's handle offsets ``(left_dx, left_dy, right_dx, right_dy)``: the handles sit at
    ``(x - left_dx, y - left_dy)`` and ``(x + right_dx, y + right_dy)``."""
    dx, dy = np.diff(x), np.diff(y)
    # each key's two adjacent intervals; an end key mirrors its one neighbour, as Blender does
    len_a, len_b = np.r_[dx[0], dx], np.r_[dx, dx[-1]]
    secant = dy / dx
    slope = 0.5 * (np.r_[secant[0], secant] + np.r_[secant, secant[-1]])
    len_a = np.minimum(len_a, _AUTO_LOPSIDED * len_b)
    len_b = np.minimum(len_b, _AUTO_LOPSIDED * len_a)
    left_dx, right_dx = _AUTO_HANDLE * len_a, _AUTO_HANDLE * len_b
    left_dy, right_dy = slope * left_dx, slope * right_dx
    # "clamped": flat at a key that is not between its neighbours (a local extreme or a hold) and at the ends
    down, up = np.r_[0.0, y[:-1] - y[1:]], np.r_[y[1:] - y[:-1], 0.0]  # previous − key, next − key
    extreme = ((down <= 0) & (up <= 0)) | ((down >= 0) & (up >= 0))
    extreme[[0, -1]] = True
    left_dy[extreme] = right_dy[extreme] = 0.0
    # elsewhere no handle may reach past its neighbour's value; the other handle then keeps the slope
    inner = ~extreme
    prev_y, next_y = np.r_[y[0], y[:-1]], np.r_[y[1:], y[-1]]
    left_over = inner & (np.abs(left_dy) > np.abs(y - prev_y))
    right_over = inner & (np.abs(right_dy) > np.abs(next_y - y))
    left_dy[left_over] = (y - prev_y)[left_over]
    right_dy[right_over] = (next_y - y)[right_over]
    right_dy[left_over] = (left_dy / left_dx * right_dx)[left_over]
    only_right = right_over & ~left_over
    left_dy[only_right] = (right_dy / right_dx * left_dx)[only_right]
    return left_dx, left_dy, right_dx, right_dy


def _bezier_parameter(tau: np.ndarray, a: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The parameter u of the time Bezier ``x(u)`` (controls 0, a, 1 − c, 1) at which ``x(u) = tau``.

    ``x`` is strictly increasing when ``a, c > 0`` and ``a + c < 1``: Newton's method, kept inside a shrinking
    bracket (a bisection step whenever Newton would leave it), to round-off.
    """
    u, lo, hi = tau.copy(), np.zeros_like(tau), np.ones_like(tau)
    b = 1.0 - c
    for _ in range(60):
        v = 1.0 - u
        f = 3.0 * a * u * v * v + 3.0 * b * u * u * v + u ** 3 - tau
        unsolved = np.abs(f) > 2e-15  # a few units of round-off of τ in [0, 1]
        if not unsolved.any():
            break
        hi = np.where(f > 0, u, hi)
        lo = np.where(f > 0, lo, u)
        slope = 3.0 * (a * v * v + 2.0 * (b - a) * u * v + c * u * u)
        step = u - f / np.where(slope > 0, slope, 1.0)
        newton = (slope > 0) & (step >= lo) & (step <= hi)
        u = np.where(unsolved, np.where(newton, step, 0.5 * (lo + hi)), u)
    return u


def auto_clamped_bezier(triggers: Triggers, t: ArrayLike) -> np.ndarray:
    """Cubic Bezier segments through the trigger points with Blender's "Auto Clamped" handles, evaluated at ``t``.

    Each key's two handles lie on one line through it, of slope the mean of the slopes of its two adjacent
    segments, reaching about 0.39 of each adjacent interval in time (Blender's constant; at most 5 times the
    other interval's share). At a key that is not between its neighbours' values (a local extreme or a hold)
    and at the first and last key both handles are flat; elsewhere a handle that would reach past its
    neighbour's value is cut to it and the other handle keeps the line. Each segment is evaluated as Blender
    evaluates an F-curve: both time and value are cubic Bezier curves of one parameter, solved for the time.
    So the curve is C1 everywhere, flat at every extreme, and monotone between keys where the keys are.

    This is Blender's rule for F-curves whose auto smoothing is "None"; Blender's default for new F-curves,
    "Continuous Acceleration", instead solves all handles at once for a continuous second derivative.

    Examples
    --------
    >>> import numpy as np
    >>> from snnctl.motion.triggers import Triggers
    >>> tr = Triggers([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 2.0, 0.0], [0, 1, 2, 3])
    >>> auto_clamped_bezier(tr, [0.0, 1.0, 2.0, 3.0]).tolist()
    [0.0, 1.0, 2.0, 0.0]
    >>> x = auto_clamped_bezier(tr, np.linspace(1.9, 2.1, 5))
    >>> bool(np.all(x <= 2.0))  # flat at the maximum: no overshoot
    True
    """
    t = _times(triggers, t)
    x = np.asarray(triggers.times, dtype=float)
    y = np.asarray(triggers.values, dtype=float)
    left_dx, left_dy, right_dx, right_dy = _auto_clamped_handles(x, y)
    k = np.clip(np.searchsorted(x, t, side="right") - 1, 0, len(x) - 2)
    span = x[k + 1] - x[k]
    u = _bezier_parameter((t - x[k]) / span, right_dx[k] / span, left_dx[k + 1] / span)
    v = 1.0 - u
    y0, y3 = y[k], y[k + 1]
    y1, y2 = y0 + right_dy[k], y3 - left_dy[k + 1]
    return v ** 3 * y0 + 3.0 * u * v * v * y1 + 3.0 * u * u * v * y2 + u ** 3 * y3


def minimum_jerk(triggers: Triggers, t: ArrayLike) -> np.ndarray:
    """Minimum-jerk segments through the trigger points: ``θ_k + (θ_{k+1} − θ_k)(10τ³ − 15τ⁴ + 6τ⁵)``.

    τ is the fraction of the segment; velocity and acceleration are zero at every key (the point-to-point
    movement of least squared jerk, Flash & Hogan 1985).

    Examples
    --------
    >>> import numpy as np
    >>> from snnctl.motion.triggers import Triggers
    >>> tr = Triggers([0.0, 2.0], [0.0, 1.0], [0, 2])
    >>> minimum_jerk(tr, [0.0, 0.5, 1.0, 2.0]).tolist()
    [0.0, 0.103515625, 0.5, 1.0]
    """
    t = _times(triggers, t)
    x = np.asarray(triggers.times, dtype=float)
    y = np.asarray(triggers.values, dtype=float)
    k = np.clip(np.searchsorted(x, t, side="right") - 1, 0, len(x) - 2)
    tau = (t - x[k]) / (x[k + 1] - x[k])
    h = tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
    return (1.0 - h) * y[k] + h * y[k + 1]  # exactly each key's value at τ = 0 and 1


INBETWEENERS = {**BASELINES, "bezier": auto_clamped_bezier, "min_jerk": minimum_jerk}
"""Every in-betweener through the trigger points by name: :data:`BASELINES`, then the auto-clamped Bezier and
minimum jerk (the generalisation suite ``validation/carry.py`` and ``snnctl reconstruct --report`` compare the SNN
with all of them)."""
