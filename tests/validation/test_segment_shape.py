"""The learned segment shape, the transfer yardstick of validation/generalisation.py: exact tiny cases."""

import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "validation"))

import generalisation as G  # noqa: E402
from snnctl.motion.baselines import linear  # noqa: E402
from snnctl.motion.triggers import Triggers  # noqa: E402

TIMES = np.array([0.0, 0.3, 0.7, 1.2, 1.5])
VALUES = np.array([0.0, 0.8, -0.4, 0.1, 0.5])


def _task(shape):
    """A track that follows ``shape`` (a function of τ in [0, 1]) between the triggers TIMES/VALUES."""
    t = np.arange(0.0, 1.5 + 1e-9, 1e-3)
    tr = Triggers(times=TIMES, values=VALUES, indices=-np.ones(TIMES.size, dtype=int))
    k = np.clip(np.searchsorted(TIMES, t, side="right") - 1, 0, TIMES.size - 2)
    tau = (t - TIMES[k]) / np.diff(TIMES)[k]
    return SimpleNamespace(t=t, triggers=tr, reference=VALUES[k] + np.diff(VALUES)[k] * shape(tau))


def test_a_linear_track_gives_the_linear_in_betweener():
    task = _task(lambda tau: tau)
    h = G.segment_shape_fit([task], bins=10)
    assert h == pytest.approx((np.arange(10) + 0.5) / 10, abs=2e-3)
    assert G.segment_shape(task.triggers, task.t, h) == pytest.approx(linear(task.triggers, task.t), abs=2e-3)


def test_a_shared_ease_in_out_is_recovered_and_reproduced():
    def ease(tau):
        return 3 * tau**2 - 2 * tau**3

    task = _task(ease)
    h = G.segment_shape_fit([task], bins=20)
    centres = (np.arange(20) + 0.5) / 20
    assert h == pytest.approx(ease(centres), abs=5e-3)
    out = G.segment_shape(task.triggers, task.t, h)
    assert np.max(np.abs(out - task.reference)) < 0.01
    # and it differs from linear interpolation, which it should beat on this track
    assert np.mean(np.abs(out - task.reference)) < 0.2 * np.mean(np.abs(linear(task.triggers, task.t)
                                                                        - task.reference))


def test_fitting_on_two_tracks_is_their_least_squares_compromise():
    a, b = _task(lambda tau: tau), _task(lambda tau: tau**2)
    h = G.segment_shape_fit([a, b], bins=5)
    ha, hb = G.segment_shape_fit([a], bins=5), G.segment_shape_fit([b], bins=5)
    # the same triggers in both: the least-squares shape is the mean of the two shapes, bin by bin
    assert h == pytest.approx((ha + hb) / 2, abs=1e-9)
    assert np.all(np.minimum(ha, hb) <= h + 1e-12) and np.all(h <= np.maximum(ha, hb) + 1e-12)


def test_the_drive_alone_yardstick_is_the_eased_interpolant_fitted_on_other_tracks():
    def smooth(tau):
        return 3 * tau**2 - 2 * tau**3

    eased, straight = _task(smooth), _task(lambda tau: tau)
    err = np.mean(np.abs(linear(eased.triggers, eased.t) - eased.reference)) / np.ptp(eased.reference)
    # fitted on the track itself: the default search's co-articulated ease, pulled toward linear by its ridge,
    # comes close to the smoothstep it is made of (the one pair, unpulled, would reproduce it exactly)
    assert G.ease_alone([eased], eased) < 0.5 * err
    # fitted on a straight track, it is linear interpolation on the eased one, and worse
    assert G.ease_alone([straight], eased) == pytest.approx(err, rel=1e-9) and err > 0.01
