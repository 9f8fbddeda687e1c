"""ERR (Eq. 5), baselines and resampling."""

import numpy as np
import pytest

from snnctl.errors import MotionError
from snnctl.motion import (
    SEARCH_ERROR,
    Triggers,
    cubic,
    err_mean,
    err_sum,
    find_triggers,
    linear,
    pchip,
    resample,
    to_frame_times,
)


def test_err_formulas():
    theta = np.array([0.0, 2.0, 4.0, 2.0])
    theta_c = theta + np.array([1.0, -1.0, 0.0, 2.0])
    assert err_sum(theta, theta_c) == pytest.approx(4.0 / 4.0)
    assert err_mean(theta, theta_c) == pytest.approx(1.0 / 4.0)
    assert SEARCH_ERROR is err_mean
    batch = np.stack([theta, theta_c])
    np.testing.assert_allclose(err_mean(theta, batch), [0.0, 0.25])


def test_err_flat_dof():
    flat = np.zeros(5)
    with pytest.raises(MotionError, match="'LeftHand.x'.*does not move"):
        err_mean(flat, flat + 0.1, dof="LeftHand.x")
    assert err_mean(flat, flat + 0.1, flat_tolerance=0.2) == pytest.approx(0.5)
    with pytest.raises(MotionError, match="finite"):
        err_sum(np.arange(3.0), np.array([0, np.nan, 1]))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("fn", [err_sum, err_mean])
def test_a_non_finite_sample_anywhere_is_refused(fn, bad):
    theta = np.arange(4.0)
    batch = np.vstack([theta, theta + 0.1, theta - 0.2])
    batch[2, 3] = bad  # one sample of the last track
    with pytest.raises(MotionError, match="'Knee.z'.*finite"):
        fn(theta, batch, dof="Knee.z")
    with pytest.raises(MotionError, match="finite"):
        fn(np.r_[theta[:3], bad], theta)
    np.testing.assert_array_equal(fn(theta, batch[:2]), [0.0, fn(theta, theta + 0.1)])


def test_baselines_pass_through_triggers():
    t = np.linspace(0, 2 * np.pi, 200)
    tr = find_triggers(t, np.sin(t))
    for f in (cubic, pchip, linear):
        np.testing.assert_allclose(f(tr, tr.times), tr.values, atol=1e-12)
        assert f(tr, t).shape == t.shape
    tr3 = Triggers([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 0.0, 1.0], [0, 1, 2, 3])
    assert pchip(tr3, [0.5])[0] <= 1.0
    with pytest.raises(MotionError, match="bc_type"):
        cubic(tr3, [0.5], bc_type="free")


def test_resample_round_trip(walk):
    t, v = resample(walk.times, walk.angles, 0.001)
    assert t[0] == walk.times[0] and t[-1] >= walk.times[-1] - 1e-9
    assert np.allclose(np.diff(t), 0.001)
    back = to_frame_times(t, v, walk.times)
    # frames (33.3 ms apart) do not fall on the 1 ms grid: linear-of-linear error stays well under 0.01 rad
    np.testing.assert_allclose(back, walk.angles, atol=0.01)
    ft = np.arange(20) * 0.04
    tg, vg = resample(ft, np.sin(ft), 0.01)
    np.testing.assert_allclose(to_frame_times(tg, vg, ft), np.sin(ft), atol=1e-12)
    with pytest.raises(MotionError, match="dt"):
        resample(walk.times, walk.angles, 0.0)
