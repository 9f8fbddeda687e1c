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
from scipy.interpolate import CubicSpline, PchipInterpolator

from snnctl.errors import MotionError

if TYPE_CHECKING:
    from snnctl.motion.triggers import Triggers

__all__ = ["cubic", "pchip", "linear", "BASELINES"]


def _times(triggers, t):
    t = np.asarray(t, dtype=float)
    if not np.all(np.isfinite(t)):
        raise MotionError("baseline: times t must be finite")
    return np.clip(t, triggers.times[0], triggers.times[-1])


def cubic(triggers: Triggers, t: ArrayLike, *, bc_type: str = "natural") -> np.ndarray:
    """Cubic spline through the trigger points, evaluated at ``t``."""
    if bc_type not in ("not-a-knot", "natural", "clamped", "periodic"):
        raise MotionError(f"cubic: bc_type must be 'not-a-knot', 'natural', 'clamped' or 'periodic', got {bc_type!r}")
    if bc_type == "periodic" and triggers.values[0] != triggers.values[-1]:
        raise MotionError("cubic: bc_type='periodic' needs the first and last trigger values to be equal")
    return CubicSpline(triggers.times, triggers.values, bc_type=bc_type)(_times(triggers, t))


def pchip(triggers: Triggers, t: ArrayLike) -> np.ndarray:
    """Shape-preserving piecewise cubic (PCHIP) through the trigger points."""
    return PchipInterpolator(triggers.times, triggers.values)(_times(triggers, t))


def linear(triggers: Triggers, t: ArrayLike) -> np.ndarray:
    """Piecewise-linear interpolation through the trigger points."""
    return np.interp(_times(triggers, t), triggers.times, triggers.values)


BASELINES = {"cubic": cubic, "pchip": pchip, "linear": linear}
"""The baselines by name, in report order: the one definition that reports, validation and the studio import."""
