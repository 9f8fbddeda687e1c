"""Enumerating and sampling the language.

:func:`genome_words` enumerates every word the genome can express. :func:`sample_text` draws a random
derivation from the grammar itself — it walks lark's compiled rules of ``grammar/snnctl.lark``, so it never
restates the language — and :func:`sample_words` parses such derivations into words. Every random choice
comes from ``seed``.

Examples
--------
>>> texts = [sample_text(seed=s) for s in range(3)]
>>> texts == [sample_text(seed=s) for s in range(3)]
True
>>> len(sample_words(5, seed=1))
5
"""

from __future__ import annotations

import functools
from collections.abc import Iterator
from typing import Any

import numpy as np

from snnctl._rng import make_rng
from snnctl.lang.genome import POOL_SIZES, all_genomes, genome_to_word
from snnctl.lang.parse import parse_word, parser
from snnctl.lang.word import Word

__all__ = ["genome_words", "sample_text", "sample_words"]


def genome_words() -> Iterator[tuple[tuple[int, ...], Word]]:
    """Yield ``(genome, word)`` for all 1,568 genomes.

    Examples
    --------
    >>> pairs = list(genome_words())
    >>> len(pairs), pairs[0][0], pairs[0][1].plus.pool
    (1568, (0, 0, 0, 0, 0, 1, 1), 1)
    """
    for g in all_genomes():
        yield g, genome_to_word(g)


_Tables = tuple[dict[str, list[list[tuple[bool, str]]]], dict[str, Any], dict[str, float]]


@functools.cache
def _grammar_tables() -> _Tables:
    lk = parser()
    rules: dict[str, list[list[tuple[bool, str]]]] = {}
    for r in lk.rules:
        rules.setdefault(r.origin.name, []).append([(s.is_term, s.name) for s in r.expansion])
    terminals = {t.name: t.pattern for t in lk.terminals}
    # Shortest derivation length of each nonterminal (a fixpoint), to end recursion when deep.
    inf = float("inf")
    shortest = {name: inf for name in rules}
    changed = True
    while changed:
        changed = False
        for name, expansions in rules.items():
            for exp in expansions:
                n = sum(1 if is_term else shortest[sym] for is_term, sym in exp)
                if n < shortest[name]:
                    shortest[name], changed = n, True
    return rules, terminals, shortest


def _terminal_text(name: str, pattern: Any, rng: np.random.Generator, max_pool: int, p_genome_pool: float) -> str:
    if pattern.type == "str":
        value: str = pattern.value
        return value
    if name == "SIZE":
        if rng.random() < p_genome_pool:
            return str(POOL_SIZES[rng.integers(len(POOL_SIZES))])
        return str(int(rng.integers(1, max_pool + 1)))
    raise ValueError(f"no sampler for terminal {name} ({pattern.value!r})")  # pragma: no cover


def sample_text(*, seed: int | np.random.Generator | None = None, max_depth: int = 12, p_extend: float = 0.25,
                max_pool: int = 60, p_genome_pool: float = 0.7) -> str:
    """Return the text of one random derivation of the grammar.

    Parameters
    ----------
    seed : int or numpy.random.Generator, optional
    max_depth : int
        Below this depth, only the shortest expansions are taken (so every derivation ends).
    p_extend : float
        Probability of taking a longer (e.g. recursive) expansion where a shorter one exists: it sets how
        often buses get extra feed-forward paths, feedback paths and dynamic connections.
    max_pool : int
        Largest pool size drawn when the size is not one of the genome's.
    p_genome_pool : float
        Probability that a pool size is one of the genome's seven.

    Examples
    --------
    >>> sample_text(seed=1)
    'net theta_d -> theta { bus + { ff eN => syn fac MN [ 50 ] } bus - { ff eN => syn MN [ 10 ] } }'
    >>> parse_word(sample_text(seed=1)).minus.pool
    10
    """
    rng = make_rng(seed)
    rules, terminals, shortest = _grammar_tables()
    out: list[str] = []

    def length(exp: list[tuple[bool, str]]) -> float:
        return sum(1 if is_term else shortest[sym] for is_term, sym in exp)

    def derive(name: str, depth: int) -> None:
        expansions = sorted(rules[name], key=length)
        if depth >= max_depth or len(expansions) == 1:
            exp = expansions[0]
        else:
            # the shortest expansion, or with probability p_extend one of the longer ones
            exp = expansions[0] if rng.random() >= p_extend else expansions[1 + int(rng.integers(len(expansions) - 1))]
        for is_term, sym in exp:
            if is_term:
                out.append(_terminal_text(sym, terminals[sym], rng, max_pool, p_genome_pool))
            else:
                derive(sym, depth + 1)

    derive("start", 0)
    return " ".join(out)


def sample_words(n: int, *, seed: int | np.random.Generator | None = None, **options: Any) -> list[Word]:
    """Return ``n`` random words (parsed derivations of :func:`sample_text`); options as there.

    Examples
    --------
    >>> words = sample_words(5, seed=0)
    >>> [(w.plus.pool, w.minus.pool) for w in words] == [(w.plus.pool, w.minus.pool) for w in sample_words(5, seed=0)]
    True
    >>> [w.plus.pool for w in words]
    [49, 35, 1, 20, 10]
    """
    rng = make_rng(seed)
    return [parse_word(sample_text(seed=rng, **options)) for _ in range(n)]
