"""Hand-built network graphs (schema 1, ``docs/graph-schema.md``) for tests and validation.

:func:`graph_from_genome` builds the graph of a 7-number genome
``[speed, fac+, fac-, psi+, psi-, n+, n-]`` directly, and :func:`graph_from_paths`
one with any number of paths per bus. They exist so that the simulators can be
tested on their own; :func:`genome_graph` uses the lead's
``snnctl.network.word_to_graph`` when that module is importable.
"""

from __future__ import annotations

import networkx as nx
import numpy as np

__all__ = ["graph_from_paths", "graph_from_genome", "genome_graph", "PAPER_GENOMES", "POOL_SIZES", "all_genomes"]

#: The three controllers of Fig. 2 (shortest, intermediate, longest word).
PAPER_GENOMES = ([0, 0, 0, 0, 0, 1, 1], [1, 0, 1, 1, 0, 15, 15], [1, 1, 1, 1, 1, 50, 50])
#: The MN pool sizes the genome allows.
POOL_SIZES = (1, 5, 10, 15, 20, 35, 50)


def all_genomes():
    """The 1,568 genomes, in lexicographic order."""
    out = []
    for bits in range(32):
        b = [(bits >> (4 - k)) & 1 for k in range(5)]
        for n1 in POOL_SIZES:
            for n2 in POOL_SIZES:
                out.append(b + [n1, n2])
    return out


def graph_from_paths(buses, *, speed=(False, False), pool=(1, 1), seed=0, word="<hand-built>"):
    """Build a schema-1 graph.

    Parameters
    ----------
    buses : (list, list)
        For bus ``+`` and bus ``-``, a list of paths, each a dict ``{"fac": bool, "psi": bool}``.
    speed : (bool, bool)
        Whether each bus has a dN.
    pool : (int, int)
        MN pool size of each bus.
    """
    rng = np.random.default_rng(seed)
    g = nx.DiGraph(schema=1, word=word, genome=None, genome_reason="hand-built", input="theta_d",
                   output="theta", feedback=[], seed=seed)
    g.add_node("theta_d", kind="input")
    g.add_node("theta", kind="joint")
    for bi, b in enumerate("+-"):
        s = 1 if b == "+" else -1
        n = int(pool[bi])
        for k in range(n):
            g.add_node(f"{b}/MN{k}", kind="MN", bus=b, index=k, pos=None)
            g.add_edge(f"{b}/MN{k}", "theta", kind="actuation", sign=s, weight=1)
        if speed[bi]:
            g.add_node(f"{b}/dN", kind="dN", bus=b, index=0, pos=None)
            g.add_edge("theta", f"{b}/dN", kind="derivative", sign=s, weight=1)
            g.graph["feedback"].append(("theta", f"{b}/dN"))
        for p, path in enumerate(buses[bi]):
            en = f"{b}/eN{p}"
            g.add_node(en, kind="eN", bus=b, index=p, pos=None)
            g.add_edge("theta_d", en, kind="input", sign=s, weight=1)
            g.add_edge("theta", en, kind="feedback", sign=-s, weight=1)
            g.graph["feedback"].append(("theta", en))
            if speed[bi]:
                g.add_edge(f"{b}/dN", en, kind="speed", weight=-1)
            psi = None
            if path.get("psi"):
                psi = f"{b}/PSI{p}"
                g.add_node(psi, kind="PSI", bus=b, index=p, pos=None)
                g.add_edge(en, psi, kind="static", weight=1)
                g.add_edge(psi, en, kind="presynaptic", weight=1)
            for k in range(n):
                w = float(rng.uniform(0.0, 1.0))
                g.add_edge(en, f"{b}/MN{k}", kind="motor", W=w, fac=bool(path.get("fac")), psi=psi, weight=w)
    return g


def graph_from_genome(genome, *, seed=0):
    """Graph of genome ``[speed, fac+, fac-, psi+, psi-, n+, n-]`` (one path per bus)."""
    sp, fa, fb, pa, pb, na, nb = (int(x) for x in genome)
    g = graph_from_paths(([{"fac": fa, "psi": pa}], [{"fac": fb, "psi": pb}]), speed=(bool(sp), bool(sp)),
                         pool=(na, nb), seed=seed, word=f"genome {list(genome)}")
    g.graph["genome"] = [int(x) for x in genome]
    g.graph["genome_reason"] = None
    return g


def genome_graph(genome, *, seed=0):
    """Graph of ``genome`` through ``snnctl.lang``/``snnctl.network`` when available, else by hand."""
    try:
        from snnctl.lang import genome_to_word
        from snnctl.network import word_to_graph
    except ImportError:
        return graph_from_genome(genome, seed=seed)
    return word_to_graph(genome_to_word(list(genome)), seed=seed)
