"""Every known mistake in the catalogue produces its message, with line, column and a caret."""

import pytest

from snnctl.errors import WordSyntaxError
from snnctl.lang import parse_word
from snnctl.lang.catalogue import CATALOGUE

CASES = [(label, bad) for label, examples in CATALOGUE.items() for bad in examples]


@pytest.mark.parametrize("label,bad", CASES)
def test_catalogue_example_gets_its_message(label, bad):
    with pytest.raises(WordSyntaxError) as info:
        parse_word(bad, source="w.snn")
    err = info.value
    assert err.label == label
    assert str(err).startswith(f"w.snn:{err.line}:{err.column}: unexpected ")
    assert label in str(err)
    assert err.context.splitlines()[-1].strip() == "^"
    assert err.expected


def test_a_new_mistake_in_a_known_place_gets_the_known_label():
    # not in the catalogue, but it fails where "bus + { ff eN => syn adapt }" does
    with pytest.raises(WordSyntaxError, match="a bus ends with its motor pool"):
        parse_word("net theta_d -> theta { bus + { ff eN => syn fac ff eN => syn adapt } "
                   "bus - { ff eN => syn MN[1] } }")


def test_error_on_a_later_line_points_there():
    text = "net theta_d -> theta {\n    bus + { ff eN => syn MN[1] }\n    bus - { ff eN => syn fac fac MN[1] }\n}\n"
    with pytest.raises(WordSyntaxError) as info:
        parse_word(text)
    assert (info.value.line, info.value.column) == (3, 30)
    assert info.value.context.splitlines()[0] == "    bus - { ff eN => syn fac fac MN[1] }"
    assert info.value.context.splitlines()[1] == " " * 29 + "^"


def test_unexpected_end():
    with pytest.raises(WordSyntaxError, match="unexpected the end of the word") as info:
        parse_word("net theta_d -> theta {\n bus + { ff eN => syn MN[1] }\n")
    assert "'bus'" in ", ".join(info.value.expected)
