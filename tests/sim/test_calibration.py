"""The calibration properties (a)-(e) of docs/model.md, as assertions on both calibrated parameter sets.

(a) is the paper's Fig. 3 claim; it holds for the absolute set (the paper's search). The range-normalised set
trades it for a slow facilitation that shapes movements between trigger points (docs/model.md): there the
facilitating words are slower on a step, which the test states.
"""

import numpy as np
import pytest

from snnctl.network import genome_graph
from snnctl.sim import ABSOLUTE_PARAMS, DEFAULT_PARAMS, simulate
from snnctl.sim.metrics import initial_jerk, step_metrics

T0, N = 100, 1000


SETS = {"absolute": ABSOLUTE_PARAMS, "range": DEFAULT_PARAMS}


def _run(genomes, amp, params=DEFAULT_PARAMS):
    td = np.zeros(N)
    td[T0:] = amp
    res = simulate([genome_graph(g) for g in genomes], td, theta0=0.0, params=params)
    return res.theta


def test_a_fig3_longest_word_closest_to_step():
    words = [[0, 0, 0, 0, 0, 1, 1], [1, 0, 1, 1, 0, 15, 15], [1, 1, 1, 1, 1, 50, 50]]
    errs = [step_metrics(x, amp=0.5, t0=T0)["err"] for x in _run(words, 0.5, ABSOLUTE_PARAMS)]
    assert errs[2] < errs[1] < errs[0], errs
    slow = [step_metrics(x, amp=0.5, t0=T0)["err"] for x in _run(words, 0.5, DEFAULT_PARAMS)]
    assert slow[1] < slow[0] and slow[2] < slow[0] and slow[2] > errs[2], slow


def test_b_facilitation_gradual_onset():
    for n in (20, 50):
        th = _run([[0, 0, 0, 0, 0, n, n], [0, 1, 1, 0, 0, n, n]], 0.5, ABSOLUTE_PARAMS)
        j_static, j_fac = (initial_jerk(x, t0=T0) for x in th)
        assert j_fac < 0.7 * j_static, (n, j_static, j_fac)


def _speed_peak(theta, t0=T0, smooth=10):
    v = np.convolve(np.diff(theta[t0:]), np.ones(smooth) / smooth, mode="same")
    return int(np.argmax(np.abs(v)))


def test_b_range_set_facilitation_moves_the_speed_peak_into_the_movement():
    # the range set's facilitation (333-ms time constant) builds speed up over the movement: the peak of the
    # speed comes later, as in human movements between trigger points (docs/model.md)
    for n in (20, 50):
        plain, fac = _run([[0, 0, 0, 0, 0, n, n], [0, 1, 1, 0, 0, n, n]], 0.5, DEFAULT_PARAMS)
        assert _speed_peak(fac) > _speed_peak(plain) + 20, (n, _speed_peak(plain), _speed_peak(fac))


@pytest.mark.parametrize("n", [20, 50])
def test_c_range_adaptation(n):
    for amp in (0.1, 1.0):
        th = _run([[0, 0, 0, 0, 0, n, n], [0, 0, 0, 1, 1, n, n]], amp)
        plain, psi = (step_metrics(x, amp=amp, t0=T0) for x in th)
        assert abs(psi["final"] - 1) < 0.05 and psi["overshoot"] < 0.1, (amp, psi)
        # psi never overshoots more than the plain word, up to one joint step (the plant's quantum)
        slack = DEFAULT_PARAMS.step / amp + 1e-12
        assert psi["overshoot"] <= plain["overshoot"] + slack, (amp, plain, psi)


def test_d_speed_feedback_reduces_overshoot():
    th = _run([[0, 0, 0, 0, 0, 50, 50], [1, 0, 0, 0, 0, 50, 50]], 0.5)
    plain, damped = (step_metrics(x, amp=0.5, t0=T0) for x in th)
    assert plain["overshoot"] > 0 and damped["overshoot"] < 0.5 * plain["overshoot"], (plain, damped)


def test_e_larger_pools_move_faster():
    sizes = (1, 5, 10, 15, 20, 35, 50)
    th = _run([[0, 0, 0, 0, 0, n, n] for n in sizes], 0.5)
    t90 = [step_metrics(x, amp=0.5, t0=T0)["t90"] for x in th]
    assert all(a > b for a, b in zip(t90, t90[1:])), t90
