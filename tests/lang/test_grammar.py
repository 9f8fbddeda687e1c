"""The language: parsing, canonical text, genomes, enumeration, sampling."""

import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.lark import from_lark

from snnctl.errors import GenomeError, NotRepresentableError, WordSyntaxError
from snnctl.lang import (
    PAPER_GENOMES,
    POOL_SIZES,
    all_genomes,
    format_word,
    genome_to_word,
    grammar_path,
    parse_genome,
    parse_tree,
    parse_word,
    read_word,
    sample_words,
    validate_genome,
    word_to_genome,
)
from snnctl.lang.parse import parser
from snnctl.network import word_to_graph

ROOT = Path(__file__).resolve().parents[2]
WORDS = ROOT / "examples" / "words"


def test_packaged_grammar_is_the_source_of_truth():
    assert grammar_path().read_text() == (ROOT / "grammar" / "snnctl.lark").read_text()


def test_all_genomes_round_trip_through_text():
    genomes = list(all_genomes())
    assert len(genomes) == len(set(genomes)) == 2**5 * 7**2
    texts = set()
    for g in genomes:
        text = format_word(genome_to_word(g))
        texts.add(text)
        assert word_to_genome(parse_word(text)) == g
        assert word_to_genome(parse_word(format_word(genome_to_word(g), layout="line"))) == g
    assert len(texts) == len(genomes)  # one canonical word per genome


@pytest.mark.parametrize("name,genome", sorted(PAPER_GENOMES.items()))
def test_paper_words_ship_as_files(name, genome):
    word = read_word(WORDS / f"fig2_{name.lower()}.snn")
    assert word_to_genome(word) == genome


def test_comments_and_free_layout():
    text = """# a comment
    net   theta_d->theta{bus+{ff eN=>syn fac   # facilitation
    MN[5]}
       bus - { ff eN => syn adapt MN[50] } }"""
    assert word_to_genome(parse_word(text)) == (0, 1, 0, 0, 1, 5, 50)


def test_derivation_tree_follows_the_rules():
    tree = parse_tree(format_word(genome_to_word(PAPER_GENOMES["B2"])))
    names = {t.data for t in tree.iter_subtrees()}
    assert {"net", "buses", "bus_plus", "bus_minus", "path_ens", "ff_path_ens", "fb_path_ens", "fb_path",
            "dynamic_ff_path", "dyn_con", "mn_pool", "ecm", "con"} <= names


@pytest.mark.parametrize("text,reason", [
    ("net theta_d -> theta { bus + { ff eN => syn ff eN => syn fac MN[5] } bus - { ff eN => syn MN[5] } }",
     "bus + has 2 feed-forward paths"),
    ("net theta_d -> theta { bus + { ff eN => syn MN[7] } bus - { ff eN => syn MN[5] } }", "pool of 7 MN"),
    ("net theta_d -> theta { bus + { ff eN => syn fb dN => syn MN[5] } bus - { ff eN => syn MN[5] } }",
     "only bus + has a speed feedback path"),
])
def test_words_beyond_the_genome_parse_compile_and_say_why(text, reason):
    word = parse_word(text)
    G = word_to_graph(word)
    assert G.graph["genome"] is None and reason in G.graph["genome_reason"]
    with pytest.raises(NotRepresentableError, match=re.escape(reason)):
        word_to_genome(word)


@pytest.mark.parametrize("bad,message", [
    ([0, 0, 0, 0, 0, 1], "has 6"),
    ([2, 0, 0, 0, 0, 1, 1], "gene 1 (speed) is 2; allowed values are 0 and 1"),
    ([0, 0, 0, 0, 0, 1, 3], "gene 7 (n-) is 3; allowed pool sizes are 1, 5, 10, 15, 20, 35, 50"),
    ([0, 0, 0, 0, 0.5, 1, 1], "gene 5 (adapt-) is 0.5; genes are whole numbers"),
    ("abc", "gene"),
])
def test_bad_genomes(bad, message):
    with pytest.raises(GenomeError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_genome(bad) if isinstance(bad, str) else validate_genome(bad)


def test_parse_genome_text():
    assert parse_genome("1,0,1,1,0,15,15") == parse_genome("[1, 0, 1, 1, 0, 15, 15]") == PAPER_GENOMES["B2"]
    with pytest.raises(GenomeError, match="gene 3 is 'x'"):
        parse_genome("1,0,x,1,0,15,15")


def test_sampling_is_seeded_and_covers_the_language():
    a = sample_words(60, seed=7, p_extend=0.4)
    assert [format_word(w) for w in a] == [format_word(w) for w in sample_words(60, seed=7, p_extend=0.4)]
    assert any(len(w.plus.ff) > 1 or len(w.minus.ff) > 1 for w in a)
    assert any(w.plus.pool not in POOL_SIZES for w in a)
    assert any(w.plus.ff[0].syn.fac and w.plus.ff[0].syn.adapt for w in a)
    for w in a:
        assert parse_word(format_word(w)) == w
        word_to_graph(w)


def test_pool_size_bound_is_reported_at_its_token():
    with pytest.raises(WordSyntaxError) as info:
        parse_word("net theta_d -> theta {\n bus + { ff eN => syn MN[5000] }\n bus - { ff eN => syn MN[1] } }")
    assert (info.value.line, info.value.column) == (2, 26)
    assert "too large" in str(info.value) and "^" in info.value.context


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
# a generated comment must end its line, or it would swallow the rest of the word
@given(from_lark(parser(), start="start",
                 explicit={"COMMENT": st.from_regex(r"#[a-z +\-]{0,10}\n", fullmatch=True)}))
def test_hypothesis_generated_words_parse_and_compile(text):
    try:
        word = parse_word(text)
    except WordSyntaxError as exc:  # only the pool-size bound may refuse a grammatical word
        assert "too large" in str(exc)
        return
    G = word_to_graph(word)
    assert G.number_of_nodes() == 2 + sum(len(b.ff) + b.pool + (b.fb is not None)
                                          + sum(p.syn.adapt for p in b.ff) for b in word.buses)
    assert parse_word(format_word(word)) == word
