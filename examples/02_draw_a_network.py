"""
Draw the network of a word
==========================

``word_to_graph`` compiles a word into a ``networkx.DiGraph`` of neurons and synapses (the paper's Fig. 2B);
``draw_graph`` draws it (``save_drawing`` writes the PNG, as ``snnctl draw`` does).
"""

import matplotlib

matplotlib.use("Agg")

import snnctl
from _out import out_dir
from snnctl.network import save_drawing

word = snnctl.genome_to_word(snnctl.PAPER_GENOMES["B2"])
G = snnctl.word_to_graph(word, seed=0)
print(snnctl.count_by_kind(G))
snnctl.draw_graph(G, title="Fig. 2 B2 " + str(list(snnctl.PAPER_GENOMES["B2"])))
path = out_dir() / "fig2_b2_network.png"
save_drawing(G, path, title="Fig. 2 B2")
print("wrote", path)

# %%
# The longest word, B3: facilitation, range adaptation and speed feedback on both buses, 50 motor neurons each.
snnctl.draw_graph(snnctl.word_to_graph(snnctl.genome_to_word(snnctl.PAPER_GENOMES["B3"]), seed=0),
                  title="Fig. 2 B3 " + str(list(snnctl.PAPER_GENOMES["B3"])))
