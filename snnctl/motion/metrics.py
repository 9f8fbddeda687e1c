"""The measures of a track against its reference, in one place: ERR, lag, velocity error and realism.

What the search minimises and what a report compares, for every layer above to import from here:

- **ERR** (Eq. 5): :func:`err_sum` as printed and its per-sample mean :func:`err_mean`, the search's
  :data:`SEARCH_ERROR` with its threshold :data:`SEARCH_THRESHOLD` (:mod:`snnctl.motion.error` says why the
  search uses the mean).
- **Timing**: :func:`lag_seconds`, how far a track lags its reference, and :func:`velocity_lag_seconds`, the
  same of the velocities.
- **Velocity**: :func:`velocity_rms_error`, the RMS velocity error relative to how fast the DOF moves.
- **Realism** (:mod:`snnctl.motion.realism`): :func:`velocity`, :func:`velocity_error`,
  :func:`peak_timing_error`, :func:`sparc`, :func:`ldlj`, :func:`dof_measures` with its :data:`MEASURES`,
  :func:`smoothing_for_fps` and the objective :class:`PositionVelocityError`; read on first use, so the ERR alone
  imports no SciPy.

Examples
--------
>>> import numpy as np
>>> t = np.arange(0, 2, 1e-3)
>>> ref = np.sin(2 * np.pi * t)
>>> late = np.interp(t - 0.04, t, ref)
>>> round(float(SEARCH_ERROR(ref, late)), 3), round(lag_seconds(ref, late, 1e-3), 3)
(0.079, 0.04)
>>> round(velocity_rms_error(ref, late, 1e-3, smoothing=0.01), 3) > 0, MEASURES[0]
(True, 'velocity_error')
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from snnctl._lazy import lazy_exports
from snnctl.motion.error import SEARCH_ERROR, SEARCH_THRESHOLD, err_mean, err_sum

__all__ = ["err_sum", "err_mean", "SEARCH_ERROR", "SEARCH_THRESHOLD", "lag_seconds", "velocity_lag_seconds",
           "velocity_rms_error", "velocity", "velocity_error", "peak_timing_error", "sparc", "ldlj", "dof_measures",
           "MEASURES", "smoothing_for_fps", "PositionVelocityError"]

__getattr__, __dir__ = lazy_exports(__name__, {
    "snnctl.motion.realism": ("MEASURES", "PositionVelocityError", "dof_measures", "ldlj", "peak_timing_error",
                              "smoothing_for_fps", "sparc", "velocity", "velocity_error"),
})

if TYPE_CHECKING:
    from snnctl.motion.realism import (
        MEASURES,
        PositionVelocityError,
        dof_measures,
        ldlj,
        peak_timing_error,
        smoothing_for_fps,
        sparc,
        velocity,
        velocity_error,
    )


def velocity_rms_error(reference: np.ndarray, theta: np.ndarray, dt: float, *, smoothing: float) -> Any:
    """RMS of ``v − v_ref`` over the range of ``v_ref`` (velocities of :func:`snnctl.motion.realism.velocity`).

    Along the last axis: a float for one track ``theta`` (T,), an array for a batch (..., T). Like ERR it is
    relative to the DOF, here to how fast it moves: 0 for the reference itself, about 0.35 for a sine against a
    track that does not move. NaN when the reference's velocity does not vary.

    >>> t = np.arange(0, 2, 1e-3)
    >>> ref = np.sin(2 * np.pi * t)
    >>> velocity_rms_error(ref, ref, 1e-3, smoothing=0.01)
    0.0
    >>> round(velocity_rms_error(ref, 0 * ref, 1e-3, smoothing=0.01), 2)
    0.35
    """
    from snnctl.motion.realism import velocity  # here: scipy.ndimage, which the ERR alone does not need

    v_ref = velocity(np.asarray(reference, float), dt, smoothing=smoothing)
    v = velocity(np.asarray(theta, float), dt, smoothing=smoothing)
    span = float(np.ptp(v_ref))
    out = np.sqrt(np.mean((v - v_ref) ** 2, axis=-1)) / span if span > 0 else np.full(v.shape[:-1], np.nan)
    return float(out) if np.ndim(out) == 0 else out


def lag_seconds(reference: np.ndarray, other: np.ndarray, dt: float, *, max_lag: float = 0.3) -> float:
    """Lag of ``other`` behind ``reference`` (s): the shift that correlates them best (positive = behind).

    At each shift of up to ``max_lag`` the two tracks are compared where they overlap, by their correlation
    coefficient there (each overlap's own means and norms), so a track never lags itself. (Dividing the raw
    products by the overlap's length, as a first version did, let a short clip's peak move off zero: a 1.3-s
    walk knee lagged itself by −6 ms.) A track that does not vary has no lag: 0.

    >>> t = np.arange(0, 2, 1e-3)
    >>> x = np.sin(2 * np.pi * t) * np.exp(-t)
    >>> lag_seconds(x, x, 1e-3), round(lag_seconds(x, np.interp(t - 0.05, t, x), 1e-3), 3)
    (0.0, 0.05)
    """
    from scipy.signal import correlate  # here: scipy.signal alone takes longer to import than a reconstruction

    a = np.asarray(reference, float)
    b = np.asarray(other, float)
    a, b = a - a.mean(), b - b.mean()
    n = len(a)
    k = min(int(round(max_lag / dt)), n - 2)
    s = np.arange(-k, k + 1)
    # every overlap's sums from cumulative sums, every shift's products from one correlation (FFT when long)
    sxy = correlate(b, a, mode="full")[n - 1 + s]  # Σ_i a[i] b[i + s]
    ca, ca2 = np.r_[0.0, np.cumsum(a)], np.r_[0.0, np.cumsum(a * a)]
    cb, cb2 = np.r_[0.0, np.cumsum(b)], np.r_[0.0, np.cumsum(b * b)]
    lo_a, hi_a = np.maximum(0, -s), n - np.maximum(0, s)
    lo_b, hi_b = np.maximum(0, s), n - np.maximum(0, -s)
    m = hi_a - lo_a
    sa, sb = ca[hi_a] - ca[lo_a], cb[hi_b] - cb[lo_b]
    va = np.clip(ca2[hi_a] - ca2[lo_a] - sa * sa / m, 0.0, None)
    vb = np.clip(cb2[hi_b] - cb2[lo_b] - sb * sb / m, 0.0, None)
    den = np.sqrt(va * vb)
    ok = den > 1e-12 * max(1.0, float(np.dot(a, a) + np.dot(b, b)))
    if not ok.any():
        return 0.0
    r = np.where(ok, (sxy - sa * sb / m) / np.where(ok, den, 1.0), -np.inf)
    peak = s[r >= r.max()]
    return float(peak[np.argmin(np.abs(peak))] * dt)


def velocity_lag_seconds(reference: np.ndarray, other: np.ndarray, dt: float, *, max_lag: float = 0.3) -> float:
    """:func:`lag_seconds` of the velocities: when the movements happen, whatever the offsets and slow trends.

    On a track that barely moves but for one step, the angles' cross-correlation is nearly flat and its peak
    can sit anywhere (often at ``max_lag``); the velocities' peaks where the step is.

    >>> t = np.arange(0, 2, 1e-3)
    >>> ref = np.tanh((t - 1.0) / 0.05)
    >>> round(velocity_lag_seconds(ref, np.tanh((t - 1.02) / 0.05), 1e-3), 3)
    0.02
    """
    return lag_seconds(np.gradient(np.asarray(reference, float)), np.gradient(np.asarray(other, float)), dt,
                       max_lag=max_lag)
