"""Resample angle tracks to the controller's time step and back to frame times.

Both directions interpolate linearly (:func:`numpy.interp`), which never
overshoots between frames. The grid starts at ``times[0]`` and steps by ``dt``
until it covers the track: its last point is the first one at or after
``times[-1]`` (within 1e-9 s), and any point past ``times[-1]`` holds the last
frame's value.

Examples
--------
>>> import numpy as np
>>> t, v = resample(np.array([0.0, 1.0]), np.array([0.0, 2.0]), 0.25)
>>> t.tolist(), v.tolist()
([0.0, 0.25, 0.5, 0.75, 1.0], [0.0, 0.5, 1.0, 1.5, 2.0])
>>> to_frame_times(t, v, np.array([0.0, 0.6])).tolist()
[0.0, 1.2]
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from snnctl.errors import MotionError

__all__ = ["resample", "to_frame_times", "check_track"]


def check_track(times: ArrayLike, values: ArrayLike, what: str, *, one_d: bool = False,
                min_samples: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Check a track: strictly increasing finite ``times``, finite ``values`` with one row per time.

    ``one_d``: ``values`` must have the shape of ``times``; ``min_samples``: the fewest samples allowed. Raises
    :class:`~snnctl.errors.MotionError` starting with ``what``.

    Examples
    --------
    >>> t, v = check_track([0, 1, 2], [0.0, 0.5, 1.0], "knee")
    >>> t.dtype, v.tolist()
    (dtype('float64'), [0.0, 0.5, 1.0])
    >>> check_track([0, 2, 1], [0.0, 0.5, 1.0], "knee")
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionError: knee: times must be strictly increasing
    """
    times = np.asarray(times, dtype=float)
    values = np.asarray(values, dtype=float)
    if times.ndim != 1 or times.size == 0:
        raise MotionError(f"{what}: times must be a non-empty 1-D array, got shape {times.shape}")
    if values.shape[:1] != times.shape:
        raise MotionError(f"{what}: values must have {times.size} rows (one per time), got shape {values.shape}")
    if one_d and values.shape != times.shape:
        raise MotionError(f"{what}: times and values must be 1-D of the same length, got shapes "
                          f"{times.shape} and {values.shape}")
    if times.size < min_samples:
        raise MotionError(f"{what}: a track needs at least {min_samples} samples, got {times.size}")
    if not (np.all(np.isfinite(times)) and np.all(np.isfinite(values))):
        raise MotionError(f"{what}: times and values must be finite")
    if np.any(np.diff(times) <= 0):
        raise MotionError(f"{what}: times must be strictly increasing")
    return times, values


def _interp(t_new, times, values):
    if values.ndim == 1:
        return np.interp(t_new, times, values)
    flat = values.reshape(values.shape[0], -1)
    out = np.stack([np.interp(t_new, times, flat[:, k]) for k in range(flat.shape[1])], axis=1)
    return out.reshape((t_new.size,) + values.shape[1:])


def resample(times: np.ndarray, values: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Resample a track (or several: ``values`` of shape ``(n, ...)``) on a grid of step ``dt``.

    Parameters
    ----------
    times : ndarray, shape (n,)
        Strictly increasing frame times (s).
    values : ndarray, shape (n,) or (n, k)
    dt : float
        Grid step (s), positive.

    Returns
    -------
    t_grid : ndarray, shape (m,)
        ``times[0] + dt * arange(m)``, covering ``[times[0], times[-1]]``.
    values_grid : ndarray, shape (m,) or (m, k)

    Examples
    --------
    >>> t, v = resample(np.array([0.0, 0.1, 0.25]), np.array([0.0, 1.0, 4.0]), 0.05)
    >>> t.round(3).tolist(), v.round(3).tolist()
    ([0.0, 0.05, 0.1, 0.15, 0.2, 0.25], [0.0, 0.5, 1.0, 2.0, 3.0, 4.0])
    """
    times, values = check_track(times, values, "resample")
    dt = float(dt)
    if not (np.isfinite(dt) and dt > 0):
        raise MotionError(f"resample: dt must be a positive number of seconds, got {dt!r}")
    span = times[-1] - times[0]
    m = int(np.ceil(span / dt - 1e-9)) + 1
    t_grid = times[0] + dt * np.arange(m)
    return t_grid, _interp(t_grid, times, values)


def to_frame_times(t_grid: np.ndarray, values: np.ndarray, times: ArrayLike) -> np.ndarray:
    """Interpolate grid ``values`` (shape ``(m,)`` or ``(m, k)``) back onto frame ``times``.

    Examples
    --------
    >>> t_grid = np.arange(5) * 0.001
    >>> to_frame_times(t_grid, t_grid * 1000.0, [0.0, 0.0025, 0.004]).tolist()
    [0.0, 2.5, 4.0]
    """
    t_grid, values = check_track(t_grid, values, "to_frame_times")
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or not np.all(np.isfinite(times)):
        raise MotionError("to_frame_times: times must be a finite 1-D array")
    return _interp(times, t_grid, values)
