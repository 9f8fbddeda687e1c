"""snnctl: realistic 3D character motion from small spiking-neural-network joint controllers.

An implementation of Polykretis, Patil, Aanjaneya & Michmizos (2023), "An Interactive Framework for Visually
Realistic 3D Motion Synthesis using Evolutionarily-trained Spiking Neural Networks".

The layers, each a sub-package:

- :mod:`snnctl.lang` — the controller grammar (``grammar/snnctl.lark``), words, genomes;
- :mod:`snnctl.network` — word → network graph (networkx), JSON, drawings;
- :mod:`snnctl.sim` — the model (Eq. 1-4) in Brian2 and in a batched numpy reference simulator;
- :mod:`snnctl.motion` — motion data, trigger points (Algorithm 1), ERR (Eq. 5), interpolation baselines;
- :mod:`snnctl.search` — Algorithm 2, whole-character fitting, reconstruction and transfer;
- :mod:`snnctl.studio` — the interactive browser studio.

>>> import snnctl
>>> snnctl.word_to_genome(snnctl.parse_word(snnctl.format_word(snnctl.genome_to_word([0, 0, 0, 0, 0, 1, 1]))))
(0, 0, 0, 0, 0, 1, 1)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from snnctl._lazy import lazy_exports
from snnctl._version import __version__
from snnctl.errors import SnnctlError

__all__ = [
    "__version__", "SnnctlError",
    "Word", "parse_word", "read_word", "format_word", "genome_to_word", "word_to_genome", "all_genomes",
    "sample_words", "POOL_SIZES", "PAPER_GENOMES",
    "word_to_graph", "count_by_kind", "graph_to_json", "graph_from_json", "draw_graph",
    "Controller",
]

# The names above are imported when first read, so ``import snnctl`` (and the command line's ``--version`` and
# ``--help``) costs milliseconds instead of loading networkx, NumPy and the simulator.
__getattr__, __dir__ = lazy_exports(__name__, {
    "snnctl.lang": ("Word", "parse_word", "read_word", "format_word", "genome_to_word", "word_to_genome",
                    "all_genomes", "sample_words", "POOL_SIZES", "PAPER_GENOMES"),
    "snnctl.network": ("word_to_graph", "count_by_kind", "graph_to_json", "graph_from_json", "draw_graph"),
    "snnctl.controller": ("Controller",),
}, submodules=("lang", "network", "sim", "motion", "search", "export", "studio", "cli", "controller", "limits"))

if TYPE_CHECKING:
    from snnctl.controller import Controller
    from snnctl.lang import (
                             PAPER_GENOMES,
                             POOL_SIZES,
                             Word,
                             all_genomes,
                             format_word,
                             genome_to_word,
                             parse_word,
                             read_word,
                             sample_words,
                             word_to_genome,
    )
    from snnctl.network import count_by_kind, draw_graph, graph_from_json, graph_to_json, word_to_graph

