"""The reconstruction error ERR of Eq. 5 and its per-sample mean.

Eq. 5 of Polykretis et al. 2023, exactly as printed::

    ERR(θ, θc) = Σ_{i=0..T} sqrt((θ_i − θc_i)²) / (max θ − min θ)

is a *sum* over samples: it grows with the clip's length and the sampling
rate. **Decision: the search uses the per-sample mean** :func:`err_mean`
(``SEARCH_ERROR``), because the stopping threshold ε = 0.08 of §4.7 only makes
sense for a measure that does not depend on the number of samples: a mean
absolute error of 8 % of the DOF's range. :func:`err_sum` is kept for
comparison with the printed formula.

A DOF that does not move (range below 1e-12 rad) has no defined ERR: both
functions raise :class:`~snnctl.errors.MotionError` naming the DOF (pass
``dof=``), unless ``flat_tolerance`` (radians) is given, which then replaces
the range as the normaliser.

Examples
--------
>>> import numpy as np
>>> theta = np.array([0.0, 1.0, 2.0, 1.0])
>>> round(err_sum(theta, theta + 0.1), 6), round(err_mean(theta, theta + 0.1), 6)
(0.2, 0.05)
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from snnctl.errors import MotionError

__all__ = ["err_sum", "err_mean", "SEARCH_ERROR", "SEARCH_THRESHOLD", "FLAT_RANGE"]

FLAT_RANGE = 1e-12
"""Ranges (radians) at or below this count as zero: the DOF does not move."""

SEARCH_THRESHOLD = 0.08
"""ε of §4.7, applied to :data:`SEARCH_ERROR`."""


def _what(dof: str | None) -> str:
    return f"DOF {dof!r}" if dof is not None else "ERR"


def _not_finite(dof: str | None) -> MotionError:
    return MotionError(f"{_what(dof)}: θ and θc must be finite (no NaN or inf)")


def _abs_error(theta, theta_c, dof, flat_tolerance):
    what = _what(dof)
    theta = np.asarray(theta, dtype=float)
    theta_c = np.asarray(theta_c, dtype=float)
    if theta.ndim != 1 or theta.size == 0:
        raise MotionError(f"{what}: θ must be a non-empty 1-D track, got shape {theta.shape}")
    if theta_c.shape[-1:] != theta.shape:
        raise MotionError(f"{what}: θc must have {theta.size} samples in its last axis, got shape {theta_c.shape}")
    if not np.all(np.isfinite(theta)):
        raise _not_finite(dof)
    rng = float(theta.max() - theta.min())
    if rng <= FLAT_RANGE:
        if flat_tolerance is None:
            raise MotionError(f"{what}: the reference does not move (range {rng:g} rad), so ERR (Eq. 5) would "
                              "divide by zero; leave the DOF out or pass flat_tolerance= (radians)")
        if not (np.isfinite(flat_tolerance) and flat_tolerance > 0):
            raise MotionError(f"{what}: flat_tolerance must be a positive number of radians, got {flat_tolerance!r}")
        rng = float(flat_tolerance)
    diff = np.subtract(theta_c, theta)  # |θc − θ| = |θ − θc| bit for bit; one array, not two
    return np.abs(diff, out=diff), rng


def _finite(out: np.ndarray, dof: str | None) -> float | np.ndarray:
    # a NaN or infinity anywhere in θc reaches its track's sum: checked there, not sample by sample
    if not np.all(np.isfinite(out)):
        raise _not_finite(dof)
    return float(out) if np.ndim(out) == 0 else out


def err_sum(theta: ArrayLike, theta_c: ArrayLike, *, dof: str | None = None,
            flat_tolerance: float | None = None) -> float | np.ndarray:
    """Eq. 5 as printed: ``Σ|θ − θc| / (max θ − min θ)``.

    Parameters
    ----------
    theta : ndarray, shape (T,)
        Reference angle track.
    theta_c : ndarray, shape (T,) or (..., T)
        Controlled track(s); a leading batch axis gives one ERR per track.
    dof : str, optional
        DOF name for error messages.
    flat_tolerance : float, optional
        Normaliser (radians) used instead of a zero range.

    Returns
    -------
    float or ndarray

    Examples
    --------
    >>> theta = np.array([0.0, 1.0, 2.0, 1.0])
    >>> err_sum(theta, theta + 0.5)
    1.0
    >>> err_sum(theta, np.stack([theta, theta + 0.5])).tolist()
    [0.0, 1.0]
    """
    diff, rng = _abs_error(theta, theta_c, dof, flat_tolerance)
    return _finite(diff.sum(axis=-1) / rng, dof)


def err_mean(theta: ArrayLike, theta_c: ArrayLike, *, dof: str | None = None,
             flat_tolerance: float | None = None) -> float | np.ndarray:
    """Per-sample mean of Eq. 5: ``mean|θ − θc| / (max θ − min θ)``; what the search uses.

    Examples
    --------
    >>> theta = np.array([0.0, 1.0, 2.0, 1.0])
    >>> err_mean(theta, theta + 0.5), err_mean(theta, theta)
    (0.25, 0.0)
    """
    diff, rng = _abs_error(theta, theta_c, dof, flat_tolerance)
    return _finite(diff.mean(axis=-1) / rng, dof)


SEARCH_ERROR = err_mean
"""The error measure the controller search uses, compared with :data:`SEARCH_THRESHOLD`."""
