"""Network graphs: a word compiled to a :class:`networkx.DiGraph`, its JSON form, and its drawing."""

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

__all__ = ["word_to_graph", "genome_graph", "count_by_kind", "neurons", "SCHEMA", "INPUT", "OUTPUT", "NEURON_KINDS",
           "SYNAPSE_KINDS", "graph_to_data", "graph_from_data", "graph_to_json", "graph_from_json",
           "draw_graph", "save_drawing", "word_size", "check_word_size", "check_graph", "MAX_SEED"]
