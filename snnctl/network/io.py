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
from snnctl.network.graph import NEURON_KINDS, SCHEMA, SYNAPSE_KINDS

__all__ = ["graph_to_data", "graph_from_data", "graph_to_json", "graph_from_json"]

_NODE_KINDS = set(NEURON_KINDS) | {"input", "joint"}


def graph_to_data(G: nx.DiGraph) -> dict[str, Any]:
    """Node-link dict of ``G`` (JSON-serialisable)."""
    data: dict[str, Any] = nx.node_link_data(G, edges="edges")
    return data


def graph_from_data(data: Any, *, source: str = "<data>") -> nx.DiGraph:
    """Rebuild a graph from :func:`graph_to_data` output, checking the schema."""
    if not isinstance(data, dict) or "nodes" not in data or "edges" not in data:
        raise GraphError(f"{source}: not a snnctl network graph (expected node-link JSON with 'nodes' and 'edges')")
    schema = data.get("graph", {}).get("schema")
    if schema != SCHEMA:
        raise GraphError(f"{source}: graph schema {schema!r} is not supported (this snnctl reads schema {SCHEMA})")
    try:
        G = nx.node_link_graph(data, directed=True, edges="edges")
    except (KeyError, TypeError, nx.NetworkXError) as exc:
        raise GraphError(f"{source}: malformed node-link data ({exc})") from None
    for n, k in G.nodes(data="kind"):
        if k not in _NODE_KINDS:
            raise GraphError(f"{source}: node {n!r} has kind {k!r}; allowed: {', '.join(sorted(_NODE_KINDS))}")
    for u, v, k in G.edges(data="kind"):
        if k not in SYNAPSE_KINDS:
            raise GraphError(f"{source}: edge {u!r} -> {v!r} has kind {k!r}; allowed: {', '.join(SYNAPSE_KINDS)}")
    for key in ("input", "output", "feedback"):
        G.graph[key] = [list(e) for e in G.graph[key]] if key == "feedback" else G.graph[key]
    for n, pos in G.nodes(data="pos"):
        if pos is not None:
            G.nodes[n]["pos"] = list(pos)
    return G


def graph_to_json(G: nx.DiGraph, *, indent: int | None = None) -> str:
    """JSON text of ``G``."""
    return json.dumps(graph_to_data(G), indent=indent)


def graph_from_json(text: str | bytes, *, source: str = "<json>") -> nx.DiGraph:
    """Graph from JSON text; a malformed document raises :class:`GraphError`."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise GraphError(f"{source}:{exc.lineno}:{exc.colno}: not valid JSON ({exc.msg})") from None
    return graph_from_data(data, source=source)
