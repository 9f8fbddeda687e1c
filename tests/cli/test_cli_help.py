"""Every sub-command's ``--help`` has a description and examples, and every example is a valid command line."""

import argparse
import shlex

import pytest

from snnctl.cli import build_parser
from snnctl.lang import POOL_SIZES
from snnctl.search import NEIGHBOURHOODS
from snnctl.sim import available_backends


def _commands(parser, prefix=()):
    """(command words, parser) for every sub-command, nested ones (``motion convert``) included."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield prefix + (name,), sub
                yield from _commands(sub, prefix + (name,))


COMMANDS = dict(_commands(build_parser()))


def _examples(text):
    """The command lines of the ``examples:`` epilog (comments dropped, a pipe split into its commands)."""
    assert "\nexamples:\n" in text
    lines = text.split("\nexamples:\n", 1)[1].splitlines()
    out = []
    for line in lines:
        if not line.startswith("  snnctl "):
            break
        for part in line.split("#", 1)[0].split("|"):
            out.append(shlex.split(part))
    return out


def test_every_command_is_covered():
    names = {" ".join(c) for c in COMMANDS}
    assert {"parse", "genome", "draw", "simulate", "motion", "motion info", "motion triggers", "motion convert",
            "fit", "reconstruct", "demo", "studio"} <= names


@pytest.mark.parametrize("words", sorted(COMMANDS), ids=" ".join)
def test_help_has_description_and_valid_examples(words):
    parser = COMMANDS[words]
    text = parser.format_help()
    assert parser.description and len(parser.description) > 40, "a description of what the command does"
    examples = _examples(text)
    assert examples, f"snnctl {' '.join(words)} --help shows no example"
    assert any(tuple(e[1:1 + len(words)]) == words for e in examples), "an example of this very command"
    for argv in examples:
        assert argv[0] == "snnctl"
        build_parser().parse_args(argv[1:])  # exits (SystemExit) on an unknown option or a missing argument


def test_top_level_help_has_examples():
    for argv in _examples(build_parser().format_help()):
        build_parser().parse_args(argv[1:])


@pytest.mark.parametrize("words", [("fit",), ("reconstruct",), ("simulate",)], ids=" ".join)
def test_backend_choices_are_listed(words):
    text = " ".join(COMMANDS[words].format_help().split())
    for name in available_backends():
        assert name in text


def test_choices_and_positions_are_documented():
    fit = " ".join(COMMANDS[("fit",)].format_help().split())
    assert all(n in fit for n in NEIGHBOURHOODS) and "deg or rad" in fit
    genome = COMMANDS[("genome",)].format_help()
    for i, gene in enumerate(("speed", "fac+", "fac-", "adapt+", "adapt-", "n+", "n-"), 1):
        assert f"{i} {gene}" in genome
    assert ", ".join(map(str, POOL_SIZES[:-1])) + f" or {POOL_SIZES[-1]}" in genome
    convert = COMMANDS[("motion", "convert")].format_help()
    assert "IN " in convert and "OUT " in convert and ".bvh" in convert
    motion = " ".join(COMMANDS[("motion",)].format_help().split())
    assert all(f in motion for f in (".bvh", "DeepMimic", ".csv"))


def test_fit_help_states_the_screening_threshold_in_force():
    # the help is a literal (the CLI does not import the search to start); it must follow the constant
    from snnctl.search.screen import SCREEN_MIN_S

    text = " ".join(COMMANDS[("fit",)].format_help().split())
    assert f"clips of {SCREEN_MIN_S:g} s or more rank the genomes on short windows" in text
