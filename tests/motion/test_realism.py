"""Realism measures on analytic signals with known values: minimum-jerk segment, ramp, sine."""

import pickle

import numpy as np
import pytest
from scipy.integrate import quad

from snnctl.errors import MotionError, ParameterError
from snnctl.motion import load_bundled
from snnctl.motion.error import SEARCH_ERROR
from snnctl.motion.realism import (
    PositionVelocityError,
    dof_measures,
    ldlj,
    peak_fractions,
    peak_timing_error,
    segment_bounds,
    segment_smoothness,
    smoothing_for_fps,
    sparc,
    velocity,
    velocity_error,
)

DT = 1e-3


def min_jerk(duration=1.0, amplitude=1.0, dt=DT):
    t = np.arange(0.0, duration + dt / 2, dt)
    tau = t / duration
    x = amplitude * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
    v = amplitude / duration * 30 * tau**2 * (1 - tau) ** 2
    return t, x, v


def test_ldlj_of_minimum_jerk_is_minus_ln_204_8():
    # (T³/v_peak²)∫ jerk² dt = 720 / 1.875² = 204.8 for any amplitude and duration
    for duration, amplitude in ((1.0, 1.0), (0.4, 3.0), (2.0, 0.1)):
        _, x, v = min_jerk(duration, amplitude)
        assert ldlj(v, DT) == pytest.approx(-np.log(204.8), abs=2e-3)
        # from positions: three numerical derivatives, first-order at the ends, so looser
        assert ldlj(velocity(x, DT, smoothing=0.0), DT) == pytest.approx(-np.log(204.8), abs=0.05)


def test_ldlj_of_a_sine_over_one_period():
    # x = sin(2πt): jerk = -(2π)³cos, ∫jerk² = (2π)⁶/2, v_peak = 2π → DLJ = (2π)⁴/2
    t = np.arange(0.0, 1.0 + DT / 2, DT)
    v = 2 * np.pi * np.cos(2 * np.pi * t)
    assert ldlj(v, DT) == pytest.approx(-np.log((2 * np.pi) ** 4 / 2), abs=1e-3)


def _continuous_sparc(speed, duration, cutoff=10.0, threshold=0.05):
    """SPARC from the continuous Fourier transform (quadrature), independent of the FFT implementation."""
    def mag(f):
        re = quad(lambda t: speed(t) * np.cos(2 * np.pi * f * t), 0, duration)[0]
        im = quad(lambda t: speed(t) * np.sin(2 * np.pi * f * t), 0, duration)[0]
        return np.hypot(re, im)
    f = np.linspace(0, cutoff, 4001)
    m = np.array([mag(x) for x in f])
    m /= m.max()
    last = np.nonzero(m >= threshold)[0][-1]
    f, m = f[:last + 1], m[:last + 1]
    return -np.sum(np.sqrt((np.diff(f) / (f[-1] - f[0])) ** 2 + np.diff(m) ** 2))


def test_sparc_of_minimum_jerk_matches_the_continuous_transform():
    expected = _continuous_sparc(lambda t: 30 * t**2 * (1 - t) ** 2, 1.0)
    assert expected == pytest.approx(-1.41, abs=0.01)  # the value Balasubramanian et al. report
    _, _, v = min_jerk()
    assert sparc(v, DT) == pytest.approx(expected, abs=0.01)
    assert sparc(5 * v, DT) == pytest.approx(sparc(v, DT), abs=1e-12)  # dimensionless


def test_a_constant_speed_ramp_is_less_smooth_than_minimum_jerk():
    # linear interpolation moves at constant speed between triggers: a boxcar speed profile
    _, _, v = min_jerk()
    box = np.ones_like(v)
    assert sparc(box, DT) < sparc(v, DT) - 0.5


def test_a_profile_that_does_not_move_has_no_smoothness():
    zero = np.zeros(200)
    assert np.isnan(sparc(zero, DT)) and np.isnan(ldlj(zero, DT))
    t = np.arange(0.0, 1.0, DT)
    m = dof_measures(np.sin(np.pi * t), {"still": np.zeros_like(t)}, [0.0, 0.5, 0.999], DT, smoothing=0.0)
    assert np.isnan(m["still"]["sparc"]) and np.isnan(m["still"]["sparc_error"])
    assert m["still"]["velocity_error"] == pytest.approx(1.0)


def test_sparc_is_batched_along_the_last_axis():
    _, _, v = min_jerk()
    batch = np.vstack([v, np.ones_like(v), v**2])
    assert np.allclose(sparc(batch, DT), [sparc(row, DT) for row in batch])


def test_velocity_error_of_a_scaled_ramp_is_exactly_the_scale():
    t = np.arange(0.0, 1.0, DT)
    ramp = 2.0 * t
    for smoothing in (0.0, 0.01, 0.0167):
        assert velocity_error(ramp, 1.1 * ramp, DT, smoothing=smoothing) == pytest.approx(0.1, abs=1e-9)
        assert velocity_error(ramp, ramp, DT, smoothing=smoothing) == 0.0
    assert np.allclose(velocity(ramp, DT, smoothing=0.01)[50:-50], 2.0)
    assert velocity_error(ramp, np.full_like(ramp, 0.3), DT, smoothing=0.01) == pytest.approx(1.0)


def test_velocity_error_of_a_phase_shifted_sine():
    # mean|cos x − cos(x − φ)| / mean|cos x| = 2 sin(φ/2) over whole periods
    t = np.arange(0.0, 2.0, DT)
    ref = np.sin(2 * np.pi * t)
    phi = 0.3
    got = velocity_error(ref, np.sin(2 * np.pi * t - phi), DT, smoothing=0.0)
    assert got == pytest.approx(2 * np.sin(phi / 2), rel=2e-3)


def test_velocity_error_is_batched():
    t = np.arange(0.0, 1.0, DT)
    ref = np.sin(2 * np.pi * t)
    batch = np.vstack([ref, 0.5 * ref, np.zeros_like(ref)])
    got = velocity_error(ref, batch, DT, smoothing=0.01)
    assert got.shape == (3,) and np.allclose(got, [0.0, 0.5, 1.0])
    assert np.allclose(got, [velocity_error(ref, row, DT, smoothing=0.01) for row in batch])


def test_peak_timing_of_bell_shaped_segments():
    # speed ∝ τ^a (1 − τ)^b peaks at a / (a + b): minimum jerk (2, 2) at 0.5, (2, 4) at 1/3
    tau = np.linspace(0, 1, 601)
    speed = np.concatenate([tau**2 * (1 - tau) ** 2, tau[1:] ** 2 * (1 - tau[1:]) ** 4])
    bounds = np.array([[0, 601], [601, 1201]])
    assert peak_fractions(speed, bounds) == pytest.approx([0.5, 1 / 3], abs=2e-3)


def test_peak_timing_error_of_a_delayed_sine_segment():
    # triggers at the extrema of sin(πt) (t = 0.5, 1.5, 2.5); a track lagging by 0.1 s peaks 0.1 later in a 1 s segment
    t = np.arange(0.0, 3.0, DT)
    ref = np.sin(np.pi * t)
    late = np.sin(np.pi * (t - 0.1))
    bounds = segment_bounds([0.5, 1.5, 2.5], t.size, DT)
    assert bounds.tolist() == [[500, 1500], [1500, 2500]]
    assert peak_fractions(velocity(ref, DT, smoothing=0.01), bounds) == pytest.approx([0.5, 0.5], abs=2e-3)
    assert peak_timing_error(ref, late, DT, bounds, smoothing=0.01) == pytest.approx(0.1, abs=3e-3)


def test_smoothing_for_30_60_120_fps():
    assert smoothing_for_fps(30) == pytest.approx(1 / 60)
    assert smoothing_for_fps(60) == smoothing_for_fps(120) == 0.010


def test_smoothing_removes_the_resampling_corners_of_the_reference():
    # frames resampled linearly onto the 1-ms grid have a velocity jump at every frame; σ = smoothing_for_fps
    # brings their velocity within 3 % of a spline through the same frames
    from scipy.interpolate import CubicSpline

    from snnctl.motion import resample

    m = load_bundled("walk")
    x = m.dof("RightKnee.z")
    grid, lin = resample(m.times, x, DT)
    smooth = CubicSpline(m.times, x)(grid)
    sigma = smoothing_for_fps(m.fps)
    assert velocity_error(smooth, lin, DT, smoothing=sigma) < 0.03
    assert velocity_error(smooth, lin, DT, smoothing=0.0025) > 0.05


def test_dof_measures_of_the_reference_itself_are_zero_and_every_method_is_reported():
    t = np.arange(0.0, 2.0, DT)
    ref = np.sin(np.pi * t)
    lin = np.interp(t, [0, 0.5, 1.5, 1.999], ref[[0, 500, 1500, 1999]])
    m = dof_measures(ref, {"same": ref, "linear": lin}, [0.0, 0.5, 1.5, 1.999], DT, smoothing=0.01)
    assert m["same"]["velocity_error"] == 0 and m["same"]["peak_timing_error"] == 0 and m["same"]["sparc_error"] == 0
    assert m["reference"]["n_segments"] == 3
    assert m["linear"]["velocity_error"] > 0.1 and m["linear"]["sparc"] < m["reference"]["sparc"]
    assert set(m["linear"]) == {"velocity_error", "peak_timing_error", "sparc", "sparc_error", "ldlj", "peak_fraction"}


def test_segment_smoothness_per_segment():
    _, _, v = min_jerk()
    both = np.concatenate([v, v[1:]])
    bounds = np.array([[0, v.size], [v.size, both.size]])
    sp = segment_smoothness(both, DT, bounds)
    lj = segment_smoothness(both, DT, bounds, measure="ldlj")
    assert sp == pytest.approx([sparc(v, DT)] * 2, abs=0.01)
    assert lj == pytest.approx([-np.log(204.8)] * 2, abs=0.01)
    with pytest.raises(ParameterError, match="allowed: sparc, ldlj"):
        segment_smoothness(both, DT, bounds, measure="jerkiness")


@pytest.mark.parametrize("call,exc,message", [
    (lambda: velocity([0.0, np.nan, 1.0, 2.0], DT, smoothing=0.01), MotionError, "finite"),
    (lambda: velocity([0.0, 1.0], DT, smoothing=0.01), MotionError, "at least 3 samples"),
    (lambda: velocity(np.arange(5.0), DT, smoothing=-1), ParameterError, "smoothing = -1"),
    (lambda: velocity(np.arange(5.0), 0, smoothing=0.01), ParameterError, "dt = 0"),
    (lambda: velocity_error(np.zeros(10), np.arange(10.0), DT, smoothing=0.0), MotionError, "does not move"),
    (lambda: velocity_error(np.arange(10.0), np.arange(9.0), DT, smoothing=0.0), MotionError, "10 samples"),
    (lambda: smoothing_for_fps(0), ParameterError, "fps = 0"),
    (lambda: PositionVelocityError(-1), ParameterError, "velocity weight = -1"),
    (lambda: PositionVelocityError(float("nan")), ParameterError, "velocity weight = nan"),
])
def test_bad_input_names_what_is_allowed(call, exc, message):
    with pytest.raises(exc, match=message):
        call()


def test_position_velocity_objective():
    from snnctl.search import make_task

    task = make_task(load_bundled("walk"), "RightKnee.z")
    theta = np.vstack([task.reference, task.target, np.full_like(task.reference, task.reference.mean())])
    err = SEARCH_ERROR(task.reference, theta)
    vel = velocity_error(task.reference, theta, task.dt, smoothing=0.02)
    assert np.array_equal(PositionVelocityError(0.0)(task, theta), err)
    assert np.allclose(PositionVelocityError(0.5, smoothing=0.02)(task, theta), err + 0.5 * vel)
    objective = PositionVelocityError(0.5, smoothing=0.02)
    assert pickle.loads(pickle.dumps(objective)) == objective  # travels to worker processes
