"""Hand-computed few steps of one LIF neuron, one facilitating synapse and one PSI."""

import numpy as np
import pytest

from snnctl.errors import BackendError, GraphError, ParameterError, SimulationInputError
from snnctl.lang import genome_to_word, parse_word
from snnctl.network import word_to_graph
from snnctl.sim import DEFAULT_PARAMS, Params, available_backends, get_backend, simulate
from snnctl.sim.inputs import check_theta_d, input_from_spec, read_angle_csv
from snnctl.sim.reference import compile_batch, init_state, step
from snnctl.sim.reference import simulate as ref_simulate

P = DEFAULT_PARAMS


def graph_from_genome(genome, *, seed=0):
    return word_to_graph(genome_to_word(genome), seed=seed)


def graph_from_word(text, *, seed=0):
    return word_to_graph(parse_word(text), seed=seed)


# two ff paths on bus + (fac; adapt), one static on bus -, a dN on bus + only, pools 7 and 3
MULTI_PATH = """net theta_d -> theta {
  bus + { ff eN => syn fac  ff eN => syn adapt  fb dN => syn  MN[7] }
  bus - { ff eN => syn  MN[3] }
}"""


def _mn_and_en(net):
    ids = net.node_ids[0]
    return {nid: int(net.local[0][k]) for k, nid in enumerate(ids)}


def test_lif_en_closed_form():
    # eN of bus + with a constant error e: u(n) = sum_k du^k I, v(n) = v(n-1) dv + u(n), reset at v_th.
    g = graph_from_genome([0, 0, 0, 0, 0, 1, 1])
    net = compile_batch([g], P)
    pos = _mn_and_en(net)
    e = 0.01
    st = init_state(net, 0.0)
    drive = e * P.k_in
    u = v = 0.0
    for n in range(60):
        st = step(st, np.array([e]), net)
        u = u * P.du_eN + drive
        v = v * P.dv_eN + u
        fired = v >= P.vth_eN
        if fired:
            v = 0.0
        assert st.u[pos["+/eN0"]] == u
        assert st.v[pos["+/eN0"]] == v
        assert bool(st.s[pos["+/eN0"]]) == fired
        if fired:
            break
    assert fired, "a 10 mrad error must make the eN fire within 60 steps"
    assert not st.s[pos["-/eN0"]]


def test_facilitation_one_synapse():
    g = graph_from_genome([0, 1, 0, 0, 0, 1, 1])
    net = compile_batch([g], P)
    pos = _mn_and_en(net)
    k = int(np.flatnonzero((net.syn_pre == pos["+/eN0"]) & (net.syn_post == pos["+/MN0"]))[0])
    st = init_state(net, 0.0)
    f = P.f0
    W = g.edges["+/eN0", "+/MN0"]["W"]
    for n in range(200):
        st = step(st, np.array([1.0]), net)   # large error: the eN fires at full rate
        f = f * P.d_fac
        if st.s[pos["+/eN0"]]:
            f = min(f + P.U_fac, P.f_max)
        assert st.f[k] == f
        expected_isyn = (W * f) * 1.0 if st.s[pos["+/eN0"]] else 0.0
        assert st.isyn[pos["+/MN0"]] == expected_isyn
    # at the eN's full rate f follows U_fac * (1 - d_fac**n) / (1 - d_fac), below f_max
    assert 0.5 * P.U_fac * (1 - P.d_fac ** 200) / (1 - P.d_fac) < f <= P.f_max


def test_psi_inhibition_one_eN():
    g = graph_from_genome([0, 0, 0, 1, 0, 1, 1])
    net = compile_batch([g], P)
    pos = _mn_and_en(net)
    st = init_state(net, 0.0)
    h = 0.0
    W = g.edges["+/eN0", "+/MN0"]["W"]
    fired = 0
    for n in range(300):
        st = step(st, np.array([1.0]), net)
        h = h * P.d_PSI + P.U_PSI * float(st.s[pos["+/PSI0"]])
        fired += int(st.s[pos["+/PSI0"]])
        assert st.h[0] == h
        gval = max(P.g_max - h, 0.0)
        expect = (W * 1.0) * gval if st.s[pos["+/eN0"]] else 0.0
        assert st.isyn[pos["+/MN0"]] == expect
    assert fired > 10 and 0.0 < max(P.g_max - h, 0.0) < P.g_max


def test_step_and_simulate_agree():
    gs = [graph_from_genome([1, 1, 0, 1, 1, 5, 10], seed=3),
          graph_from_word(MULTI_PATH, seed=1)]
    net = compile_batch(gs, P)
    td = np.zeros((2, 150))
    td[:, 20:] = [[0.4], [-0.3]]
    out = ref_simulate(net, td, record=("u", "v"))
    st = init_state(net, td[:, 0])
    for n in range(150):
        assert np.array_equal(st.theta, out["theta"][:, n])
        st = step(st, td[:, n], net)
        assert np.array_equal(st.s, out["spikes"][n])
        assert np.array_equal(st.u, out["u"][n]) and np.array_equal(st.v, out["v"][n])


def test_params_validation():
    with pytest.raises(ParameterError, match=r"Params.step = -0.1 is out of range"):
        Params(step=-0.1)
    with pytest.raises(ParameterError, match="d_PSI"):
        DEFAULT_PARAMS.replace(d_PSI=float("nan"))
    with pytest.raises(ParameterError, match="no field 'bogus'"):
        DEFAULT_PARAMS.replace(bogus=1)
    assert Params() == DEFAULT_PARAMS


def test_backend_registry():
    assert {"reference", "brian2"} <= set(available_backends())
    with pytest.raises(BackendError, match="allowed 'reference', 'brian2'"):
        get_backend("nest")
    g = graph_from_genome([0, 0, 0, 0, 0, 1, 1])
    with pytest.raises(BackendError):
        simulate(g, np.zeros(10), backend="bogus")


def test_inputs_and_errors(tmp_path):
    assert input_from_spec("ramp:1:0:0.004", duration=0.005).tolist() == [0.0, 0.25, 0.5, 0.75, 1.0]
    s = input_from_spec("sine:1:250", duration=0.004)
    assert np.allclose(s, [0, 1, 0, -1], atol=1e-12)
    for bad, msg in [("step", "takes 1 to 2"), ("step:x", "'x' is not a number"), ("sine:1", "takes 2 to 3"),
                     ("step:nan", "not finite"), ("wave:1", "unknown kind 'wave'")]:
        with pytest.raises(SimulationInputError, match=msg):
            input_from_spec(bad, duration=1.0)
    for d in (0, -1.0):
        with pytest.raises(ParameterError, match="duration"):
            input_from_spec("step:1", duration=d)
    csv = tmp_path / "a.csv"
    csv.write_text("time,angle\n0,0\n0.002,0.2\n")
    assert np.allclose(read_angle_csv(csv, duration=0.004), [0, 0.1, 0.2, 0.2])
    csv.write_text("0,0\n0.001,nan\n")
    with pytest.raises(SimulationInputError, match="a.csv:2: .* NaN"):
        read_angle_csv(csv)
    csv.write_text("0,0,1\n")
    with pytest.raises(SimulationInputError, match="3 columns"):
        read_angle_csv(csv)
    with pytest.raises(SimulationInputError, match=r"shape \(2, 3, 1\)"):
        check_theta_d(np.zeros((2, 3, 1)), 2)
    with pytest.raises(SimulationInputError, match="NaN"):
        simulate(graph_from_genome([0, 0, 0, 0, 0, 1, 1]), [0.0, np.nan])


def test_one_input_for_every_controller_is_not_copied_and_gives_the_same_run():
    one = np.sin(np.linspace(0, 3, 400)) * 0.8
    td = check_theta_d(one, 2)
    assert td.shape == (2, 400) and td.strides[0] == 0 and not td.flags.writeable  # a view of the one row
    net = compile_batch([graph_from_genome(g) for g in ([1, 0, 1, 1, 0, 10, 15], [0, 1, 0, 1, 1, 5, 20])], P)
    for engine in ("numba", "numpy"):
        a = ref_simulate(net, td, engine=engine)
        b = ref_simulate(net, np.vstack([one, one]), engine=engine)
        assert np.ptp(a["theta"]) > 0 and a["spikes"].any()
        assert np.array_equal(a["theta"], b["theta"]) and np.array_equal(a["spikes"], b["spikes"])


def test_bad_graph():
    import networkx as nx

    with pytest.raises(GraphError, match="schema"):
        compile_batch([nx.DiGraph()], P)


def test_batching_equals_individual():
    gs = [graph_from_genome(g, seed=i) for i, g in enumerate(
        [[0, 0, 0, 0, 0, 1, 1], [1, 0, 1, 1, 0, 15, 15], [1, 1, 1, 1, 1, 50, 50], [0, 1, 1, 0, 1, 5, 35]])]
    gs.append(graph_from_word("""net theta_d -> theta {
      bus + { ff eN => syn fac  ff eN => syn fac adapt  fb dN => syn  MN[9] }
      bus - { ff eN => syn  ff eN => syn  fb dN => syn  MN[4] }
    }""", seed=5))
    rng = np.random.default_rng(0)
    td = np.cumsum(rng.normal(0, 0.01, (len(gs), 400)), axis=1)
    batch = simulate(gs, td, record=("u",))
    for b, g in enumerate(gs):
        one = simulate(g, td[b], record=("u",))
        assert np.array_equal(one.theta[0], batch.theta[b])
        assert one.spikes[0].keys() == batch.spikes[b].keys()
        for k in one.spikes[0]:
            assert np.array_equal(one.spikes[0][k], batch.spikes[b][k])
        assert np.array_equal(one.states["u"][0], batch.states["u"][b])


def test_a_graph_edited_in_place_is_compiled_afresh():
    # the compiled-graph cache keys on the graph's content, not on the object: an edit is never served stale
    g = graph_from_genome([0, 0, 0, 0, 0, 20, 20])
    td = np.full(300, 0.4)
    before = simulate(g, td, theta0=0.0).theta[0]
    assert before[-1] > 0.1
    for u, v, d in g.edges(data=True):
        if d.get("kind") == "motor":
            d["W"] = d["weight"] = 0.0
    after = simulate(g, td, theta0=0.0).theta[0]
    assert np.all(after == 0.0)
    g.nodes["theta"]["scale"] = 2.0  # and a change of a node attribute too
    for u, v, d in g.edges(data=True):
        if d.get("kind") == "motor":
            d["W"] = d["weight"] = 1.0
    doubled = simulate(g, td, theta0=0.0).theta[0]
    assert not np.array_equal(doubled, after) and not np.array_equal(doubled, before)
