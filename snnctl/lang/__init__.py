"""The controller language: grammar, words, genomes.

>>> from snnctl.lang import parse_word, format_word, genome_to_word, word_to_genome
>>> w = genome_to_word([1, 1, 1, 1, 1, 50, 50])
>>> word_to_genome(parse_word(format_word(w)))
(1, 1, 1, 1, 1, 50, 50)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from snnctl._lazy import lazy_exports

__all__ = [
    "Syn", "FfPath", "FbPath", "Bus", "Word", "format_word",
    "parse_word", "read_word", "parse_tree", "grammar_path", "grammar_text", "MAX_POOL",
    "POOL_SIZES", "GENE_NAMES", "PAPER_GENOMES", "validate_genome", "parse_genome", "genome_to_word",
    "word_to_genome", "genome_reason", "all_genomes", "format_genome",
    "genome_words", "sample_text", "sample_words",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "snnctl.lang.derive": ("genome_words", "sample_text", "sample_words"),
    "snnctl.lang.genome": ("GENE_NAMES", "PAPER_GENOMES", "POOL_SIZES", "all_genomes", "format_genome",
                           "genome_reason", "genome_to_word", "parse_genome", "validate_genome", "word_to_genome"),
    "snnctl.lang.parse": ("MAX_POOL", "grammar_path", "grammar_text", "parse_tree", "parse_word", "read_word"),
    "snnctl.lang.word": ("Bus", "FbPath", "FfPath", "Syn", "Word", "format_word"),
})

if TYPE_CHECKING:
    from snnctl.lang.derive import genome_words, sample_text, sample_words
    from snnctl.lang.genome import (
        GENE_NAMES,
        PAPER_GENOMES,
        POOL_SIZES,
        all_genomes,
        format_genome,
        genome_reason,
        genome_to_word,
        parse_genome,
        validate_genome,
        word_to_genome,
    )
    from snnctl.lang.parse import MAX_POOL, grammar_path, grammar_text, parse_tree, parse_word, read_word
    from snnctl.lang.word import Bus, FbPath, FfPath, Syn, Word, format_word
