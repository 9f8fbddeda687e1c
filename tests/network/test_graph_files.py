"""Malformed network graphs: a catalogue of damaged graph files, each refused with a GraphError naming the file,
the node or edge, the field and what is allowed — by the file reader and by the compiler both simulators use."""

import copy
import json
import math

import networkx as nx
import numpy as np
import pytest

from snnctl.errors import GraphError
from snnctl.lang import PAPER_GENOMES, Bus, FfPath, Word, genome_to_word, parse_word, sample_words
from snnctl.network import check_graph, genome_graph, graph_from_json, graph_to_data, word_to_graph
from snnctl.sim import DEFAULT_PARAMS, simulate
from snnctl.sim.reference import compile_batch

# two paths on bus + (fac; adapt: +/PSI1), a dN on each bus, pools 3 and 2
WORD = ("net theta_d -> theta { bus + { ff eN => syn fac  ff eN => syn adapt  fb dN => syn  MN[3] } "
        "bus - { ff eN => syn  fb dN => syn  MN[2] } }")
SOURCE = "net.json"


def _base():
    return graph_to_data(word_to_graph(parse_word(WORD), seed=2))


def _node(data, n):
    return next(x for x in data["nodes"] if x["id"] == n)


def _edge(data, u, v):
    return next(x for x in data["edges"] if x["source"] == u and x["target"] == v)


def _drop_edge(data, u, v):
    data["edges"].remove(_edge(data, u, v))
    if [u, v] in data["graph"]["feedback"]:
        data["graph"]["feedback"].remove([u, v])


def graph_attr(key, value):
    def f(d):
        if value is DELETE:
            del d["graph"][key]
        else:
            d["graph"][key] = value
    return f


def node_attr(n, key, value):
    def f(d):
        if value is DELETE:
            del _node(d, n)[key]
        else:
            _node(d, n)[key] = value
    return f


def edge_attr(u, v, key, value):
    def f(d):
        if value is DELETE:
            del _edge(d, u, v)[key]
        else:
            _edge(d, u, v)[key] = value
    return f


def top(key, value):
    def f(d):
        d[key] = value
    return f


def do(*steps):
    def f(d):
        for s in steps:
            s(d)
    return f


DELETE = object()
NAN = float("nan")
M = ("+/eN0", "+/MN0")  # a motor edge

# (id, mutation of the node-link data, key words of the message, also refused in memory by compile_batch)
CASES = [
    # --- the document
    ("graph-not-object", top("graph", []), ["field 'graph'", "object of graph attributes"], False),
    ("directed-false", top("directed", False), ["'directed'", "allowed true"], False),
    ("multigraph-true", top("multigraph", True), ["'multigraph'", "allowed false"], False),
    ("nodes-not-list", top("nodes", {}), ["'nodes' is not a list"], False),
    ("node-without-id", lambda d: d["nodes"][2].pop("id"), ["nodes[2] has no 'id'"], False),
    ("node-id-number", lambda d: d["nodes"][2].update(id=7), ["nodes[2]", "id 7 is not text"], False),
    ("node-twice", lambda d: d["nodes"].append(dict(d["nodes"][2])), ["node '+/MN0' is listed twice"], False),
    ("edge-without-source", lambda d: d["edges"][0].pop("source"), ["edges[0] has no 'source'"], False),
    ("edge-to-missing-node", lambda d: d["edges"][0].update(target="+/MN99"),
     ["edges[0]", "'+/MN99' is not a node"], False),
    ("edge-twice", lambda d: d["edges"].append(dict(d["edges"][0])),
     ["edge 'theta_d' -> '+/eN0' is listed twice"], False),
    # --- graph attributes
    ("schema-missing", graph_attr("schema", DELETE), ["graph attribute 'schema' is missing", "allowed 1"], True),
    ("schema-text", graph_attr("schema", "1"), ["schema '1' is not supported"], True),
    ("schema-float", graph_attr("schema", 1.0), ["schema 1.0 is not supported"], True),
    ("schema-true", graph_attr("schema", True), ["schema True is not supported"], True),
    ("feedback-missing", graph_attr("feedback", DELETE),
     ["graph: missing field 'feedback'", "[u, v] pairs"], True),
    ("feedback-text", graph_attr("feedback", "theta"), ["field 'feedback' is 'theta'", "[u, v] pairs"], True),
    ("feedback-not-a-loop-edge", lambda d: d["graph"]["feedback"].append(["theta", "+/MN0"]),
     ["lists ['theta', '+/MN0']", "not a feedback or derivative edge"], True),
    ("feedback-incomplete", lambda d: d["graph"]["feedback"].pop(),
     ["does not list every feedback and derivative edge", "missing ['theta', '-/dN']"], True),
    ("feedback-twice", lambda d: d["graph"]["feedback"].append(["theta", "+/eN0"]), ["listed twice"], True),
    ("input-missing", graph_attr("input", DELETE), ["graph: missing field 'input'", "input node"], True),
    ("output-an-MN", graph_attr("output", "+/MN0"), ["field 'output' is '+/MN0'", "joint node"], True),
    ("output-unknown", graph_attr("output", "knee"), ["field 'output' is 'knee'"], True),
    ("seed-negative", graph_attr("seed", -1), ["field 'seed' is -1", "whole number >= 0"], True),
    ("genome-text", graph_attr("genome", "1,0,1"), ["field 'genome' is '1,0,1'"], True),
    ("word-number", graph_attr("word", 3), ["field 'word' is 3"], True),
    # --- nodes
    ("kind-missing", node_attr("+/MN1", "kind", DELETE), ["node '+/MN1'", "missing field 'kind'", "eN"], True),
    ("kind-unknown", node_attr("+/MN1", "kind", "XX"), ["node '+/MN1' has kind 'XX'", "allowed"], True),
    ("bus-missing", node_attr("+/eN0", "bus", DELETE),
     ["node '+/eN0'", "missing field 'bus'", "'+' or '-'"], True),
    ("bus-star", node_attr("+/eN0", "bus", "*"), ["node '+/eN0'", "field 'bus' is '*'", "'+' or '-'"], True),
    ("index-missing", node_attr("+/MN1", "index", DELETE), ["node '+/MN1'", "missing field 'index'"], True),
    ("index-float", node_attr("+/MN1", "index", 1.5), ["node '+/MN1'", "field 'index' is 1.5",
                                                       "whole number >= 0"], True),
    ("index-negative", node_attr("+/MN1", "index", -1), ["field 'index' is -1"], True),
    ("index-bool", node_attr("+/MN1", "index", True), ["field 'index' is True"], True),
    ("pos-text", node_attr("+/MN1", "pos", "1:84"), ["node '+/MN1'", "field 'pos' is '1:84'", "[line, column]"],
     True),
    ("scale-zero", node_attr("theta", "scale", 0), ["node 'theta'", "field 'scale' is 0", "positive finite"], True),
    ("scale-nan", node_attr("theta", "scale", NAN), ["node 'theta'", "field 'scale' is nan"], True),
    ("scale-text", node_attr("theta", "scale", "2"), ["node 'theta'", "field 'scale' is '2'"], True),
    ("two-joints", lambda d: d["nodes"].append({"id": "theta2", "kind": "joint"}),
     ["2 nodes of kind 'joint'", "exactly one"], True),
    ("no-MN-on-a-bus", lambda d: [_drop_node(d, n) for n in ("-/MN0", "-/MN1")], ["bus - has no MN"], True),
    ("two-dN-on-a-bus", do(lambda d: d["nodes"].append({"id": "+/dN1", "kind": "dN", "bus": "+", "index": 1,
                                                        "pos": None})),
     ["bus + has 2 dN nodes", "at most one"], True),
    # --- edges: what the simulators read
    ("edge-kind-missing", edge_attr(*M, "kind", DELETE), ["edge '+/eN0' -> '+/MN0'", "missing field 'kind'"], True),
    ("edge-kind-unknown", edge_attr(*M, "kind", "gap"), ["edge '+/eN0' -> '+/MN0' has kind 'gap'", "allowed"],
     True),
    ("W-null", edge_attr(*M, "W", None),
     ["edge '+/eN0' -> '+/MN0' (motor)", "field 'W' is None", "from 0 to 1"], True),
    ("W-missing", edge_attr(*M, "W", DELETE), ["(motor)", "missing field 'W'", "from 0 to 1"], True),
    ("W-nan", edge_attr(*M, "W", NAN), ["(motor)", "field 'W' is nan"], True),
    ("W-above-1", do(edge_attr(*M, "W", 1.5), edge_attr(*M, "weight", 1.5)), ["field 'W' is 1.5"], True),
    ("W-text", edge_attr(*M, "W", "0.5"), ["field 'W' is '0.5'"], True),
    ("motor-weight-not-W", edge_attr(*M, "weight", 0.25), ["(motor)", "field 'weight' is 0.25", "motor weight W"],
     True),
    ("fac-text", edge_attr(*M, "fac", "yes"), ["(motor)", "field 'fac' is 'yes'", "true or false"], True),
    ("fac-number", edge_attr(*M, "fac", 1), ["field 'fac' is 1", "true or false"], True),
    ("fac-missing", edge_attr(*M, "fac", DELETE), ["missing field 'fac'"], True),
    ("psi-missing", edge_attr(*M, "psi", DELETE), ["missing field 'psi'"], True),
    ("psi-unknown-node", edge_attr(*M, "psi", "+/PSI9"), ["(motor)", "field 'psi' is '+/PSI9'", "PSI node"], True),
    ("psi-an-MN", edge_attr(*M, "psi", "+/MN1"), ["field 'psi' is '+/MN1'"], True),
    ("psi-of-another-eN", edge_attr(*M, "psi", "+/PSI1"),
     ["motor edges of node '+/eN0' have psi ['+/PSI1', None]", "allowed None on every one"], True),
    ("psi-dropped-on-one-synapse", edge_attr("+/eN1", "+/MN2", "psi", None),
     ["motor edges of node '+/eN1' have psi ['+/PSI1', None]", "allowed '+/PSI1'"], True),
    ("motor-across-buses", lambda d: _edge(d, *M).update(target="-/MN0"), ["joins bus + to bus -"], True),
    ("motor-missing", lambda d: _drop_edge(d, *M), ["node '+/eN0' has motor edges to 2 of the 3 MNs"], True),
    ("input-weight-zero", edge_attr("theta_d", "+/eN0", "weight", 0),
     ["edge 'theta_d' -> '+/eN0' (input)", "field 'weight' is 0", "positive finite", "drive gain"], True),
    ("input-weight-missing", edge_attr("theta_d", "+/eN0", "weight", DELETE), ["(input)", "missing field 'weight'"],
     True),
    ("input-sign-flipped", edge_attr("theta_d", "+/eN0", "sign", -1),
     ["(input)", "field 'sign' is -1", "+1 (on bus +)"], True),
    ("input-sign-missing", edge_attr("theta_d", "-/eN0", "sign", DELETE), ["missing field 'sign'", "-1 (on bus -)"],
     True),
    ("input-sign-true", edge_attr("theta_d", "+/eN0", "sign", True), ["field 'sign' is True"], True),
    ("input-sign-text", edge_attr("theta_d", "+/eN0", "sign", "+"), ["field 'sign' is '+'"], True),
    ("input-into-an-MN", lambda d: _edge(d, "theta_d", "+/eN0").update(target="+/MN0"),
     ["edge 'theta_d' -> '+/MN0' (input) connects a node of kind 'input' to one of kind 'MN'",
      "allowed 'input' -> 'eN'"], True),
    ("input-edge-missing", lambda d: _drop_edge(d, "theta_d", "+/eN0"),
     ["node '+/eN0' has 0 input edges into it"], True),
    ("derivative-missing", lambda d: _drop_edge(d, "theta", "+/dN"),
     ["node '+/dN' has 0 derivative edges into it"], True),
    ("derivative-sign-flipped", edge_attr("theta", "-/dN", "sign", 1), ["(derivative)", "field 'sign' is 1"], True),
    ("actuation-weight-negative", edge_attr("+/MN0", "theta", "weight", -1.0),
     ["edge '+/MN0' -> 'theta' (actuation)", "field 'weight' is -1.0", "pool's strength"], True),
    ("actuation-weights-differ", edge_attr("+/MN0", "theta", "weight", 2.0),
     ["actuation edges have different weights [1.0, 2.0]"], True),
    ("actuation-sign-flipped", edge_attr("-/MN1", "theta", "sign", 1), ["(actuation)", "field 'sign' is 1",
                                                                         "-1 (on bus -)"], True),
    ("actuation-missing", lambda d: _drop_edge(d, "-/MN1", "theta"),
     ["node '-/MN1' has 0 actuation edges out of it"], True),
    # --- edges: the rest of the schema
    ("feedback-sign-flipped", edge_attr("theta", "+/eN0", "sign", 1), ["(feedback)", "field 'sign' is 1",
                                                                        "-1 (on bus +)"], True),
    ("feedback-weight", edge_attr("theta", "+/eN0", "weight", 2.0), ["(feedback)", "field 'weight' is 2.0",
                                                                      "fixed weight"], True),
    ("feedback-edge-missing", lambda d: _drop_edge(d, "theta", "-/eN0"),
     ["node '-/eN0' has 0 feedback edges into it"], True),
    ("speed-weight", edge_attr("+/dN", "+/eN0", "weight", -2.0), ["(speed)", "field 'weight' is -2.0", "-1"], True),
    ("speed-missing", lambda d: _drop_edge(d, "+/dN", "+/eN1"),
     ["node '+/eN1' has speed edges from []", "one from each dN of bus +"], True),
    ("static-weight", edge_attr("+/eN1", "+/PSI1", "weight", 0.5), ["(static)", "field 'weight' is 0.5"], True),
    ("static-missing", lambda d: _drop_edge(d, "+/eN1", "+/PSI1"),
     ["node '+/PSI1' has 0 static edges into it"], True),
    ("presynaptic-to-another-eN", lambda d: _edge(d, "+/PSI1", "+/eN1").update(target="+/eN0"),
     ["motor edges of node '+/eN0' have psi None", "allowed '+/PSI1'"], True),
]


def _drop_node(d, n):
    d["nodes"].remove(_node(d, n))
    for e in [e for e in d["edges"] if n in (e["source"], e["target"])]:
        _drop_edge(d, e["source"], e["target"])


IDS = [c[0] for c in CASES]


def _damaged(mutate):
    data = copy.deepcopy(_base())
    mutate(data)
    return data


@pytest.mark.parametrize("id", IDS)
def test_the_reader_refuses_a_damaged_graph_file(id):
    _, mutate, words, _ = CASES[IDS.index(id)]
    text = json.dumps(_damaged(mutate))
    with pytest.raises(GraphError) as exc:
        graph_from_json(text, source=SOURCE)
    msg = str(exc.value)
    assert msg.startswith(f"{SOURCE}: "), msg
    for w in words:
        assert w in msg, f"{w!r} not in {msg!r}"


@pytest.mark.parametrize("id", [c[0] for c in CASES if c[3]])
def test_the_compiler_refuses_the_same_graph_in_memory(id):
    # what reaches a simulator without a file (an edited networkx graph) is checked at the one compile entry point
    _, mutate, words, _ = CASES[IDS.index(id)]
    G = nx.node_link_graph(_damaged(mutate), directed=True, multigraph=False, edges="edges")
    with pytest.raises(GraphError) as exc:
        compile_batch([word_to_graph(parse_word(WORD)), G], DEFAULT_PARAMS)
    msg = str(exc.value)
    assert msg.startswith("graph 1: "), msg
    for w in words:
        assert w in msg, f"{w!r} not in {msg!r}"
    with pytest.raises(GraphError):
        simulate(G, np.zeros(5))


def test_every_case_is_one_mutation_of_a_graph_the_reader_accepts():
    G = graph_from_json(json.dumps(_base()), source=SOURCE)
    assert G.graph["feedback"] == _base()["graph"]["feedback"]
    assert len(set(IDS)) == len(IDS)


@pytest.mark.parametrize("word", [genome_to_word(g) for g in PAPER_GENOMES.values()]
                         + sample_words(40, seed=4, p_extend=0.5))
def test_every_built_graph_passes_the_check(word):
    for G in (word_to_graph(word, seed=3, gain=1.5, speed=0.5, scale=2.0),
              graph_from_json(json.dumps(graph_to_data(word_to_graph(word))))):
        check_graph(G)


def test_a_graph_written_before_the_scale_is_the_absolute_model():
    data = _base()
    del _node(data, "theta")["scale"]
    G = graph_from_json(json.dumps(data))
    td = np.full(200, 0.3)
    assert np.array_equal(simulate(G, td, theta0=0.0).theta, simulate(word_to_graph(parse_word(WORD), seed=2), td,
                                                                      theta0=0.0).theta)


def test_not_a_graph_at_all():
    for thing, words in ((nx.MultiDiGraph(), ["a MultiDiGraph is not a network graph"]),
                         ({"nodes": []}, ["a dict is not a network graph"]), (nx.DiGraph(), ["'schema' is missing"])):
        with pytest.raises(GraphError) as exc:
            check_graph(thing, source="x")
        assert all(w in str(exc.value) for w in words), str(exc.value)
    for text, words in ((b"\xff\xfe\x00", ["not a text file"]), ("[" * 100_000, ["nested too deeply"]),
                        ('{"nodes": [], "edges": [], "graph": {"schema": ' + "9" * 5000 + "}}", ["not valid JSON"])):
        with pytest.raises(GraphError) as exc:
            graph_from_json(text, source="g.json")
        assert all(w in str(exc.value) for w in words) and str(exc.value).startswith("g.json"), str(exc.value)


# ------------------------------------------------------------------------------------------- the graph builder

@pytest.mark.parametrize("kwargs, words", [
    (dict(seed=-1), ["seed = -1", "0 to 2**63 - 1"]),
    (dict(seed=1.5), ["seed = 1.5"]),
    (dict(seed=True), ["seed = True"]),
    (dict(seed="0"), ["seed = '0'"]),
    (dict(seed=2**63), ["seed = 9223372036854775808"]),
    (dict(gain="2"), ["gain = '2'", "positive finite"]),
    (dict(gain=math.inf), ["gain = inf"]),
    (dict(speed=0.0), ["speed = 0.0"]),
    (dict(scale=-1.0), ["scale = -1.0"]),
    (dict(scale=True), ["scale = True"]),
])
def test_the_builder_refuses_bad_seeds_and_genes(kwargs, words):
    with pytest.raises(GraphError) as exc:
        word_to_graph(genome_to_word(PAPER_GENOMES["B1"]), **kwargs)
    assert all(w in str(exc.value) for w in words), str(exc.value)


def test_the_builder_takes_numpy_numbers_as_numbers():
    a = word_to_graph(genome_to_word(PAPER_GENOMES["B2"]), seed=np.int64(3), gain=np.float64(1.5))
    b = word_to_graph(genome_to_word(PAPER_GENOMES["B2"]), seed=3, gain=1.5)
    assert nx.utils.graphs_equal(a, b)


@pytest.mark.parametrize("word, words", [
    (None, ["word is a NoneType", "allowed a snnctl.lang.Word or a word's text"]),
    (Word(Bus("+", pool=0), Bus("-")), ["bus plus: pool is 0", "from 1 to 1000"]),
    (Word(Bus("+", pool=True), Bus("-")), ["bus plus: pool is True"]),
    (Word(Bus("+"), Bus("-", ff=())), ["bus minus: ff is ()", "one or more"]),
    (Word(Bus("+"), Bus("+")), ["bus minus is", "sign '-'"]),
    (Word(Bus("+", ff=(FfPath(), "x")), Bus("-")), ["bus plus: ff is"]),
    (Word(Bus("+", fb="dN"), Bus("-")), ["bus plus: fb is 'dN'"]),
])
def test_the_builder_refuses_a_word_the_grammar_does_not_make(word, words):
    with pytest.raises(GraphError) as exc:
        word_to_graph(word)
    assert all(w in str(exc.value) for w in words), str(exc.value)


def test_a_bad_genome_is_a_genome_error():
    from snnctl.errors import GenomeError

    for g in (5, None, [1, 2]):
        with pytest.raises(GenomeError):
            genome_graph(g)
