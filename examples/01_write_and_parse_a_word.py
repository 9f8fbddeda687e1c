"""
Write a controller word and parse it
====================================

A controller is a word of the grammar (``grammar/snnctl.lark``): plain text, free layout, ``#`` comments.
Parsing checks it, gives the canonical text, and — for the words the search explores — its 7-gene genome.
"""

import matplotlib

matplotlib.use("Agg")

import snnctl

text = """
# an intermediate word: speed feedback on both buses, facilitation on one
net theta_d -> theta {
    bus + { ff eN => syn adapt   fb dN => syn   MN[15] }
    bus - { ff eN => syn fac     fb dN => syn   MN[15] }
}
"""
word = snnctl.parse_word(text)
print(snnctl.format_word(word))
genome = snnctl.word_to_genome(word)
print("genome:", genome)

# The other direction: a genome gives back the same word.
assert snnctl.format_word(snnctl.genome_to_word(genome)) == snnctl.format_word(word)

# A mistake is reported with the line and column.
try:
    snnctl.parse_word("net theta_d -> theta { bus + { MN[7] } }")
except snnctl.SnnctlError as exc:
    print("error:", str(exc).splitlines()[0])

# %%
# The parsed word compiles to its network: here the + bus has range adaptation (a PSI neuron), the − bus a
# facilitating synapse, and both have speed feedback (dN).
snnctl.draw_graph(snnctl.word_to_graph(word, seed=0), title="the word above, as a network")
