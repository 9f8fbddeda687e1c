"""The 7-number genome of §3.6 and its one-to-one map to canonical words.

``[speed, fac+, fac-, adapt+, adapt-, n+, n-]``: the first five are 0/1 — (i) speed control through the
feedback pathway, (ii-iii) facilitation on each bus's feed-forward path, (iv-v) range adaptation on each —
and the pool sizes ``n+``, ``n-`` are in :data:`POOL_SIZES`. Each genome is exactly one canonical word (one
feed-forward path per bus; the speed gene puts a feedback path on *both* buses) and back.

The language is larger than the genome: a word with several feed-forward paths on a bus, a feedback path on
one bus only, or another pool size parses and compiles, and :func:`word_to_genome` raises
:class:`~snnctl.errors.NotRepresentableError` saying why.

Examples
--------
>>> w = genome_to_word([1, 0, 1, 1, 0, 15, 15])
>>> (w.plus.ff[0].syn, w.minus.ff[0].syn, w.plus.fb is not None)
(Syn(fac=False, adapt=True), Syn(fac=True, adapt=False), True)
>>> word_to_genome(w)
(1, 0, 1, 1, 0, 15, 15)
>>> len(list(all_genomes()))
1568
"""

from __future__ import annotations

import itertools
import numbers
from collections.abc import Iterable, Iterator
from typing import Any

from snnctl.errors import GenomeError, NotRepresentableError
from snnctl.lang.word import Bus, FbPath, FfPath, Syn, Word

__all__ = ["POOL_SIZES", "GENE_NAMES", "PAPER_GENOMES", "validate_genome", "parse_genome", "genome_to_word",
           "word_to_genome", "genome_reason", "all_genomes", "format_genome"]

#: Pool sizes the genome can express (§3.6).
POOL_SIZES = (1, 5, 10, 15, 20, 35, 50)
#: Names of the seven genes, in order.
GENE_NAMES = ("speed", "fac+", "fac-", "adapt+", "adapt-", "n+", "n-")
#: The three controllers of Fig. 2 (shortest, intermediate, longest word).
PAPER_GENOMES = {"B1": (0, 0, 0, 0, 0, 1, 1), "B2": (1, 0, 1, 1, 0, 15, 15), "B3": (1, 1, 1, 1, 1, 50, 50)}


def validate_genome(genome: Iterable[Any]) -> tuple[int, ...]:
    """Return ``genome`` as a tuple of 7 ints, or raise :class:`GenomeError` naming the bad gene.

    Examples
    --------
    >>> validate_genome([0, 0, 0, 0, 0, 1, 2])
    Traceback (most recent call last):
    ...
    snnctl.errors.GenomeError: gene 7 (n-) is 2; allowed pool sizes are 1, 5, 10, 15, 20, 35, 50
    """
    try:
        values = list(genome)
    except TypeError:
        raise GenomeError(f"a genome is a sequence of 7 numbers, not {genome!r}") from None
    if len(values) != 7:
        raise GenomeError(f"a genome has 7 numbers [{', '.join(GENE_NAMES)}], this one has {len(values)}")
    out: list[int] = []
    for i, (name, v) in enumerate(zip(GENE_NAMES, values), 1):
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not float(v).is_integer():
            raise GenomeError(f"gene {i} ({name}) is {v!r}; genes are whole numbers")
        g = int(v) if isinstance(v, numbers.Integral) else int(float(v))
        if i <= 5 and g not in (0, 1):
            raise GenomeError(f"gene {i} ({name}) is {g}; allowed values are 0 and 1")
        if i > 5 and g not in POOL_SIZES:
            raise GenomeError(f"gene {i} ({name}) is {g}; allowed pool sizes are "
                              f"{', '.join(map(str, POOL_SIZES))}")
        out.append(g)
    return tuple(out)


def parse_genome(text: str) -> tuple[int, ...]:
    """Parse ``"1,0,1,1,0,15,15"`` (brackets and spaces allowed) into a valid genome tuple.

    Examples
    --------
    >>> parse_genome("[1, 0, 1, 1, 0, 15, 15]")
    (1, 0, 1, 1, 0, 15, 15)
    """
    body = text.strip().removeprefix("[").removesuffix("]")
    parts = [p.strip() for p in body.replace(" ", ",").split(",") if p.strip()]
    values: list[int] = []
    for i, p in enumerate(parts, 1):
        try:
            values.append(int(p))
        except ValueError:
            raise GenomeError(f"gene {i} is {p!r}, not a whole number (write e.g. 1,0,1,1,0,15,15)") from None
    return validate_genome(values)


def genome_to_word(genome: Iterable[Any]) -> Word:
    """Return the canonical :class:`Word` of a genome.

    Examples
    --------
    >>> w = genome_to_word([0, 1, 0, 0, 1, 5, 10])
    >>> w.plus.ff[0].syn, w.minus.ff[0].syn, (w.plus.pool, w.minus.pool), w.plus.fb
    (Syn(fac=True, adapt=False), Syn(fac=False, adapt=True), (5, 10), None)
    """
    speed, fac_p, fac_m, ad_p, ad_m, n_p, n_m = validate_genome(genome)
    fb = FbPath() if speed else None
    return Word(Bus("+", (FfPath(Syn(bool(fac_p), bool(ad_p))),), fb, n_p),
                Bus("-", (FfPath(Syn(bool(fac_m), bool(ad_m))),), fb, n_m))


def genome_reason(word: Word) -> str | None:
    """Why ``word`` has no genome, or ``None`` when it has one.

    Examples
    --------
    >>> from dataclasses import replace
    >>> w = genome_to_word([1, 0, 0, 0, 0, 1, 1])
    >>> genome_reason(w) is None
    True
    >>> genome_reason(replace(w, minus=replace(w.minus, fb=None)))
    "only bus + has a speed feedback path; the genome's speed gene puts one on both buses"
    """
    reasons = []
    for b in word.buses:
        if len(b.ff) != 1:
            reasons.append(f"bus {b.sign} has {len(b.ff)} feed-forward paths; the genome describes exactly one")
        if b.pool not in POOL_SIZES:
            reasons.append(f"bus {b.sign} has a pool of {b.pool} MN; the genome's pool sizes are "
                           f"{', '.join(map(str, POOL_SIZES))}")
    if (word.plus.fb is None) != (word.minus.fb is None):
        on = "+" if word.plus.fb is not None else "-"
        reasons.append(f"only bus {on} has a speed feedback path; the genome's speed gene puts one on both buses")
    return "; ".join(reasons) or None


def word_to_genome(word: Word) -> tuple[int, ...]:
    """Return the genome of ``word``, or raise :class:`NotRepresentableError` saying why there is none.

    Examples
    --------
    >>> word_to_genome(genome_to_word(PAPER_GENOMES["B2"]))
    (1, 0, 1, 1, 0, 15, 15)
    >>> from snnctl.lang import parse_word
    >>> word_to_genome(parse_word("net theta_d -> theta { bus + { ff eN => syn ff eN => syn MN[1] } "
    ...                           "bus - { ff eN => syn MN[1] } }"))
    Traceback (most recent call last):
    ...
    snnctl.errors.NotRepresentableError: this word has no genome: bus + has 2 feed-forward paths; the genome ...
    """
    reason = genome_reason(word)
    if reason:
        raise NotRepresentableError(f"this word has no genome: {reason}")
    p, m = word.plus, word.minus
    sp, sm = p.ff[0].syn, m.ff[0].syn
    return (int(p.fb is not None), int(sp.fac), int(sm.fac), int(sp.adapt), int(sm.adapt), p.pool, m.pool)


def all_genomes() -> Iterator[tuple[int, ...]]:
    """Iterate over all 2^5 · 7^2 = 1,568 genomes, in lexicographic order.

    Examples
    --------
    >>> g = list(all_genomes())
    >>> len(g), g[0], g[-1]
    (1568, (0, 0, 0, 0, 0, 1, 1), (1, 1, 1, 1, 1, 50, 50))
    """
    for bits in itertools.product((0, 1), repeat=5):
        for n_p, n_m in itertools.product(POOL_SIZES, repeat=2):
            yield (*bits, n_p, n_m)


def format_genome(genome: Iterable[Any]) -> str:
    """``(1, 0, ...)`` → ``"[1,0,...]"``.

    Examples
    --------
    >>> format_genome((1, 0, 1, 1, 0, 15, 15))
    '[1,0,1,1,0,15,15]'
    """
    return "[" + ",".join(str(int(g)) for g in genome) + "]"
