"""The calibration properties (a)-(e) of issue #3, as assertions on the default parameters."""

import numpy as np
import pytest

from snnctl.sim import DEFAULT_PARAMS, simulate
from snnctl.sim._fixtures import genome_graph
from snnctl.sim.metrics import initial_jerk, step_metrics

T0, N = 100, 1000


def _run(genomes, amp):
    td = np.zeros(N)
    td[T0:] = amp
    res = simulate([genome_graph(g) for g in genomes], td, theta0=0.0)
    return res.theta


def test_a_fig3_longest_word_closest_to_step():
    th = _run([[0, 0, 0, 0, 0, 1, 1], [1, 0, 1, 1, 0, 15, 15], [1, 1, 1, 1, 1, 50, 50]], 0.5)
    errs = [step_metrics(x, amp=0.5, t0=T0)["err"] for x in th]
    assert errs[2] < errs[1] < errs[0], errs


def test_b_facilitation_gradual_onset():
    for n in (20, 50):
        th = _run([[0, 0, 0, 0, 0, n, n], [0, 1, 1, 0, 0, n, n]], 0.5)
        j_static, j_fac = (initial_jerk(x, t0=T0) for x in th)
        assert j_fac < 0.7 * j_static, (n, j_static, j_fac)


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
