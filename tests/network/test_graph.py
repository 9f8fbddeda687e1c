"""Word → graph: counts of the paper controllers, attributes, the loop, JSON round trips."""

import json

import networkx as nx
import numpy as np
import pytest

from snnctl.errors import GraphError
from snnctl.lang import PAPER_GENOMES, genome_to_word, parse_word, sample_words
from snnctl.network import count_by_kind, graph_from_json, graph_to_json, save_drawing, word_to_graph


@pytest.mark.parametrize("name,neurons,synapses", [
    ("B1", {"eN": 2, "MN": 2}, {"motor": 2, "actuation": 2}),
    ("B2", {"eN": 2, "dN": 2, "PSI": 1, "MN": 30},
     {"speed": 2, "static": 1, "motor": 30, "presynaptic": 1, "actuation": 30}),
    ("B3", {"eN": 2, "dN": 2, "PSI": 2, "MN": 100},
     {"speed": 2, "static": 2, "motor": 100, "presynaptic": 2, "actuation": 100}),
])
def test_paper_controller_counts(name, neurons, synapses):
    counts = count_by_kind(word_to_graph(genome_to_word(PAPER_GENOMES[name])))
    assert counts["neurons"] == neurons
    assert counts["synapses"] == synapses


def test_structure_signs_and_loop():
    G = word_to_graph(genome_to_word(PAPER_GENOMES["B2"]), seed=3)
    assert G.graph["input"] == "theta_d" and G.graph["output"] == "theta"
    assert G.edges["theta_d", "+/eN0"]["sign"] == 1 and G.edges["theta", "+/eN0"]["sign"] == -1
    assert G.edges["theta_d", "-/eN0"]["sign"] == -1 and G.edges["theta", "-/eN0"]["sign"] == 1
    assert G.edges["+/dN", "+/eN0"] == {"kind": "speed", "weight": -1.0}
    # the loop closes: from the input through a bus to the joint and back to the eN
    assert nx.has_path(G, "theta_d", "theta") and ["theta", "+/eN0"] in G.graph["feedback"]
    motor = [d for _, _, d in G.out_edges("+/eN0", data=True) if d["kind"] == "motor"]
    assert len(motor) == 15 and all(d["psi"] == "+/PSI0" and not d["fac"] for d in motor)
    assert all(d["fac"] and d["psi"] is None for _, _, d in G.out_edges("-/eN0", data=True) if d["kind"] == "motor")
    assert {G.edges[f"-/MN{j}", "theta"]["sign"] for j in range(15)} == {-1}
    assert G.nodes["+/MN3"] | {} == {"kind": "MN", "bus": "+", "index": 3, "pos": None}


def test_weights_are_uniform_and_seeded():
    w = genome_to_word(PAPER_GENOMES["B3"])
    def motor_weights(G):
        return np.array([d["W"] for _, _, d in G.edges(data=True) if d["kind"] == "motor"])

    a, b, c = (motor_weights(word_to_graph(w, seed=s)) for s in (1, 1, 2))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert a.min() >= 0 and a.max() < 1 and len(a) == 100
    # the documented draw order: bus + then bus -, MN0..MN{n-1}
    assert np.array_equal(a, np.random.default_rng(1).uniform(0, 1, 100))


def test_positions_point_back_to_the_text():
    text = "net theta_d -> theta {\n  bus + {\n    ff eN => syn fac\n    MN[5]\n  }\n  bus - { ff eN => syn MN[5] }\n}"
    G = word_to_graph(parse_word(text))
    assert G.nodes["+/eN0"]["pos"] == [3, 5]
    assert G.nodes["+/MN0"]["pos"] == [4, 5]


@pytest.mark.parametrize("word", [genome_to_word(g) for g in PAPER_GENOMES.values()]
                         + sample_words(10, seed=11, p_extend=0.4))
def test_json_round_trip(word):
    G = word_to_graph(word, seed=5)
    H = graph_from_json(graph_to_json(G))
    assert H.graph == G.graph
    assert dict(H.nodes(data=True)) == dict(G.nodes(data=True))
    assert {(u, v): d for u, v, d in H.edges(data=True)} == {(u, v): d for u, v, d in G.edges(data=True)}
    assert graph_to_json(H) == graph_to_json(G)


@pytest.mark.parametrize("text,message", [
    ("{", "not valid JSON"),
    ("[]", "not a snnctl network graph"),
    ('{"nodes": [], "edges": [], "graph": {"schema": 9}}', "schema 9 is not supported"),
])
def test_bad_graph_json(text, message):
    with pytest.raises(GraphError, match=message):
        graph_from_json(text)


def test_bad_node_kind_is_named():
    data = json.loads(graph_to_json(word_to_graph(genome_to_word(PAPER_GENOMES["B1"]))))
    data["nodes"][2]["kind"] = "XX"
    with pytest.raises(GraphError, match="kind 'XX'"):
        graph_from_json(json.dumps(data))


def test_drawing_is_written(tmp_path):
    out = tmp_path / "net.png"
    save_drawing(word_to_graph(genome_to_word(PAPER_GENOMES["B3"])), out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and not list(tmp_path.glob(".*tmp"))


def test_word_size_counts_what_word_to_graph_builds():
    from snnctl.lang import genome_to_word, parse_word
    from snnctl.network import count_by_kind, word_size, word_to_graph

    words = [genome_to_word(g) for g in ([1, 0, 1, 1, 0, 15, 15], [1, 1, 1, 1, 1, 50, 50], [0, 0, 0, 0, 0, 1, 1])]
    words.append(parse_word("net theta_d -> theta { bus + { ff eN => syn adapt ff eN => syn fac fb dN => syn MN[7] }"
                            " bus - { ff eN => syn MN[3] } }"))
    for w in words:
        c = count_by_kind(word_to_graph(w))
        assert word_size(w) == (sum(c["neurons"].values()), sum(c["synapses"].values()))


@pytest.mark.parametrize("word", [genome_to_word(PAPER_GENOMES["B2"])] + sample_words(3, seed=4, p_extend=0.4))
def test_word_text_gives_the_graph_of_the_parsed_word(word):
    import snnctl
    from snnctl.lang import format_word

    for layout in ("block", "line"):
        text = format_word(word, layout=layout)
        G = snnctl.word_to_graph(text, seed=7, gain=1.5)
        assert graph_to_json(G) == graph_to_json(word_to_graph(parse_word(text), seed=7, gain=1.5))
        assert G.graph["word"] == word_to_graph(word).graph["word"]


def test_bad_word_text_is_snnctls_parse_error():
    from snnctl.errors import WordSyntaxError

    with pytest.raises(WordSyntaxError) as exc:
        word_to_graph("net theta_d -> theta {\n    bus + { ff eN => syn MN[3] }\n    bus * {")
    assert (exc.value.line, exc.value.source) == (3, "<string>") and "^" in exc.value.context
    with pytest.raises(GraphError, match="word is a int: allowed a snnctl.lang.Word or a word's text"):
        word_to_graph(42)  # type: ignore[arg-type]
