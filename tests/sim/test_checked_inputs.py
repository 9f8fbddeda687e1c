"""What the simulators trust, checked: a compiled Batch against the params it is run with, the caches keyed on
values (never on a hash or on a mutable object's identity), Params from numbers and mappings, input shapes."""

import math
import pickle
import sys

import numpy as np
import pytest

from snnctl.errors import GraphError, ParameterError, SimulationInputError
from snnctl.lang import genome_to_word, parse_word
from snnctl.network import genome_graph, word_to_graph
from snnctl.sim import ABSOLUTE_PARAMS, DEFAULT_PARAMS, Params, simulate
from snnctl.sim.inputs import read_angle_csv
from snnctl.sim.kernel import simulate_compiled, simulate_pruned
from snnctl.sim.reference import assemble, compile_batch, graph_digest, graph_template
from snnctl.sim.reference import simulate as ref_simulate

G = genome_graph([1, 0, 1, 1, 0, 15, 15])
TD = np.full(120, 0.3)


# ---------------------------------------------------------------------------------------- a Batch and its params

def test_a_batch_is_run_only_with_the_params_it_was_compiled_with():
    other = DEFAULT_PARAMS.replace(dt=0.002, k_in=5.0)
    net = compile_batch([G], other)
    for backend in ("reference", "brian2"):  # refused before any backend runs (Brian2 reads dt from params)
        with pytest.raises(ParameterError) as exc:
            simulate(net, TD, backend=backend)  # the default params
        msg = str(exc.value)
        assert "dt 0.002 against 0.001" in msg and "k_in 5.0 against 4.0" in msg and "params=batch.params" in msg
    ok = simulate(net, TD, params=other, theta0=0.0)
    assert ok.params == other and float(ok.t[1]) == 0.002
    assert np.array_equal(ok.theta, simulate(G, TD, params=other, theta0=0.0).theta)


def test_a_batch_of_an_equal_params_object_is_accepted():
    net = compile_batch([G], Params(**DEFAULT_PARAMS.to_dict()))
    assert net.params == DEFAULT_PARAMS and net.params is not DEFAULT_PARAMS
    simulate(net, TD, spikes=False)


def test_templates_of_other_params_are_not_assembled_together():
    a, b = graph_template(G, DEFAULT_PARAMS), graph_template(G, ABSOLUTE_PARAMS)
    with pytest.raises(ParameterError, match=r"template 1 was compiled with other parameters .*k_in 8.0 against 4.0"):
        assemble([a, b], DEFAULT_PARAMS)
    assert assemble([a, a], DEFAULT_PARAMS).n_ctrl == 2


def test_params_must_be_params():
    with pytest.raises(ParameterError, match="params is a dict"):
        simulate(G, TD, params=DEFAULT_PARAMS.to_dict())


# ---------------------------------------------------------------------------------------- caches keyed on values

def test_graphs_whose_old_hash_collides_get_their_own_template():
    # hash(0) == hash(P) for CPython's modulus P: under a cache keyed on hash() the second graph was served the
    # first one's layout (its MNs in the other order)
    P = sys.hash_info.modulus
    assert hash(0) == hash(P)
    a = word_to_graph(parse_word("net theta_d -> theta { bus + { ff eN => syn MN[2] } bus - { ff eN => syn MN[2] } }"))
    b = a.copy()
    b.nodes["-/MN0"]["index"] = P
    assert hash(("-/MN0", ("index", 0), ("kind", "MN"))) == hash(("-/MN0", ("index", P), ("kind", "MN")))
    assert graph_digest(a) != graph_digest(b)
    na, nb = compile_batch([a]), compile_batch([b])
    assert na.node_ids[0][-2:] == ("-/MN0", "-/MN1") and nb.node_ids[0][-2:] == ("-/MN1", "-/MN0")


def test_content_that_compares_equal_but_differs_is_not_shared():
    # 0.0 == -0.0 and 1 == 1.0 == True: a key compared with == would share these; the digest tells them apart
    a = genome_graph([0, 0, 0, 0, 0, 5, 5])
    b = a.copy()
    for u, v, d in b.edges(data=True):
        if d["kind"] == "motor":
            b.edges[u, v].update(W=-0.0, weight=-0.0)
    c = b.copy()
    for u, v, d in c.edges(data=True):
        if d["kind"] == "motor":
            c.edges[u, v].update(W=0.0, weight=0.0)
    assert len({graph_digest(a), graph_digest(b), graph_digest(c)}) == 3
    assert np.all(np.signbit(compile_batch([b]).syn_W)) and not np.any(np.signbit(compile_batch([c]).syn_W))
    d = a.copy()
    d.edges["theta_d", "+/eN0"]["sign"] = 1.0  # the same model: another key, the same template values
    assert graph_digest(d) != graph_digest(a)
    assert np.array_equal(compile_batch([d]).a_in, compile_batch([a]).a_in)


def test_equality_not_the_hash_of_params_decides_a_cache_hit():
    from snnctl.search.evaluate import candidate_template

    p = DEFAULT_PARAMS.replace(k_in=8.0)
    object.__setattr__(p, "_hash", hash(DEFAULT_PARAMS))  # the same bucket as the defaults
    assert hash(p) == hash(DEFAULT_PARAMS) and p != DEFAULT_PARAMS
    base = compile_batch([G], DEFAULT_PARAMS)
    other = compile_batch([G], p)
    assert np.array_equal(other.a_in, 2 * base.a_in) and other.params == p
    key = ((1, 0, 1, 1, 0, 15, 15), 0, 1.0, 1.0, 1.0)
    assert np.array_equal(candidate_template(*key, p).a_in, 2 * candidate_template(*key, DEFAULT_PARAMS).a_in)


def test_a_cached_template_cannot_be_changed_by_a_caller():
    t = graph_template(G)
    for name in ("kind", "a_in", "a_d", "act", "post", "pre", "W", "skind", "fac", "psi"):
        assert not getattr(t, name).flags.writeable, name
    with pytest.raises(ValueError):
        t.W[0] = 5.0


def test_an_unhashable_attribute_compiles_without_the_cache():
    g = G.copy()
    g.graph["note"] = {1, 2}  # a set has no JSON form
    assert graph_digest(g) is None
    assert np.array_equal(simulate(g, TD).theta, simulate(G, TD).theta)


# ---------------------------------------------------------------------------------------- Params

def test_params_pickle_carries_values_not_a_hash():
    p = DEFAULT_PARAMS.replace(k_in=6.0)
    assert set(p.__getstate__()) == set(p.to_dict())
    q = pickle.loads(pickle.dumps(p))
    assert q == p and hash(q) == hash(p) and q.k_in == 6.0


def test_equal_params_hold_the_same_floats():
    p = Params(f0=-0.0, k_d=-0.0)
    assert p == Params(f0=0.0, k_d=0.0) and math.copysign(1.0, p.f0) == 1.0 and math.copysign(1.0, p.k_d) == 1.0


def test_params_take_numpy_numbers_but_not_bools():
    assert Params(k_in=np.float64(4.0), dt=np.float64(0.001)) == DEFAULT_PARAMS
    assert Params(vth_MN=np.int64(1)) == DEFAULT_PARAMS
    for bad in (np.bool_(True), True, "4", None):
        with pytest.raises(ParameterError, match="is not a number"):
            Params(k_in=bad)


@pytest.mark.parametrize("data, words", [
    ([1, 2], ["params is [1, 2]", "allowed an object with the fields dt"]),
    ({**DEFAULT_PARAMS.to_dict(), "bogus": 1}, ["params: unknown field 'bogus'", "allowed dt, du_eN"]),
    ({k: v for k, v in DEFAULT_PARAMS.to_dict().items() if k != "k_in"},
     ["params: missing field 'k_in'", "nothing is filled with today's defaults"]),
    ({**DEFAULT_PARAMS.to_dict(), "k_in": float("nan")}, ["params: Params.k_in = nan is out of range"]),
    ({**DEFAULT_PARAMS.to_dict(), "d_fac": 2.0}, ["params: Params.d_fac = 2.0 is out of range", "<= 1"]),
    ({**DEFAULT_PARAMS.to_dict(), "dt": "fast"}, ["params: Params.dt = 'fast' is not a number"]),
])
def test_params_from_a_mapping(data, words):
    with pytest.raises(ParameterError) as exc:
        Params.from_dict(data)
    assert all(w in str(exc.value) for w in words), str(exc.value)


def test_params_from_a_complete_mapping_is_that_model():
    d = ABSOLUTE_PARAMS.to_dict()
    assert Params.from_dict(d) == ABSOLUTE_PARAMS
    assert Params.from_dict({k: int(v) if v == int(v) else v for k, v in d.items()}) == ABSOLUTE_PARAMS


# ---------------------------------------------------------------------------------------- inputs

def test_record_may_be_any_iterable():
    res = simulate(G, TD, record=(name for name in ("u", "v")))
    assert set(res.states) == {"u", "v"}


@pytest.mark.parametrize("theta0, words", [([0.0, 1.0], ["theta0 has shape (2,)", "one per controller (1,)"]),
                                           ("a", ["theta0 of type str"]), (float("nan"), ["not finite"])])
def test_theta0_is_checked(theta0, words):
    with pytest.raises(ParameterError) as exc:
        simulate(G, TD, theta0=theta0)
    assert all(w in str(exc.value) for w in words), str(exc.value)


def test_the_engines_check_shapes_the_compiled_loop_would_read_past():
    net = compile_batch([G, G, G])
    for run in (lambda td: simulate_compiled(net, td), lambda td: ref_simulate(net, td, engine="numpy"),
                lambda td: simulate_pruned(net, td, np.zeros(td.shape[-1]), keep=1)):
        for td in (np.zeros((2, 50)), np.zeros((3, 0)), np.zeros((3, 4, 5))):
            with pytest.raises(SimulationInputError, match="theta_d has shape"):
                run(td)
    with pytest.raises(ParameterError, match=r"theta0 has shape \(2,\)"):
        simulate_compiled(net, np.zeros((3, 50)), theta0=[0.0, 1.0])
    one = simulate_compiled(net, np.full(50, 0.2), theta0=0.0)["theta"]
    assert np.array_equal(one, simulate_compiled(net, np.full((3, 50), 0.2), theta0=[0.0, 0.0, 0.0])["theta"])


def test_a_binary_angle_file_is_refused(tmp_path):
    p = tmp_path / "a.csv"
    p.write_bytes(b"\xff\xfe\x00\x01")
    with pytest.raises(SimulationInputError, match="a.csv: not a text file"):
        read_angle_csv(p)


def test_a_graph_the_compiler_refuses_names_its_place_in_the_batch():
    bad = G.copy()
    bad.edges["+/eN0", "+/MN0"]["W"] = None
    with pytest.raises(GraphError, match=r"^graph 2: edge '\+/eN0' -> '\+/MN0' \(motor\): field 'W' is None"):
        simulate([G, G, bad], TD)
    assert word_to_graph(genome_to_word([1, 0, 1, 1, 0, 15, 15])).edges["+/eN0", "+/MN0"]["W"] is not None


@pytest.mark.parametrize("theta_d", [["0.1"] * 5, [True] * 5, [None, 0.1], np.array(["0.1"] * 5)])
def test_desired_angles_that_numpy_would_convert_silently_are_refused(theta_d):
    with pytest.raises(SimulationInputError, match="is not an array of numbers"):
        simulate(G, theta_d)
    with pytest.raises(ParameterError, match="theta0 of type str is not a number"):
        simulate(G, TD, theta0="0.1")
    assert simulate(G, np.zeros(5, dtype=np.int64), theta0=0).theta.shape == (1, 5)


def test_a_drawing_of_a_malformed_graph_is_a_graph_error():
    from snnctl.network import draw_graph

    bad = G.copy()
    del bad.nodes["+/eN0"]["bus"]
    with pytest.raises(GraphError, match=r"node '\+/eN0': missing field 'bus'"):
        draw_graph(bad)
