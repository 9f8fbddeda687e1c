"""Word → network graph (a :class:`networkx.DiGraph`), following ``docs/graph-schema.md``.

Nodes are neurons (``eN``, ``dN``, ``PSI``, ``MN``) plus two non-neuron nodes: the input ``theta_d`` and the
joint ``theta``. Edges are synapses with their ``kind``; the loop through the joint is recorded in
``G.graph["feedback"]``. The static motor weights W ~ U(0, 1) are drawn from ``seed`` in a fixed order, so a
word and a seed always give the same graph.

Examples
--------
>>> from snnctl.lang import genome_to_word
>>> G = word_to_graph(genome_to_word([1, 0, 1, 1, 0, 15, 15]), seed=0)
>>> count_by_kind(G)["neurons"]
{'eN': 2, 'dN': 2, 'PSI': 1, 'MN': 30}
>>> G.graph["genome"]
[1, 0, 1, 1, 0, 15, 15]
"""

from __future__ import annotations

import math
import numbers
from collections import Counter
from collections.abc import Iterable, Sequence
from typing import Any

import networkx as nx
import numpy as np

from snnctl._rng import make_rng
from snnctl.errors import GraphError
from snnctl.lang.genome import genome_reason, word_to_genome
from snnctl.lang.parse import MAX_POOL, parse_word
from snnctl.lang.word import Bus, FbPath, FfPath, Syn, Word, format_word
from snnctl.limits import MAX_NEURONS, MAX_SYNAPSES, check_limit

__all__ = ["SCHEMA", "INPUT", "OUTPUT", "NEURON_KINDS", "SYNAPSE_KINDS", "MAX_SEED", "word_to_graph",
           "genome_graph", "count_by_kind", "neurons", "word_size", "check_word_size"]

SCHEMA = 1
INPUT = "theta_d"
OUTPUT = "theta"
NEURON_KINDS = ("eN", "dN", "PSI", "MN")
SYNAPSE_KINDS = ("input", "feedback", "derivative", "speed", "static", "motor", "presynaptic", "actuation")


def _positive(name: str, value: Any) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real) or not math.isfinite(value) \
            or value <= 0:
        raise GraphError(f"{name} = {value!r}: allowed a positive finite number (1 is the neutral value)")
    return float(value)


#: The largest seed of the motor weights (that of a fit: ``snnctl fit --seed``).
MAX_SEED = 2**63 - 1


def _check_seed(seed: Any) -> None:
    if isinstance(seed, np.random.Generator):
        return
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, numbers.Integral) or not 0 <= int(seed) <= MAX_SEED:
        raise GraphError(f"seed = {seed!r}: allowed a whole number from 0 to 2**63 - 1 (or a numpy Generator)")


def _check_word(word: Any) -> None:
    """Refuse what the parser never makes: a word built by hand with a bus the grammar does not allow."""
    if not isinstance(word, Word):
        raise GraphError(f"word is a {type(word).__name__}: allowed a snnctl.lang.Word or a word's text")
    for bus, sign in ((word.plus, "+"), (word.minus, "-")):
        where = f"word: bus {'plus' if sign == '+' else 'minus'}"
        if not isinstance(bus, Bus) or bus.sign != sign:
            raise GraphError(f"{where} is {bus!r}: allowed a snnctl.lang.Bus with sign {sign!r}")
        if not isinstance(bus.ff, tuple) or not bus.ff or not all(
                isinstance(p, FfPath) and isinstance(p.syn, Syn) for p in bus.ff):
            raise GraphError(f"{where}: ff is {bus.ff!r}: allowed one or more snnctl.lang.FfPath")
        if bus.fb is not None and not isinstance(bus.fb, FbPath):
            raise GraphError(f"{where}: fb is {bus.fb!r}: allowed None or a snnctl.lang.FbPath")
        if isinstance(bus.pool, (bool, np.bool_)) or not isinstance(bus.pool, numbers.Integral) \
                or not 1 <= bus.pool <= MAX_POOL:
            raise GraphError(f"{where}: pool is {bus.pool!r}: allowed a whole number of MN from 1 to {MAX_POOL}")


def word_to_graph(word: Word | str, *, seed: int | np.random.Generator = 0, gain: float = 1.0, speed: float = 1.0,
                  scale: float = 1.0) -> nx.DiGraph:
    """Compile a :class:`~snnctl.lang.word.Word`, or a word's text, into its network graph.

    Parameters
    ----------
    word : Word or str
        A parsed word (:func:`snnctl.lang.parse_word`) or its text, parsed here (a text the grammar does not
        accept raises :class:`~snnctl.errors.WordSyntaxError` with its line and column); a word built by hand
        is checked for what the grammar allows (two buses ``+`` and ``-``, each with one or more ff paths and a
        pool of 1 to ``MAX_POOL`` MN).
    seed : int or numpy.random.Generator
        Seed of the motor weights W ~ U(0, 1): a whole number from 0 to :data:`MAX_SEED`.
    gain : float
        Drive gain of every eN: the weight of its ``input`` edge (multiplies the model's ``k_in``).
    speed : float
        Strength of the MN pools: the weight of every ``actuation`` edge (multiplies the model's joint
        ``step``) — the continuous pool-size spectrum of rule 10.
    scale : float
        Radians per controller unit, stored on the joint node: the controller works in units of ``scale``
        (a DOF's range when fitted by the search; 1 for the absolute model).

    Returns
    -------
    networkx.DiGraph

    Raises
    ------
    WordSyntaxError
        For a text that is not a word.
    GraphError
        For a word, seed or gene the graph cannot be built from, naming it and what is allowed.

    Examples
    --------
    >>> G = word_to_graph("net theta_d -> theta { bus + { ff eN => syn MN[3] } bus - { ff eN => syn MN[3] } }")
    >>> count_by_kind(G)["neurons"]
    {'eN': 2, 'MN': 6}
    """
    if isinstance(word, str):
        word = parse_word(word)
    _check_word(word)
    _check_seed(seed)
    check_word_size(word)
    gain, speed, scale = _positive("gain", gain), _positive("speed", speed), _positive("scale", scale)
    rng = make_rng(seed)
    reason = genome_reason(word)
    G = nx.DiGraph(schema=SCHEMA, word=format_word(word, layout="line"),
                   genome=None if reason else list(word_to_genome(word)), genome_reason=reason,
                   input=INPUT, output=OUTPUT, seed=None if isinstance(seed, np.random.Generator) else int(seed))
    G.add_node(INPUT, kind="input")
    G.add_node(OUTPUT, kind="joint", scale=scale)
    feedback = []
    for bus in word.buses:
        s = 1 if bus.sign == "+" else -1
        b = bus.sign
        mns = [f"{b}/MN{j}" for j in range(bus.pool)]
        for j, mn in enumerate(mns):
            G.add_node(mn, kind="MN", bus=b, index=j, pos=_list(bus.pool_pos))
            G.add_edge(mn, OUTPUT, kind="actuation", sign=s, weight=speed)
        ens = []
        for i, path in enumerate(bus.ff):
            en = f"{b}/eN{i}"
            ens.append(en)
            G.add_node(en, kind="eN", bus=b, index=i, pos=_list(path.pos))
            G.add_edge(INPUT, en, kind="input", sign=s, weight=gain)
            G.add_edge(OUTPUT, en, kind="feedback", sign=-s, weight=1.0)
            feedback.append([OUTPUT, en])
            psi = None
            if path.syn.adapt:
                psi = f"{b}/PSI{i}"
                G.add_node(psi, kind="PSI", bus=b, index=i, pos=_list(path.pos))
                G.add_edge(en, psi, kind="static", weight=1.0)
                G.add_edge(psi, en, kind="presynaptic", weight=1.0)
            W = rng.uniform(0.0, 1.0, size=bus.pool)
            for mn, w in zip(mns, W):
                G.add_edge(en, mn, kind="motor", W=float(w), weight=float(w), fac=bool(path.syn.fac), psi=psi)
        if bus.fb is not None:
            dn = f"{b}/dN"
            G.add_node(dn, kind="dN", bus=b, index=0, pos=_list(bus.fb.pos))
            G.add_edge(OUTPUT, dn, kind="derivative", sign=s, weight=1.0)
            feedback.append([OUTPUT, dn])
            for en in ens:
                G.add_edge(dn, en, kind="speed", weight=-1.0)
    G.graph["feedback"] = feedback
    return G


def genome_graph(genome: Iterable[int], *, seed: int | np.random.Generator = 0, gain: float = 1.0,
                 speed: float = 1.0, scale: float = 1.0) -> nx.DiGraph:
    """The graph of a 7-number genome's canonical word: ``word_to_graph(genome_to_word(genome), ...)``.

    Examples
    --------
    >>> genome_graph([0, 0, 0, 0, 0, 1, 1]).graph["genome"]
    [0, 0, 0, 0, 0, 1, 1]
    """
    from snnctl.lang import genome_to_word

    return word_to_graph(genome_to_word(genome), seed=seed, gain=gain, speed=speed, scale=scale)
def word_size(word: Word) -> tuple[int, int]:
    """``(neurons, synapses)`` of the network :func:`word_to_graph` would build, counted from the word alone.

    Examples
    --------
    >>> from snnctl.lang import genome_to_word
    >>> word_size(genome_to_word([1, 0, 1, 1, 0, 15, 15]))
    (35, 64)
    """
    n_neurons = n_synapses = 0
    for bus in word.buses:
        n_ff = len(bus.ff)
        n_psi = sum(1 for p in bus.ff if p.syn.adapt)
        n_dn = 0 if bus.fb is None else 1
        n_neurons += n_ff + n_psi + n_dn + bus.pool
        n_synapses += n_ff * bus.pool + 2 * n_psi + n_dn * n_ff + bus.pool
    return n_neurons, n_synapses


def check_word_size(word: Word) -> None:
    """Refuse a word whose network is over :data:`~snnctl.limits.MAX_NEURONS` or ``MAX_SYNAPSES``.

    Examples
    --------
    >>> from dataclasses import replace
    >>> from snnctl.lang import genome_to_word
    >>> w = genome_to_word([0, 0, 0, 0, 0, 50, 50])
    >>> check_word_size(w)
    >>> check_word_size(replace(w, plus=replace(w.plus, pool=10**6)))
    Traceback (most recent call last):
    ...
    snnctl.errors.ResourceLimitError: neurons of the word's network: 1,000,052 is over the limit of 10,000; use ...
    """
    n_neurons, n_synapses = word_size(word)
    hint = "use fewer ff paths or a smaller MN pool (see docs/limits.md)"
    check_limit("neurons of the word's network", n_neurons, MAX_NEURONS, hint)
    check_limit("synapses of the word's network", n_synapses, MAX_SYNAPSES, hint)


def _list(pos: Sequence[Any] | None) -> list[Any] | None:
    return None if pos is None else list(pos)


def neurons(G: nx.DiGraph, kind: str | None = None) -> list[str]:
    """Neuron node ids of ``G`` (optionally of one ``kind``), in insertion order.

    Examples
    --------
    >>> G = genome_graph([1, 0, 0, 1, 0, 1, 1])
    >>> neurons(G)
    ['+/MN0', '+/eN0', '+/PSI0', '+/dN', '-/MN0', '-/eN0', '-/dN']
    >>> neurons(G, "PSI")
    ['+/PSI0']
    """
    return [n for n, k in G.nodes(data="kind") if k in NEURON_KINDS and (kind is None or k == kind)]


def count_by_kind(G: nx.DiGraph) -> dict[str, dict[str, int]]:
    """Neuron and synapse counts by kind, as ``{"neurons": {...}, "synapses": {...}}``.

    Only synapses between neurons and the joint's actuation count as synapses; the analog ``input``,
    ``feedback`` and ``derivative`` drives are counted under ``"drives"``.

    Examples
    --------
    >>> counts = count_by_kind(genome_graph([1, 0, 0, 1, 0, 5, 1]))
    >>> counts["neurons"]
    {'eN': 2, 'dN': 2, 'PSI': 1, 'MN': 6}
    >>> counts["synapses"]
    {'speed': 2, 'static': 1, 'motor': 6, 'presynaptic': 1, 'actuation': 6}
    >>> counts["drives"]
    {'input': 2, 'feedback': 2, 'derivative': 2}
    """
    n = Counter(k for _, k in G.nodes(data="kind") if k in NEURON_KINDS)
    e = Counter(k for _, _, k in G.edges(data="kind"))
    drives = {k: e.pop(k) for k in ("input", "feedback", "derivative") if k in e}
    return {"neurons": {k: n[k] for k in NEURON_KINDS if n[k]},
            "synapses": {k: e[k] for k in SYNAPSE_KINDS if e.get(k)},
            "drives": drives}
