"""Network graphs: a word compiled to a :class:`networkx.DiGraph`, its JSON form, and its drawing."""

from __future__ import annotations

from typing import TYPE_CHECKING

from snnctl._lazy import lazy_exports

__all__ = ["word_to_graph", "genome_graph", "count_by_kind", "neurons", "SCHEMA", "INPUT", "OUTPUT", "NEURON_KINDS",
           "SYNAPSE_KINDS", "graph_to_data", "graph_from_data", "graph_to_json", "graph_from_json",
           "draw_graph", "save_drawing", "word_size", "check_word_size", "check_graph", "MAX_SEED"]

__getattr__, __dir__ = lazy_exports(__name__, {
    "snnctl.network.check": ("check_graph",),
    "snnctl.network.draw": ("draw_graph", "save_drawing"),
    "snnctl.network.graph": ("INPUT", "MAX_SEED", "NEURON_KINDS", "OUTPUT", "SCHEMA", "SYNAPSE_KINDS",
                             "check_word_size", "count_by_kind", "genome_graph", "neurons", "word_size",
                             "word_to_graph"),
    "snnctl.network.io": ("graph_from_data", "graph_from_json", "graph_to_data", "graph_to_json"),
})

if TYPE_CHECKING:
    from snnctl.network.check import check_graph
    from snnctl.network.draw import draw_graph, save_drawing
    from snnctl.network.graph import (
        INPUT,
        MAX_SEED,
        NEURON_KINDS,
        OUTPUT,
        SCHEMA,
        SYNAPSE_KINDS,
        check_word_size,
        count_by_kind,
        genome_graph,
        neurons,
        word_size,
        word_to_graph,
    )
    from snnctl.network.io import graph_from_data, graph_from_json, graph_to_data, graph_to_json
