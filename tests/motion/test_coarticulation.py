"""The co-articulated ease: a segment's tangents follow the speed of its neighbours (snnctl.motion.drive)."""

import numpy as np
import pytest

import snnctl.motion.drive as drive
from snnctl.errors import ParameterError
from snnctl.motion import Triggers
from snnctl.motion.drive import (
    COARTICULATION_RANGE,
    EASE_RANGE,
    check_ease,
    drive_signal,
    ease_interpolant,
    fit_ease,
    segment_tangents,
)


def _keys(seed, n=30):
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.08, 0.6, n)) - 0.3
    values = np.cumsum(rng.choice([-1.0, 1.0], n) * rng.uniform(0.05, 1.0, n))  # turning points mostly
    return Triggers(times, values, np.arange(n))


@pytest.mark.parametrize("seed", range(6))
def test_zero_gains_are_the_four_number_ease_exactly(seed):
    tr = _keys(seed)
    pairs = tuple(np.random.default_rng(seed).uniform(0, 3, 4))
    t = np.arange(tr.times[0] - 0.05, tr.times[-1] + 0.05, 1e-3)
    assert np.array_equal(ease_interpolant(tr, t, (*pairs, 0.0, 0.0)), ease_interpolant(tr, t, pairs))


@pytest.mark.parametrize("gains", [(0.5, 0.5), (-0.7, 0.3), (1.0, -1.0)])
def test_tangents_follow_the_neighbours_speed_and_stay_monotone(gains):
    tr = _keys(7)
    m_out, m_in = segment_tangents(tr, (1.0, 1.0, 1.0, 1.0, *gains))
    speed = np.abs(np.diff(tr.values)) / np.diff(tr.times)
    assert m_out[0] == 1.0 and m_in[-1] == 1.0  # no neighbour there
    assert np.all((m_out >= EASE_RANGE[0]) & (m_out <= EASE_RANGE[1]))
    assert np.all((m_in >= EASE_RANGE[0]) & (m_in <= EASE_RANGE[1]))
    # with a positive gain a segment after a faster one leaves its key faster than a straight line
    after_faster = speed[:-1] > speed[1:]
    assert np.all(np.sign(m_out[1:] - 1.0)[after_faster] == np.sign(gains[0]) * (m_out[1:][after_faster] != 1.0))
    t = np.arange(tr.times[0], tr.times[-1], 1e-3)
    x = ease_interpolant(tr, t, (1.0, 1.0, 1.0, 1.0, *gains))
    assert np.allclose(ease_interpolant(tr, tr.times, (1.0, 1.0, 1.0, 1.0, *gains)), tr.values, atol=1e-12)
    k = np.clip(np.searchsorted(tr.times, t, side="right") - 1, 0, len(tr.times) - 2)
    lo = np.minimum(tr.values[k], tr.values[k + 1]) - 1e-12
    hi = np.maximum(tr.values[k], tr.values[k + 1]) + 1e-12
    assert np.all((x >= lo) & (x <= hi))  # every segment between its keys: monotone within EASE_RANGE


def _unknowns(ease):
    """The fit's own unknowns: the rising pair, the falling pair's difference from it, the gains."""
    e = np.asarray(ease, dtype=float)
    return np.concatenate([e[:2], e[2:4] - e[:2], e[4:]])


def test_the_fit_finds_the_gains_that_made_a_track(monkeypatch):
    tr = _keys(3, n=60)
    t = np.arange(tr.times[0], tr.times[-1], 1e-3)
    made = (1.2, 1.4, 1.3, 1.1, 0.1, 0.08)  # no tangent of these keys reaches a bound
    x = ease_interpolant(tr, t, made)
    # without the pull toward linear the least squares recovers the six numbers
    monkeypatch.setattr(drive, "COARTICULATION_RIDGE", 1e-12)
    assert fit_ease([(tr, t, x)], coarticulated=True) == pytest.approx(made, abs=1e-6)
    # with it, the fit is pulled toward linear: closer to it than the truth, and on the truth's side
    monkeypatch.setattr(drive, "COARTICULATION_RIDGE", 0.3)
    got = _unknowns(fit_ease([(tr, t, x)], coarticulated=True))
    prior, true = _unknowns((1.0, 1.0, 1.0, 1.0, 0.0, 0.0)), _unknowns(made)
    assert 0 < np.linalg.norm(got - prior) < np.linalg.norm(true - prior)
    assert np.dot(got - prior, true - prior) > 0


def test_a_track_that_does_not_move_gets_linear():
    tr = Triggers(np.array([0.0, 1.0]), np.array([0.3, 0.3]), np.array([0, 1]))
    t = np.linspace(0, 1, 11)
    assert fit_ease([(tr, t, np.full(11, 0.3))], coarticulated=True) == (1.0, 1.0, 1.0, 1.0, 0.0, 0.0)
    assert fit_ease([], coarticulated=True) == (1.0, 1.0, 1.0, 1.0, 0.0, 0.0)


@pytest.mark.parametrize("ease, words", [
    ((1, 1, 1, 1, 0.2), ["two numbers", "four", "co-articulation gains"]),
    ((1, 1, 1, 1, 0.2, 1.5), [f"from {COARTICULATION_RANGE[0]:g} to {COARTICULATION_RANGE[1]:g}"]),
    ((1, 1, 1, 3.5, 0.2, 0.2), ["from 0 to 3"]),
    ((1, 1, 1, 1, float("nan"), 0.2), ["not allowed"]),
])
def test_bad_six_number_eases_are_refused(ease, words):
    with pytest.raises(ParameterError) as exc:
        check_ease("ease", ease)
    assert all(w in str(exc.value) for w in words), str(exc.value)
    tr = _keys(0)
    with pytest.raises(ParameterError):
        drive_signal(tr, np.linspace(0, 1, 5), "ease", 0.0, ease)
