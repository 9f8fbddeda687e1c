"""A network graph checked against ``docs/graph-schema.md`` before anything reads it.

Both simulators read a graph only through :func:`snnctl.sim.reference.graph_template` (the Brian2 backend and
the compiled loop read the arrays it makes), and that function calls :func:`check_graph` first;
:func:`snnctl.network.graph_from_data` calls it on every graph it reads from a file. A graph that passes means
what the schema says, so the compiler can trust it. What the compiler reads, and so what is checked for
presence, type, finiteness and range:

* ``G.graph["schema"]`` (1) and ``G.graph["output"]`` (the joint node);
* every node's ``kind``; a neuron's ``bus`` (its sign) and ``index`` (its place in the compiled layout); the
  joint's ``scale`` (optional: 1, the absolute model, for graphs written before it existed);
* an eN's one ``input`` edge (``sign``, ``weight``: the drive gain), a dN's one ``derivative`` edge (``sign``),
  an MN's one ``actuation`` edge (``sign``, ``weight``: the pool's strength, one for the whole controller);
* the synapses: ``motor`` (``W``, ``fac``, ``psi``: the eN's one PSI, as the compiled layout keeps one
  inhibition per eN), ``speed`` and ``static`` (``weight``).

The rest of the schema is checked so that a file cannot say one thing while the simulators do another: the
endpoints each edge kind connects (neuron to neuron within one bus), the weight of the fixed edges, the signs
the model closes its loop with (``feedback`` edges and ``G.graph["feedback"]``, which the model hard-wires as
``s_bus·(θd − θ)``), ``G.graph["input"]``, a neuron's ``pos``, each bus's eN, dN and MN pool, and the types of
``word``, ``genome``, ``genome_reason`` and ``seed`` when present. Other attributes are kept and not read.

Every refusal is a :class:`~snnctl.errors.GraphError` naming the source, the node or edge, the field and what
is allowed.

Examples
--------
>>> from snnctl.network import genome_graph
>>> G = genome_graph([1, 0, 1, 1, 0, 15, 15])
>>> check_graph(G)
>>> G.edges["+/eN0", "+/MN3"]["W"] = None
>>> check_graph(G, source="net.json")
Traceback (most recent call last):
...
snnctl.errors.GraphError: net.json: edge '+/eN0' -> '+/MN3' (motor): field 'W' is None: allowed a finite number...
"""

from __future__ import annotations

import math
import numbers
from collections import defaultdict
from collections.abc import Callable
from typing import Any

import networkx as nx
import numpy as np

from snnctl.errors import GraphError
from snnctl.network.graph import NEURON_KINDS, SCHEMA, SYNAPSE_KINDS

__all__ = ["check_graph", "NODE_KINDS", "EDGE_ENDS"]

#: Every node kind: the neurons, the input θd and the joint θ.
NODE_KINDS = (*NEURON_KINDS, "input", "joint")

#: The node kinds each edge kind connects, ``(from, to)``.
EDGE_ENDS = {"input": ("input", "eN"), "feedback": ("joint", "eN"), "derivative": ("joint", "dN"),
             "speed": ("dN", "eN"), "static": ("eN", "PSI"), "motor": ("eN", "MN"),
             "presynaptic": ("PSI", "eN"), "actuation": ("MN", "joint")}

# the sign of a signed edge, as a factor of its neuron's bus sign (+1 on bus +)
_SIGN_OF_BUS = {"input": 1, "feedback": -1, "derivative": 1, "actuation": 1}
# edges whose weight the schema fixes
_FIXED_WEIGHT = {"feedback": 1.0, "derivative": 1.0, "speed": -1.0, "static": 1.0, "presynaptic": 1.0}
_BUS_SIGN = {"+": 1, "-": -1}


_ABSENT = object()


def _is_number(x: Any) -> bool:
    t = type(x)
    if t is float:  # the common cases first: this runs for every edge of every graph compiled
        return math.isfinite(x)
    if t is int:
        return True
    return isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_)) and math.isfinite(float(x))


def _is_whole(x: Any) -> bool:
    return isinstance(x, numbers.Integral) and not isinstance(x, (bool, np.bool_))


_Rule = Callable[[Any], bool]

# graph attributes the simulators do not read, checked for their type when present
_DESCRIPTIONS: tuple[tuple[str, _Rule, str], ...] = (
    ("word", lambda x: isinstance(x, str), "the word's text"),
    ("genome", lambda x: x is None or (isinstance(x, (list, tuple)) and all(_is_whole(i) for i in x)),
     "null or a list of whole numbers"),
    ("genome_reason", lambda x: x is None or isinstance(x, str), "null or a text"),
    ("seed", lambda x: x is None or (_is_whole(x) and x >= 0), "null or a whole number >= 0"))

# the fields of every neuron
_NEURON_FIELDS: tuple[tuple[str, _Rule, str], ...] = (
    ("bus", lambda x: isinstance(x, str) and x in _BUS_SIGN, "'+' or '-'"),
    ("index", lambda x: _is_whole(x) and x >= 0, "a whole number >= 0"),
    ("pos", lambda x: x is None or (isinstance(x, (list, tuple)) and len(x) == 2 and _is_whole(x[0])
                                    and (x[1] is None or _is_whole(x[1]))),
     "null or [line, column] of the word's text"))


def _node(n: Any) -> str:
    return f"node {n!r}"


def _edge(u: Any, v: Any, kind: Any) -> str:
    return f"edge {u!r} -> {v!r} ({kind})"


def check_graph(G: Any, *, source: str = "graph") -> None:
    """Raise :class:`~snnctl.errors.GraphError` unless ``G`` is a network graph of ``docs/graph-schema.md``.

    Parameters
    ----------
    G : networkx.DiGraph
    source : str
        What the messages call the graph (a file name, ``"graph 3"``).

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> G = genome_graph([0, 0, 0, 0, 0, 1, 1])
    >>> check_graph(G)
    >>> del G.nodes["+/eN0"]["kind"]
    >>> check_graph(G, source="b1.json")
    Traceback (most recent call last):
    ...
    snnctl.errors.GraphError: b1.json: node '+/eN0': missing field 'kind': allowed eN, dN, PSI, MN, input, joint
    """
    if not isinstance(G, nx.DiGraph) or G.is_multigraph():
        raise GraphError(f"{source}: a {type(G).__name__} is not a network graph: allowed a networkx.DiGraph "
                         "(snnctl.network.word_to_graph)")
    _check_graph_attributes(G, source)
    buses = _check_nodes(G, source)
    _check_edges(G, source, buses)


def _fail(source: str, where: str, field: str, value: Any, allowed: str) -> GraphError:
    return GraphError(f"{source}: {where}: field {field!r} is {value!r}: allowed {allowed}")


def _missing(source: str, where: str, field: str, allowed: str) -> GraphError:
    return GraphError(f"{source}: {where}: missing field {field!r}: allowed {allowed}")


def _check_graph_attributes(G: nx.DiGraph, source: str) -> None:
    g = G.graph
    if "schema" not in g:
        raise GraphError(f"{source}: graph attribute 'schema' is missing: allowed {SCHEMA}; build the graph with "
                         "snnctl.network.word_to_graph")
    if not _is_whole(g["schema"]) or g["schema"] != SCHEMA:
        raise GraphError(f"{source}: graph schema {g['schema']!r} is not supported (this snnctl reads schema "
                         f"{SCHEMA})")
    for key, kind in (("input", "input"), ("output", "joint")):
        if key not in g:
            raise _missing(source, "graph", key, f"the id of the graph's {kind} node")
        if not isinstance(g[key], str) or g[key] not in G or G.nodes[g[key]].get("kind") != kind:
            raise _fail(source, "graph", key, g[key], f"the id of the graph's {kind} node")
    for key, ok, allowed in _DESCRIPTIONS:
        if key in g and not ok(g[key]):
            raise _fail(source, "graph", key, g[key], allowed)
    loop = "a list of [u, v] pairs, one per feedback and derivative edge (theta -> every eN and dN)"
    if "feedback" not in g:
        raise _missing(source, "graph", "feedback", loop)
    fb = g["feedback"]
    if not isinstance(fb, (list, tuple)) or not all(isinstance(e, (list, tuple)) and len(e) == 2 for e in fb):
        raise _fail(source, "graph", "feedback", fb, loop)
    pairs = [tuple(e) for e in fb]
    closing = {(u, v) for u, v, k in G.edges(data="kind") if k in ("feedback", "derivative")}
    for e in pairs:
        if e not in closing:
            raise GraphError(f"{source}: graph: field 'feedback' lists {list(e)!r}, which is not a feedback or "
                             f"derivative edge of the graph: allowed {loop}")
    if len(set(pairs)) != len(pairs) or set(pairs) != closing:
        left = sorted(closing - set(pairs))
        raise GraphError(f"{source}: graph: field 'feedback' does not list every feedback and derivative edge once"
                         + (f" (missing {list(left[0])!r})" if left else " (a pair is listed twice)")
                         + f": allowed {loop}")


def _check_nodes(G: nx.DiGraph, source: str) -> dict[str, dict[str, list[Any]]]:
    """Check every node; return the neurons of each bus by kind."""
    buses: dict[str, dict[str, list[Any]]] = {b: {k: [] for k in NEURON_KINDS} for b in _BUS_SIGN}
    seen: dict[str, list[Any]] = defaultdict(list)
    for n, d in G.nodes(data=True):
        if not isinstance(n, str):
            raise GraphError(f"{source}: {_node(n)}: node ids are text: allowed a string such as '+/eN0'")
        if "kind" not in d:
            raise _missing(source, _node(n), "kind", ", ".join(NODE_KINDS))
        kind = d["kind"]
        if not isinstance(kind, str) or kind not in NODE_KINDS:
            raise GraphError(f"{source}: {_node(n)} has kind {kind!r}; allowed: {', '.join(sorted(NODE_KINDS))}")
        seen[kind].append(n)
        if kind == "joint" and "scale" in d and not (_is_number(d["scale"]) and d["scale"] > 0):
            raise _fail(source, _node(n), "scale", d["scale"],
                        "a positive finite number (radians per controller unit; 1 when absent)")
        if kind not in NEURON_KINDS:
            continue
        for field, ok, allowed in _NEURON_FIELDS:
            if field not in d:
                raise _missing(source, _node(n), field, allowed)
            if not ok(d[field]):
                raise _fail(source, _node(n), field, d[field], allowed)
        buses[d["bus"]][kind].append(n)
    for kind, key in (("input", "input"), ("joint", "output")):
        if len(seen[kind]) != 1:
            raise GraphError(f"{source}: the graph has {len(seen[kind])} nodes of kind {kind!r}: allowed exactly "
                             f"one, the node G.graph[{key!r}]")
    for b, kinds in buses.items():
        for kind, what in (("eN", "feed-forward path"), ("MN", "motor neuron")):
            if not kinds[kind]:
                raise GraphError(f"{source}: bus {b} has no {kind}: every bus needs at least one {what}")
        if len(kinds["dN"]) > 1:
            raise GraphError(f"{source}: bus {b} has {len(kinds['dN'])} dN nodes ({', '.join(kinds['dN'])}): "
                             "allowed at most one speed feedback neuron per bus")
    return buses


def _check_edges(G: nx.DiGraph, source: str, buses: dict[str, dict[str, list[Any]]]) -> None:
    into: dict[tuple[Any, str], list[Any]] = defaultdict(list)    # (node, edge kind) -> sources
    out_of: dict[tuple[Any, str], list[Any]] = defaultdict(list)  # (node, edge kind) -> targets
    psi_of: dict[Any, set[Any]] = defaultdict(set)                 # eN -> psi values of its motor edges
    strengths: set[float] = set()
    nodes = dict(G.nodes(data=True))
    for u, v, d in G.edges(data=True):
        k = d.get("kind")
        if k not in EDGE_ENDS:
            if "kind" not in d:
                raise _missing(source, f"edge {u!r} -> {v!r}", "kind", ", ".join(SYNAPSE_KINDS))
            raise GraphError(f"{source}: edge {u!r} -> {v!r} has kind {k!r}; allowed: {', '.join(SYNAPSE_KINDS)}")
        nu, nv = nodes[u], nodes[v]
        ku, kv = EDGE_ENDS[k]
        if nu.get("kind") != ku or nv.get("kind") != kv:
            raise GraphError(f"{source}: {_edge(u, v, k)} connects a node of kind {nu.get('kind')!r} to one of kind "
                             f"{nv.get('kind')!r}: allowed {ku!r} -> {kv!r}")
        bus = nv["bus"] if kv in NEURON_KINDS else nu["bus"]
        if ku in NEURON_KINDS and kv in NEURON_KINDS and nu["bus"] != bus:
            raise GraphError(f"{source}: {_edge(u, v, k)} joins bus {nu['bus']} to bus {bus}: a synapse stays "
                             "within its bus")
        if "weight" not in d:
            raise _missing(source, _edge(u, v, k), "weight", "a finite number")
        w = d["weight"]
        if k in _SIGN_OF_BUS:
            want = _SIGN_OF_BUS[k] * _BUS_SIGN[bus]
            if "sign" not in d:
                raise _missing(source, _edge(u, v, k), "sign", f"{want:+d} (on bus {bus})")
            s = d["sign"]
            if not _is_number(s) or s != want:
                raise _fail(source, _edge(u, v, k), "sign", s, f"{want:+d} (on bus {bus})")
        if k == "motor":
            _check_motor(source, d, nodes, u, v)
            psi_of[u].add(d["psi"])
        elif k in _FIXED_WEIGHT:
            if not _is_number(w) or w != _FIXED_WEIGHT[k]:
                raise _fail(source, _edge(u, v, k), "weight", w, f"{_FIXED_WEIGHT[k]:g} (the schema's fixed weight)")
        else:  # input, actuation
            if not (_is_number(w) and w > 0):
                what = "the drive gain" if k == "input" else "the pool's strength"
                raise _fail(source, _edge(u, v, k), "weight", w, f"a positive finite number ({what}; 1 is neutral)")
            if k == "actuation":
                strengths.add(float(w))
        into[(v, k)].append(u)
        out_of[(u, k)].append(v)
    if len(strengths) > 1:
        raise GraphError(f"{source}: the actuation edges have different weights {sorted(strengths)}: one "
                         "controller moves its joint with one strength, so all its actuation weights must be equal")
    for b, kinds in buses.items():
        mns = set(kinds["MN"])
        dns = kinds["dN"]
        for en in kinds["eN"]:
            for k in ("input", "feedback"):
                _one(source, en, k, into[(en, k)], "into")
            speed = into[(en, "speed")]
            if sorted(speed) != sorted(dns):
                raise GraphError(f"{source}: {_node(en)} has speed edges from {sorted(speed)!r}: allowed one from "
                                 f"each dN of bus {b} ({sorted(dns)!r})")
            targets = out_of[(en, "motor")]
            if len(targets) != len(mns) or set(targets) != mns:
                raise GraphError(f"{source}: {_node(en)} has motor edges to {len(set(targets))} of the "
                                 f"{len(mns)} MNs of bus {b}: an eN drives every MN of its bus's pool")
            inhibitors = into[(en, "presynaptic")]
            if len(inhibitors) > 1:
                raise GraphError(f"{source}: {_node(en)} has {len(inhibitors)} presynaptic edges: allowed at most "
                                 "one PSI per eN")
            inhibitor = inhibitors[0] if inhibitors else None
            if psi_of[en] != {inhibitor}:
                got = sorted(psi_of[en], key=repr)
                why = "the PSI with a presynaptic edge to it" if inhibitor else "it has no presynaptic edge"
                raise GraphError(f"{source}: the motor edges of {_node(en)} have psi "
                                 f"{got[0] if len(got) == 1 else got!r}: allowed {inhibitor!r} on every one ({why})")
        for dn in dns:
            _one(source, dn, "derivative", into[(dn, "derivative")], "into")
        for mn in kinds["MN"]:
            _one(source, mn, "actuation", out_of[(mn, "actuation")], "out of")
        for p in kinds["PSI"]:
            _one(source, p, "static", into[(p, "static")], "into")
            _one(source, p, "presynaptic", out_of[(p, "presynaptic")], "out of")
            if into[(p, "static")] != out_of[(p, "presynaptic")]:
                raise GraphError(f"{source}: {_node(p)} is driven by {into[(p, 'static')][0]!r} but inhibits "
                                 f"{out_of[(p, 'presynaptic')][0]!r}: a PSI inhibits the eN that drives it")


def _check_motor(source: str, d: dict[str, Any], nodes: dict[Any, dict[str, Any]], u: Any, v: Any) -> None:
    W, fac, psi = d.get("W", _ABSENT), d.get("fac", _ABSENT), d.get("psi", _ABSENT)
    if type(fac) is bool and (psi is None or (type(psi) is str and nodes.get(psi, {}).get("kind") == "PSI")) \
            and _is_number(W) and 0 <= W <= 1 and d["weight"] == W:
        return  # as every graph snnctl builds: the rest says what is wrong
    where = _edge(u, v, "motor")
    for field, allowed in (("W", "a finite number from 0 to 1"), ("fac", "true or false"),
                           ("psi", "null or the id of the eN's PSI node")):
        if field not in d:
            raise _missing(source, where, field, allowed)
    if not (_is_number(W) and 0 <= W <= 1):
        raise _fail(source, where, "W", W, "a finite number from 0 to 1")
    if not _is_number(d["weight"]) or d["weight"] != W:
        raise _fail(source, where, "weight", d["weight"], f"the motor weight W ({W!r})")
    if not isinstance(fac, (bool, np.bool_)):
        raise _fail(source, where, "fac", fac, "true or false")
    if psi is not None and (not isinstance(psi, str) or psi not in nodes or nodes[psi].get("kind") != "PSI"):
        raise _fail(source, where, "psi", psi, "null or the id of the eN's PSI node")


def _one(source: str, n: Any, kind: str, ends: list[Any], way: str) -> None:
    if len(ends) != 1:
        raise GraphError(f"{source}: {_node(n)} has {len(ends)} {kind} edges {way} it: allowed exactly one")
