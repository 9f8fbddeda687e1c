"""Reference and Brian2 (numpy target) agree spike for spike and in θ to 1e-9 (a fast seeded subset)."""

import numpy as np
import pytest

from snnctl.lang import PAPER_GENOMES as _PAPER
from snnctl.lang import genome_to_word
from snnctl.network import word_to_graph
from snnctl.sim import simulate
from snnctl.sim.parity_cases import compare, knee_angle, make_inputs

N_STEPS = 300
PAPER_GENOMES = list(_PAPER.values())


def genome_graph(genome, seed=0, **genes):
    return word_to_graph(genome_to_word(genome), seed=seed, **genes)


def _words(n, seed):
    from snnctl.lang import sample_words
    from snnctl.network import word_to_graph

    return [word_to_graph(w, seed=seed + i) for i, w in enumerate(sample_words(n, seed=seed))]


def test_parity_paper_words_many_inputs():
    graphs, inputs = [], []
    for g in PAPER_GENOMES:
        for x in make_inputs(N_STEPS, seed=1)[:5]:
            graphs.append(genome_graph(g))
            inputs.append(x)
    inputs.append(knee_angle(N_STEPS))
    graphs.append(genome_graph(PAPER_GENOMES[2]))
    r = compare(graphs, np.array(inputs), backend="brian2")
    assert r["identical"] == r["cases"], r
    assert r["max_theta_diff"] == 0.0


def test_parity_random_words():
    graphs = _words(12, seed=7)
    xs = make_inputs(N_STEPS, seed=2)
    td = np.array([xs[i % len(xs)] for i in range(len(graphs))])
    r = compare(graphs, td, backend="brian2")
    assert r["identical"] == r["cases"], r
    assert r["max_theta_diff"] == 0.0


def test_parity_recorded_state():
    g = genome_graph([1, 1, 0, 1, 0, 10, 5])
    td = make_inputs(200, seed=3)[0]
    a = simulate(g, td, record=("u", "v"))
    b = simulate(g, td, record=("u", "v"), backend="brian2")
    assert np.array_equal(a.states["u"][0], b.states["u"][0])
    assert np.array_equal(a.states["v"][0], b.states["v"][0])


@pytest.mark.slow
def test_parity_cython_smoke():
    graphs = [genome_graph(g) for g in PAPER_GENOMES]
    r = compare(graphs, np.array(make_inputs(200, seed=4)[:3]), backend="brian2-cython")
    assert r["identical"] == r["cases"], r


def test_compiled_loop_matches_the_numpy_loop_bit_for_bit():
    from snnctl.sim import reference
    from snnctl.sim.kernel import simulate_compiled
    graphs = _words(25, seed=11) + [genome_graph(g) for g in PAPER_GENOMES]
    xs = make_inputs(N_STEPS, seed=5)
    td = np.array([xs[i % len(xs)] for i in range(len(graphs))])
    from snnctl.sim import DEFAULT_PARAMS

    # the defaults, and edge values of the dynamics (no facilitation decay, a non-zero start, no inhibition)
    for params in (DEFAULT_PARAMS, DEFAULT_PARAMS.replace(d_fac=1.0, f0=0.3, U_PSI=0.0)):
        net = reference.compile_batch(graphs, params)
        a = reference.simulate(net, td, engine="numpy")
        b = simulate_compiled(net, td)
        assert np.array_equal(a["spikes"], b["spikes"]) and a["spikes"].any()
        assert np.array_equal(a["theta"], b["theta"])
        assert np.array_equal(reference.simulate(net, td, spikes=False)["theta"], a["theta"])


@pytest.mark.parametrize("backend", ["reference", "brian2"])
def test_theta_only_runs_give_the_same_theta(backend):
    graphs = _words(6, seed=13)
    td = make_inputs(N_STEPS, seed=6)[0]
    full = simulate(graphs, td, backend=backend)
    lean = simulate(graphs, td, backend=backend, spikes=False)
    assert lean.spikes is None and np.array_equal(lean.theta, full.theta)


def test_a_parameter_change_reaches_every_engine():
    # a constant of Eq. 3 lives in one place (its Params field): changing it changes the specification, the
    # compiled loop and Brian2 alike, and they stay bit-identical
    from snnctl.sim import DEFAULT_PARAMS, reference

    graphs = [genome_graph((0, 1, 1, 0, 0, 20, 20)), genome_graph((1, 1, 0, 1, 1, 35, 15), seed=2)]
    td = np.array(make_inputs(N_STEPS, seed=8)[:2])
    faster = DEFAULT_PARAMS.replace(d_fac=0.97, U_fac=0.045)
    a = simulate(graphs, td, params=DEFAULT_PARAMS)
    b = simulate(graphs, td, params=faster)
    assert not np.array_equal(a.theta, b.theta)
    net = reference.compile_batch(graphs, faster)
    spec = reference.simulate(net, td, engine="numpy")
    assert np.array_equal(spec["theta"], b.theta)
    r = compare(graphs, td, backend="brian2", params=faster)
    assert r["identical"] == r["cases"] and r["max_theta_diff"] == 0.0


def test_continuous_genes_and_scale_stay_bit_identical_across_backends():
    graphs = [genome_graph((1, 0, 1, 1, 0, 15, 15), gain=1.7, speed=0.6, scale=0.4),
              genome_graph((0, 1, 1, 0, 1, 50, 5), gain=0.5, speed=2.5, scale=1.9)]
    td = np.array(make_inputs(N_STEPS, seed=9)[:2])
    r = compare(graphs, td, backend="brian2")
    assert r["identical"] == r["cases"] and r["max_theta_diff"] == 0.0 and r["n_spikes"] > 0
