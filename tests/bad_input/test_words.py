"""Bad controller words, through ``snnctl parse``, ``draw`` and ``simulate``: a clean error, files unchanged."""

import pytest
from bad_input_cases import WORD, case, case_timeout, check, fitted_fixture, word_file_fixture  # noqa: F401 - fixtures

from snnctl.lang.catalogue import CATALOGUE


def _net(body):
    return "net theta_d -> theta { " + body + " }\n"


BUS = "bus + { ff eN => syn MN[1] } bus - { ff eN => syn MN[1] }"
HUGE = _net("bus + { " + "ff eN => syn " * 20_000 + "MN[1000] } bus - { " + "ff eN => syn " * 20_000
            + "MN[1000] }")  # 0.7 MB: 40,000 ff paths
WIDE = _net("bus + { " + "ff eN => syn " * 250 + "MN[1000] } bus - { ff eN => syn MN[1000] }")  # 253,000 synapses
MANY = _net("bus + { " + "ff eN => syn adapt " * 3000 + "MN[1000] } bus - { " + "ff eN => syn " * 3000 + "MN[1] }")

# the catalogue of known mistakes: every example, with the label its message must carry
CATALOGUE_CASES = [case(f"catalogue-{i}-{j}", ["parse", "{tmp}/w.snn"], label.split(" (")[0][:40],
                        files={"w.snn": text})
                   for i, (label, texts) in enumerate(CATALOGUE.items()) for j, text in enumerate(texts)]

CASES = CATALOGUE_CASES + [
    case("empty", ["parse", "{tmp}/w.snn"], "w.snn", files={"w.snn": ""}),
    case("only-comment", ["parse", "{tmp}/w.snn"], "w.snn", files={"w.snn": "# nothing\n"}),
    case("whitespace", ["parse", "{tmp}/w.snn"], "w.snn", files={"w.snn": "   \n\t\n"}),
    case("not-utf8", ["parse", "{tmp}/w.snn"], "UTF-8", files={"w.snn": b"\xff\xfe net"}),
    case("nul-bytes", ["parse", "{tmp}/w.snn"], "w.snn", files={"w.snn": b"net\x00theta_d"}),
    case("missing-file", ["parse", "{tmp}/none.snn"], "no such file"),
    case("folder", ["parse", "{tmp}"], "no such file"),
    case("pool-0", ["parse", "{tmp}/w.snn"], "pool", files={"w.snn": _net(BUS.replace("MN[1] }", "MN[0] }", 1))}),
    case("pool-1001", ["parse", "{tmp}/w.snn"], "pool size 1001 is too large", "1 to 1000",
         files={"w.snn": _net(BUS.replace("MN[1]", "MN[1001]", 1))}),
    case("pool-5000-digits", ["parse", "{tmp}/w.snn"], "too large", "1 to 1000",
         files={"w.snn": _net(BUS.replace("MN[1]", "MN[" + "9" * 5000 + "]", 1))}),
    case("pool-leading-zeros", ["parse", "{tmp}/w.snn"], "w.snn",
         files={"w.snn": _net(BUS.replace("MN[1]", "MN[01]", 1))}),
    case("pool-negative", ["parse", "{tmp}/w.snn"], "w.snn", files={"w.snn": _net(BUS.replace("MN[1]", "MN[-1]", 1))}),
    case("pool-float", ["parse", "{tmp}/w.snn"], "w.snn", files={"w.snn": _net(BUS.replace("MN[1]", "MN[1e3]", 1))}),
    case("pool-unicode-digit", ["parse", "{tmp}/w.snn"], "w.snn",
         files={"w.snn": _net(BUS.replace("MN[1]", "MN[\u0663]", 1))}),
    case("huge-word-0.7MB", ["parse", "{tmp}/w.snn"], "characters", "over the limit", files={"w.snn": HUGE}),
    case("too-many-synapses", ["parse", "{tmp}/w.snn"], "synapses", "over the limit", "MN pool",
         files={"w.snn": WIDE}),
    case("too-many-neurons", ["parse", "{tmp}/w.snn"], "neurons", "over the limit", files={"w.snn": MANY}),
    case("draw-huge", ["draw", "{tmp}/w.snn", "-o", "{tmp}/w.png"], "over the limit", files={"w.snn": HUGE}),
    case("draw-wide", ["draw", "{tmp}/w.snn", "-o", "{tmp}/w.png"], "synapses", files={"w.snn": WIDE}),
    case("simulate-wide", ["simulate", "{tmp}/w.snn"], "synapses", files={"w.snn": WIDE}),
    case("simulate-syntax", ["simulate", "{tmp}/w.snn"], "w.snn:1", files={"w.snn": "net theta_d\n"}),
    case("draw-syntax", ["draw", "{tmp}/w.snn", "-o", "{tmp}/w.png"], "w.snn:1", files={"w.snn": "net\n"}),
    case("genome-short", ["genome", "1,0,1"], "genome"),
    case("genome-letters", ["genome", "a,b,c,d,e,f,g"], "genome"),
    case("genome-out-of-range", ["genome", "2,0,1,1,0,15,15"], "genome"),
    case("genome-5000-digits", ["genome", "1,0,1,1,0,15," + "9" * 5000], "genome"),
    case("genome-empty", ["genome", ""], "genome"),
    case("genome-negative", ["genome", "1,0,1,1,0,-15,15"], "genome"),
    case("three-buses", ["parse", "{tmp}/w.snn"], "two buses",
         files={"w.snn": _net(BUS + " bus + { ff eN => syn MN[1] }")}),
    case("trailing-garbage", ["parse", "{tmp}/w.snn"], "w.snn", files={"w.snn": WORD + "}}}"}),
]


@pytest.mark.parametrize("c", CASES)
def test_bad_word(c, tmp_path, capsys):
    check(c, tmp_path, capsys)


def test_limit_refused_before_building(tmp_path):
    """The 0.7 MB word is refused by its size alone, and a too-large network before any graph is built."""
    from snnctl.errors import ResourceLimitError
    from snnctl.lang import parse_word
    from snnctl.network import check_word_size, word_to_graph

    with pytest.raises(ResourceLimitError, match="characters"):
        parse_word(HUGE)
    word = parse_word(WIDE)
    with pytest.raises(ResourceLimitError, match="synapses"):
        check_word_size(word)
    with pytest.raises(ResourceLimitError, match="synapses"):
        word_to_graph(word)
