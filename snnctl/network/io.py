"""Network graphs to and from JSON (networkx node-link data).

>>> from snnctl.lang import genome_to_word
>>> from snnctl.network.graph import word_to_graph
>>> G = word_to_graph(genome_to_word([0, 0, 0, 0, 0, 1, 1]))
>>> H = graph_from_json(graph_to_json(G))
>>> sorted(H.nodes) == sorted(G.nodes) and H.graph == G.graph
True
"""

from __future__ import annotations

import json
from typing import Any

import networkx as nx

from snnctl.errors import GraphError
from snnctl.network.check import check_graph
from snnctl.network.graph import SCHEMA

__all__ = ["graph_to_data", "graph_from_data", "graph_to_json", "graph_from_json"]


def graph_to_data(G: nx.DiGraph) -> dict[str, Any]:
    """Node-link dict of ``G`` (JSON-serialisable).

    Examples
    --------
    >>> from snnctl.network.graph import genome_graph
    >>> data = graph_to_data(genome_graph([0, 0, 0, 0, 0, 1, 1]))
    >>> sorted(data), data["graph"]["schema"] == SCHEMA, len(data["nodes"])
    (['directed', 'edges', 'graph', 'multigraph', 'nodes'], True, 6)
    """
    data: dict[str, Any] = nx.node_link_data(G, edges="edges")
    return data


def graph_from_data(data: Any, *, source: str = "<data>") -> nx.DiGraph:
    """Rebuild a graph from :func:`graph_to_data` output, checked against the schema (:func:`check_graph`).

    Raises :class:`~snnctl.errors.GraphError` naming ``source``, the node or edge, the field and what is allowed.

    Examples
    --------
    >>> from snnctl.network.graph import genome_graph
    >>> data = graph_to_data(genome_graph([0, 0, 0, 0, 0, 1, 1]))
    >>> sorted(graph_from_data(data).nodes) == sorted(genome_graph([0, 0, 0, 0, 0, 1, 1]).nodes)
    True
    >>> data["edges"].append(dict(data["edges"][0]))
    >>> graph_from_data(data, source="b1.json")
    Traceback (most recent call last):
    ...
    snnctl.errors.GraphError: b1.json: edge 'theta_d' -> '+/eN0' is listed twice: allowed one edge per pair of nodes
    """
    if not isinstance(data, dict) or "nodes" not in data or "edges" not in data:
        raise GraphError(f"{source}: not a snnctl network graph (expected node-link JSON with 'nodes' and 'edges')")
    graph = data.get("graph", {})
    if not isinstance(graph, dict):
        raise GraphError(f"{source}: field 'graph' is {_show(graph)}: allowed an object of graph attributes")
    schema = graph.get("schema")
    if "schema" not in graph:
        raise GraphError(f"{source}: graph attribute 'schema' is missing: allowed {SCHEMA} (a snnctl network graph "
                         "from snnctl.network.graph_to_json)")
    if schema != SCHEMA or isinstance(schema, bool):
        raise GraphError(f"{source}: graph schema {schema!r} is not supported (this snnctl reads schema {SCHEMA})")
    for key, want in (("directed", True), ("multigraph", False)):
        if key in data and data[key] is not want:
            raise GraphError(f"{source}: field {key!r} is {_show(data[key])}: allowed {str(want).lower()} (a "
                             "network graph is a directed graph with one edge per pair of nodes)")
    _check_node_link(data["nodes"], data["edges"], source)
    try:
        G = nx.node_link_graph(data, directed=True, multigraph=False, edges="edges")
    except (KeyError, TypeError, nx.NetworkXError) as exc:
        raise GraphError(f"{source}: malformed node-link data ({exc})") from None
    check_graph(G, source=source)
    G.graph["feedback"] = [list(e) for e in G.graph["feedback"]]
    for n, pos in G.nodes(data="pos"):
        if pos is not None:
            G.nodes[n]["pos"] = list(pos)
    return G


def _check_node_link(nodes: Any, edges: Any, source: str) -> None:
    """What :func:`networkx.node_link_graph` would take silently: a duplicate node or edge (the last one wins), an
    edge to a node that is not listed (added without attributes)."""
    for key, items in (("nodes", nodes), ("edges", edges)):
        if not isinstance(items, list) or not all(isinstance(x, dict) for x in items):
            raise GraphError(f"{source}: field {key!r} is not a list of objects: allowed node-link JSON "
                             "(snnctl.network.graph_to_json)")
    ids: set[Any] = set()
    for i, nd in enumerate(nodes):
        if "id" not in nd:
            raise GraphError(f"{source}: nodes[{i}] has no 'id': allowed an object with the node's 'id' and "
                             "attributes")
        n = nd["id"]
        if not isinstance(n, str):
            raise GraphError(f"{source}: nodes[{i}]: id {_show(n)} is not text: allowed a string such as '+/eN0'")
        if n in ids:
            raise GraphError(f"{source}: node {n!r} is listed twice: allowed one entry per node")
        ids.add(n)
    pairs: set[tuple[Any, Any]] = set()
    for i, ed in enumerate(edges):
        for end in ("source", "target"):
            if end not in ed:
                raise GraphError(f"{source}: edges[{i}] has no {end!r}: allowed an object with 'source', 'target' "
                                 "and the edge's attributes")
            if not isinstance(ed[end], str) or ed[end] not in ids:
                raise GraphError(f"{source}: edges[{i}]: {end} {_show(ed[end])} is not a node of the graph: "
                                 "allowed the id of a listed node")
        pair = (ed["source"], ed["target"])
        if pair in pairs:
            raise GraphError(f"{source}: edge {pair[0]!r} -> {pair[1]!r} is listed twice: allowed one edge per pair "
                             "of nodes")
        pairs.add(pair)


def _show(v: Any) -> str:
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."


def graph_to_json(G: nx.DiGraph, *, indent: int | None = None) -> str:
    """JSON text of ``G``.

    Examples
    --------
    >>> from snnctl.network.graph import genome_graph
    >>> text = graph_to_json(genome_graph([0, 0, 0, 0, 0, 1, 1]))
    >>> json.loads(text)["directed"], text.count('"kind": "MN"')
    (True, 2)
    """
    return json.dumps(graph_to_data(G), indent=indent)


def graph_from_json(text: str | bytes, *, source: str = "<json>") -> nx.DiGraph:
    """Graph from JSON text; a malformed document raises :class:`GraphError` (see :func:`graph_from_data`).

    Examples
    --------
    >>> from snnctl.network.graph import genome_graph
    >>> G = genome_graph([1, 1, 1, 1, 1, 5, 5])
    >>> graph_from_json(graph_to_json(G)).graph["genome"]
    [1, 1, 1, 1, 1, 5, 5]
    >>> graph_from_json('{"nodes": [', source="g.json")
    Traceback (most recent call last):
    ...
    snnctl.errors.GraphError: g.json:1:12: not valid JSON (Expecting value)
    """
    try:
        data = json.loads(text)
    except UnicodeDecodeError:
        raise GraphError(f"{source}: not a text file; a network graph is JSON") from None
    except json.JSONDecodeError as exc:
        raise GraphError(f"{source}:{exc.lineno}:{exc.colno}: not valid JSON ({exc.msg})") from None
    except ValueError as exc:  # a number of more digits than int() converts
        raise GraphError(f"{source}: not valid JSON ({exc})"[:300]) from None
    except RecursionError:
        raise GraphError(f"{source}: not valid JSON (nested too deeply)") from None
    return graph_from_data(data, source=source)
