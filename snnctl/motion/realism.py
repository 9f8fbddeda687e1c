"""Realism beyond position: velocity profile, peak-velocity timing and smoothness of a reconstructed track.

ERR (Eq. 5) compares positions only. A track can sit close to the reference and still move unlike it: linear
interpolation has a velocity jump at every trigger point, a cubic spline overshoots, a saturated controller
moves in constant-speed ramps. The measures here compare *how* the joint moves. Every function works along the
last axis, so a batch ``(..., T)`` of candidate tracks is measured against one reference ``(T,)`` at once.
Tracks are on a uniform grid of step ``dt`` (the controller grid), starting at time 0.

Smoothing
    Velocity is the central difference of the track smoothed by a Gaussian
    (:func:`scipy.ndimage.gaussian_filter1d`, edges held) of standard deviation ``smoothing`` seconds, the same
    for the reference and every reconstruction. :func:`smoothing_for_fps` gives ``max(0.5 / fps, 0.010)`` s:
    16.7 ms at 30 fps, 10 ms at 60 and 120 fps. Half a frame period damps below 1 % the corners that
    resampling the frames linearly onto the 1-ms grid puts into the reference's velocity (at multiples of the
    frame rate); the 10-ms floor is the smoothing of the robust trigger detector, which keeps motion-capture
    sensor noise out and still passes 19 Hz at half amplitude, above the bandwidth of human joint motion.
    What remains is a floor below which velocity errors mean nothing: the linearly resampled reference
    against a cubic spline through the same frames, median over the DOFs, 5.4 % on walk (30 fps) and 2.7 % on
    cmu_01_01 (120 fps), against 15 % and 10 % at σ = 2.5 ms. σ = 1/fps would halve the 30-fps floor but blur
    segments of 150 ms.

Velocity error
    ``mean|v − v_ref| / mean|v_ref|`` (:func:`velocity_error`): 0 for the reference itself, 1 for a track that
    does not move; it does not depend on the DOF's range or on ``dt``.

Peak-velocity timing
    Within each trigger segment (from one trigger point to the next, extremum to extremum), where the speed
    ``|v|`` peaks, as a fraction of the segment (:func:`peak_fractions`): a minimum-jerk movement peaks at 0.5;
    a controller that lags peaks late, one that rushes early. :func:`peak_timing_error` is the mean over
    segments of ``|fraction − fraction_ref|``.

Smoothness
    SPARC, the spectral arc length of the speed profile (Balasubramanian, Melendez-Calderon, Roby-Brami and
    Burdet 2015, "On the analysis of movement smoothness", J. NeuroEng. Rehabil. 12:112), with that paper's
    parameters: Fourier magnitude normalised to its maximum, zero-padded to ``2**(ceil(log2 n) + 4)`` points,
    arc length from 0 Hz to the last frequency below 10 Hz where the magnitude is at least 0.05
    (:func:`sparc`). It is dimensionless and more negative for less smooth movement (−1.41 for a
    minimum-jerk movement). Also LDLJ, the log dimensionless jerk of the same paper,
    ``−ln((t₂ − t₁)³ / v_peak² · ∫ (d²v/dt²)² dt)`` (:func:`ldlj`; −ln(204.8) = −5.32 for minimum jerk). Both are
    taken per trigger segment (one movement between two extrema, as those measures are meant for) and
    averaged; :func:`dof_measures` reports each method's SPARC and its mean distance from the reference's,
    since realism means moving as smoothly as the real motion, not smoother.

Examples
--------
>>> import numpy as np
>>> t = np.arange(0, 1, 1e-3)
>>> ref = np.sin(2 * np.pi * t)
>>> round(float(velocity_error(ref, 0.5 * ref, 1e-3, smoothing=0.01)), 3)
0.5
>>> tau = np.linspace(0, 1, 1001)
>>> min_jerk_speed = 30 * tau**2 * (1 - tau)**2
>>> round(float(ldlj(min_jerk_speed, 1e-3)), 2), round(float(sparc(min_jerk_speed, 1e-3)), 2)
(-5.32, -1.4)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
from scipy.ndimage import gaussian_filter1d

from snnctl.errors import MotionError, ParameterError
from snnctl.motion.error import SEARCH_ERROR

__all__ = ["SMOOTHING_FLOOR_S", "SPARC_CUTOFF_HZ", "SPARC_THRESHOLD", "SPARC_PADLEVEL", "smoothing_for_fps",
           "velocity", "velocity_error", "segment_bounds", "peak_fractions", "peak_timing_error", "sparc", "ldlj",
           "segment_smoothness", "dof_measures", "MEASURES", "PositionVelocityError"]

SMOOTHING_FLOOR_S = 0.010
"""The least velocity smoothing (s): the robust trigger detector's σ."""
SPARC_CUTOFF_HZ = 10.0
SPARC_THRESHOLD = 0.05
SPARC_PADLEVEL = 4

MEASURES = ("velocity_error", "peak_timing_error", "sparc_error")
"""The realism measures :func:`dof_measures` gives per method (lower is better for each)."""


def smoothing_for_fps(fps: float) -> float:
    """The velocity smoothing σ (s) for motion sampled at ``fps``: ``max(0.5 / fps, 0.010)``.

    Examples
    --------
    >>> [round(smoothing_for_fps(f), 4) for f in (30, 60, 120)]
    [0.0167, 0.01, 0.01]
    """
    if not (isinstance(fps, (int, float)) and np.isfinite(fps) and fps > 0):
        raise ParameterError(f"fps = {fps!r}; allowed: a positive number of frames per second")
    return max(0.5 / float(fps), SMOOTHING_FLOOR_S)


def _track(x, what):
    x = np.asarray(x, dtype=float)
    if x.ndim == 0 or x.shape[-1] < 3:
        raise MotionError(f"{what}: need a track of at least 3 samples along the last axis, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise MotionError(f"{what}: the track must be finite (no NaN or inf)")
    return x


def _check(dt, smoothing):
    if not (isinstance(dt, (int, float)) and np.isfinite(dt) and dt > 0):
        raise ParameterError(f"dt = {dt!r} s; allowed: a positive time step")
    if not (isinstance(smoothing, (int, float)) and np.isfinite(smoothing) and smoothing >= 0):
        raise ParameterError(f"smoothing = {smoothing!r} s; allowed: 0 (none) or a positive σ in seconds")


def velocity(theta: np.ndarray, dt: float, *, smoothing: float) -> np.ndarray:
    """Velocity (units per s) of ``theta`` (..., T): central differences of the track smoothed by a Gaussian
    of σ = ``smoothing`` s.

    ``smoothing=0`` takes plain central differences (:func:`numpy.gradient`).

    Examples
    --------
    >>> t = np.arange(0, 0.1, 1e-3)
    >>> velocity(3.0 * t, 1e-3, smoothing=0)[:3].round(6).tolist()
    [3.0, 3.0, 3.0]
    >>> round(float(velocity(3.0 * t, 1e-3, smoothing=0.002)[50]), 6)
    3.0
    >>> velocity(t, 0.0, smoothing=0)
    Traceback (most recent call last):
    ...
    snnctl.errors.ParameterError: dt = 0.0 s; allowed: a positive time step
    """
    theta = _track(theta, "velocity")
    _check(dt, smoothing)
    if smoothing == 0:
        return np.gradient(theta, dt, axis=-1, edge_order=2)
    # smooth, then differentiate: the smoothing kernel sums to 1, so a ramp keeps its exact slope (scipy's
    # truncated derivative-of-Gaussian kernel, order=1, would give it 0.1 % less)
    smooth = gaussian_filter1d(theta, smoothing / dt, axis=-1, mode="nearest")
    return np.gradient(smooth, dt, axis=-1, edge_order=2)


def velocity_error(reference: np.ndarray, theta: np.ndarray, dt: float, *, smoothing: float) -> float | np.ndarray:
    """``mean|v − v_ref| / mean|v_ref|`` along the last axis (float for one track, array for a batch).

    Examples
    --------
    >>> t = np.arange(0, 1, 1e-3)
    >>> ref = np.sin(2 * np.pi * t)
    >>> round(velocity_error(ref, 0.8 * ref, 1e-3, smoothing=0.01), 6)
    0.2
    >>> velocity_error(ref, np.stack([ref, 2 * ref]), 1e-3, smoothing=0).round(6).tolist()
    [0.0, 1.0]
    """
    reference = _track(reference, "velocity_error")
    theta = _track(theta, "velocity_error")
    if theta.shape[-1] != reference.shape[-1]:
        raise MotionError(f"velocity_error: the reference has {reference.shape[-1]} samples, the track "
                          f"{theta.shape[-1]}")
    v_ref = velocity(reference, dt, smoothing=smoothing)
    scale = np.mean(np.abs(v_ref), axis=-1)
    if np.any(scale <= 0):
        raise MotionError("velocity_error: the reference does not move, so a relative velocity error is undefined")
    out = np.mean(np.abs(velocity(theta, dt, smoothing=smoothing) - v_ref), axis=-1) / scale
    return float(out) if np.ndim(out) == 0 else out


def segment_bounds(trigger_times: np.ndarray, n_samples: int, dt: float, *, min_samples: int = 3) -> np.ndarray:
    """Sample index ranges ``[i0, i1)`` (shape (n_seg, 2)) of the segments between consecutive triggers.

    Trigger times are on the track's clock (0 at its first sample); segments shorter than ``min_samples`` are
    left out.

    Examples
    --------
    >>> segment_bounds([0.0, 0.01, 0.02], 21, 1e-3).tolist()
    [[0, 10], [10, 21]]
    """
    tt = np.asarray(trigger_times, dtype=float)
    idx = np.clip(np.round(tt / dt).astype(int), 0, n_samples - 1)
    pairs = [(a, b + 1 if b == n_samples - 1 else b) for a, b in zip(idx[:-1], idx[1:])]
    return np.array([p for p in pairs if p[1] - p[0] >= min_samples], dtype=int).reshape(-1, 2)


def peak_fractions(speed: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """Where in each segment ``|speed|`` peaks, as a fraction of the segment (..., n_seg).

    Examples
    --------
    >>> speed = np.array([0.0, 1.0, 3.0, 1.0, 0.0, 0.0, 2.0, 5.0, 9.0])
    >>> peak_fractions(speed, np.array([[0, 5], [4, 9]])).tolist()
    [0.5, 1.0]
    """
    speed = np.abs(np.asarray(speed, dtype=float))
    out = np.empty(speed.shape[:-1] + (len(bounds),))
    for k, (a, b) in enumerate(bounds):
        out[..., k] = np.argmax(speed[..., a:b], axis=-1) / max(b - a - 1, 1)
    return out


def peak_timing_error(reference: np.ndarray, theta: np.ndarray, dt: float, bounds: np.ndarray, *,
                      smoothing: float) -> float | np.ndarray:
    """Mean over segments of ``|peak fraction − the reference's|`` (see :func:`peak_fractions`).

    Examples
    --------
    >>> t = np.arange(0, 1, 1e-3)
    >>> ref = 0.5 * (1 - np.cos(np.pi * t))
    >>> bounds = segment_bounds([0.0, 0.999], t.size, 1e-3)
    >>> peak_timing_error(ref, ref, 1e-3, bounds, smoothing=0.01)
    0.0
    >>> late = 0.5 * (1 - np.cos(np.pi * t ** 2))
    >>> round(peak_timing_error(ref, late, 1e-3, bounds, smoothing=0.01), 2)
    0.26
    """
    f_ref = peak_fractions(velocity(reference, dt, smoothing=smoothing), bounds)
    f = peak_fractions(velocity(theta, dt, smoothing=smoothing), bounds)
    out = np.mean(np.abs(f - f_ref), axis=-1) if len(bounds) else np.full(f.shape[:-1], np.nan)
    return float(out) if np.ndim(out) == 0 else out


def sparc(speed: np.ndarray, dt: float, *, cutoff: float = SPARC_CUTOFF_HZ, threshold: float = SPARC_THRESHOLD,
          padlevel: int = SPARC_PADLEVEL) -> float | np.ndarray:
    """SPARC, the spectral arc length of a speed profile (..., n) sampled every ``dt`` s (Balasubramanian 2015).

    NaN for a profile that is zero throughout.

    Examples
    --------
    >>> t = np.arange(0, 1.001, 1e-3)
    >>> round(float(sparc(30 * t**2 * (1 - t)**2, 1e-3)), 2)   # minimum jerk
    -1.4
    """
    speed = _track(speed, "sparc")
    n = speed.shape[-1]
    nfft = int(2 ** (np.ceil(np.log2(n)) + padlevel))
    freq = np.fft.rfftfreq(nfft, dt)
    keep = freq <= cutoff
    mag = np.abs(np.fft.rfft(speed, nfft, axis=-1))[..., keep]
    peak = mag.max(axis=-1, keepdims=True)
    mag = np.divide(mag, peak, out=np.zeros_like(mag), where=peak > 0)
    f = freq[keep]
    above = mag >= threshold
    first = np.argmax(above, axis=-1)
    last = f.size - 1 - np.argmax(above[..., ::-1], axis=-1)
    j = np.arange(f.size - 1)
    inside = (j >= first[..., None]) & (j + 1 <= last[..., None])
    width = np.maximum(f[last] - f[first], f[1] - f[0])
    seg = np.sqrt((np.diff(f) / width[..., None]) ** 2 + np.diff(mag, axis=-1) ** 2)
    out = -np.sum(np.where(inside, seg, 0.0), axis=-1)
    out = np.where(peak[..., 0] > 0, out, np.nan)  # a profile that does not move has no smoothness
    return float(out) if np.ndim(out) == 0 else out


def ldlj(vel: np.ndarray, dt: float) -> float | np.ndarray:
    """Log dimensionless jerk of a velocity profile (..., n): ``−ln(T³ / v_peak² · ∫ (d²v/dt²)² dt)``.

    Examples
    --------
    >>> t = np.arange(0, 1.001, 1e-3)
    >>> round(float(ldlj(30 * t**2 * (1 - t)**2, 1e-3)), 2), ldlj(np.zeros(10), 1e-3)
    (-5.32, nan)
    """
    vel = _track(vel, "ldlj")
    duration = (vel.shape[-1] - 1) * dt
    jerk = np.gradient(np.gradient(vel, dt, axis=-1, edge_order=2), dt, axis=-1, edge_order=2)
    vpeak = np.max(np.abs(vel), axis=-1)
    integral = np.trapezoid(jerk ** 2, dx=dt, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = -np.log(duration ** 3 / vpeak ** 2 * integral)
    out = np.where(vpeak > 0, out, np.nan)  # NaN: no movement; +inf: constant speed (no jerk)
    return float(out) if np.ndim(out) == 0 else out


def segment_smoothness(vel: np.ndarray, dt: float, bounds: np.ndarray, *, measure: str = "sparc") -> np.ndarray:
    """SPARC or LDLJ of every segment's speed (..., n_seg).

    Examples
    --------
    >>> t = np.arange(0, 2.001, 1e-3)
    >>> vel = np.sin(np.pi * t) ** 2
    >>> bounds = segment_bounds([0.0, 1.0, 2.0], t.size, 1e-3)
    >>> segment_smoothness(vel, 1e-3, bounds).round(2).tolist()
    [-1.4, -1.4]
    >>> segment_smoothness(vel, 1e-3, bounds, measure="ldlj").round(2).tolist()
    [-5.27, -5.27]
    >>> segment_smoothness(vel, 1e-3, bounds, measure="jerk")
    Traceback (most recent call last):
    ...
    snnctl.errors.ParameterError: smoothness measure 'jerk' is unknown; allowed: sparc, ldlj
    """
    fn = {"sparc": lambda v: sparc(np.abs(v), dt), "ldlj": lambda v: ldlj(v, dt)}.get(measure)
    if fn is None:
        raise ParameterError(f"smoothness measure {measure!r} is unknown; allowed: sparc, ldlj")
    vel = np.asarray(vel, dtype=float)
    out = np.empty(vel.shape[:-1] + (len(bounds),))
    for k, (a, b) in enumerate(bounds):
        out[..., k] = fn(vel[..., a:b])
    return out


def dof_measures(reference: np.ndarray, tracks: Mapping[str, np.ndarray], trigger_times: np.ndarray, dt: float, *,
                 smoothing: float) -> dict:
    """The realism numbers of one DOF: the reference's, and each reconstruction's against it.

    Parameters
    ----------
    reference : ndarray, shape (T,)
    tracks : mapping of name to ndarray (T,)
        Reconstructions on the reference's grid, e.g. ``{"snn": ..., "cubic": ..., "pchip": ..., "linear": ...}``.
    trigger_times : sequence of float
        Trigger times on the grid's clock (0 at the first sample); they cut the segments.
    dt, smoothing : float
        Grid step and velocity smoothing σ (s; see :func:`smoothing_for_fps`).

    Returns
    -------
    dict
        ``{"reference": {"sparc", "ldlj", "peak_fraction", "n_segments"}, name: {"velocity_error",
        "peak_timing_error", "sparc", "sparc_error", "ldlj", "peak_fraction"}, ...}``; per-segment values are
        averaged over segments.

    Examples
    --------
    >>> t = np.arange(0, 2, 1e-3)
    >>> ref = np.sin(np.pi * t)
    >>> m = dof_measures(ref, {"same": ref, "half": 0.5 * ref}, [0.0, 0.5, 1.5, 1.999], 1e-3, smoothing=0.01)
    >>> m["same"]["velocity_error"], round(m["half"]["velocity_error"], 3), m["half"]["sparc_error"] < 1e-9
    (0.0, 0.5, True)
    """
    reference = _track(reference, "dof_measures")
    names = list(tracks)
    batch = np.vstack([reference] + [np.asarray(tracks[n], dtype=float) for n in names])
    if batch.shape[-1] != reference.shape[-1]:
        raise MotionError("dof_measures: every track must have as many samples as the reference")
    _track(batch, "dof_measures")
    vel = velocity(batch, dt, smoothing=smoothing)
    bounds = segment_bounds(trigger_times, reference.shape[-1], dt)
    scale = np.mean(np.abs(vel[0]))
    if scale <= 0:
        raise MotionError("dof_measures: the reference does not move")
    vel_err = np.mean(np.abs(vel - vel[0]), axis=-1) / scale
    if len(bounds):
        frac = peak_fractions(vel, bounds)
        sp = segment_smoothness(vel, dt, bounds)
        lj = segment_smoothness(vel, dt, bounds, measure="ldlj")
        lj = np.where(np.isfinite(lj), lj, np.nan)
        peak_err = np.mean(np.abs(frac - frac[0]), axis=-1)

        def mean(a):  # over the segments where the measure is defined (NaN if none)
            ok = np.isfinite(a)
            return np.where(ok.any(axis=-1), np.sum(np.where(ok, a, 0.0), axis=-1) / np.maximum(ok.sum(-1), 1), np.nan)

        sp_err, sp_m, lj_m, fr_m = mean(np.abs(sp - sp[0])), mean(sp), mean(lj), frac.mean(axis=-1)
    else:
        nan = np.full(len(batch), np.nan)
        peak_err = sp_err = sp_m = lj_m = fr_m = nan
    out = {"reference": {"sparc": float(sp_m[0]), "ldlj": float(lj_m[0]), "peak_fraction": float(fr_m[0]),
                         "n_segments": int(len(bounds))}}
    for i, name in enumerate(names, start=1):
        out[name] = {"velocity_error": float(vel_err[i]), "peak_timing_error": float(peak_err[i]),
                     "sparc": float(sp_m[i]), "sparc_error": float(sp_err[i]), "ldlj": float(lj_m[i]),
                     "peak_fraction": float(fr_m[i])}
    return out


@dataclass(frozen=True)
class PositionVelocityError:
    """A search objective: ``ERR + velocity_weight · velocity error``, for each track of a batch.

    Called as ``objective(task, theta)`` by :func:`snnctl.search.evaluate.evaluate_genomes` (``error=``); it is
    picklable, so it travels to worker processes. ``velocity_weight=0`` is the search's own ERR.

    Examples
    --------
    >>> from snnctl.search import make_task
    >>> from snnctl.motion import load_bundled
    >>> task = make_task(load_bundled("walk"), "RightKnee.z")
    >>> objective = PositionVelocityError(0.5, smoothing=smoothing_for_fps(30))
    >>> float(objective(task, task.reference[None, :])[0])
    0.0
    """

    velocity_weight: float
    smoothing: float = SMOOTHING_FLOOR_S

    def __post_init__(self):
        w = self.velocity_weight
        if isinstance(w, bool) or not isinstance(w, (int, float)) or not (np.isfinite(w) and 0 <= w <= 100):
            raise ParameterError(f"velocity weight = {w!r}; allowed: a number from 0 to 100 (0 = position ERR only)")
        _check(1.0, self.smoothing)

    def __call__(self, task: Any, theta: np.ndarray) -> float | np.ndarray:
        err = SEARCH_ERROR(task.reference, theta)
        if self.velocity_weight == 0:
            return err
        return err + self.velocity_weight * velocity_error(task.reference, theta, task.dt, smoothing=self.smoothing)
