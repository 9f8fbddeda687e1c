"""
Draw the network of a word
==========================

``word_to_graph`` compiles a word into a ``networkx.DiGraph`` of neurons and synapses (the paper's Fig. 2B);
``save_drawing`` draws it.
"""

import snnctl
from snnctl.network import save_drawing

from _out import out_dir

word = snnctl.genome_to_word(snnctl.PAPER_GENOMES["B2"])
G = snnctl.word_to_graph(word, seed=0)
print(snnctl.count_by_kind(G))
path = out_dir() / "fig2_b2_network.png"
save_drawing(G, path, title="Fig. 2 B2")
print("wrote", path)
