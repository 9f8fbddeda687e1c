"""``snnctl parse``, ``snnctl genome`` and ``snnctl draw``: words as text."""

from __future__ import annotations

import argparse

from snnctl.cli._common import check_output, command_help, print_json, read_text_arg, seed_arg
from snnctl.lang import POOL_SIZES, format_genome, format_word, genome_reason, genome_to_word, parse_genome, parse_word
from snnctl.network import count_by_kind, save_drawing, word_to_graph

__all__ = ["register"]

_POOLS = ", ".join(map(str, POOL_SIZES[:-1])) + f" or {POOL_SIZES[-1]}"


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``parse``, ``genome`` and ``draw`` commands to ``sub`` (the sub-parsers of ``snnctl``).

    Examples
    --------
    >>> import argparse
    >>> sub = argparse.ArgumentParser(prog="snnctl").add_subparsers(dest="command")
    >>> register(sub)
    >>> sorted(sub.choices)
    ['draw', 'genome', 'parse']
    >>> from snnctl.cli import main
    >>> main(["genome", "0,0,0,0,0,5,5", "--line"])
    net theta_d -> theta { bus + { ff eN => syn MN[5] } bus - { ff eN => syn MN[5] } }
    0
    """
    p = sub.add_parser("parse", help="parse a word file; print its canonical form, genome and counts", **command_help(
        "Parse a controller word (plain text, free layout, # comments; the grammar is grammar/snnctl.lark)\n"
        "and print its canonical text, its genome (or why it has none) and its neuron and synapse counts.\n"
        "A syntax error is reported with the line and column.",
        "snnctl parse examples/words/fig2_b2.snn",
        "snnctl parse examples/words/fig2_b3.snn --json",
        "snnctl genome 0,0,0,0,0,5,5 | snnctl parse -      # a word from standard input"))
    p.add_argument("file", help="word file, or - for standard input")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_parse)

    g = sub.add_parser("genome", help="print the canonical word of a genome, e.g. 1,0,1,1,0,15,15", **command_help(
        "Print the canonical word of a genome (§3.6): seven comma-separated numbers\n"
        "  speed,fac+,fac-,adapt+,adapt-,n+,n-\n"
        "  1 speed    1: speed feedback (dN) on both buses, 0: none\n"
        "  2 fac+     1: facilitation on the + bus's feed-forward synapse\n"
        "  3 fac-     1: facilitation on the - bus's feed-forward synapse\n"
        "  4 adapt+   1: range adaptation (presynaptic inhibition) on the + bus\n"
        "  5 adapt-   1: range adaptation on the - bus\n"
        f"  6 n+       motor-neuron pool size of the + bus: {_POOLS}\n"
        f"  7 n-       motor-neuron pool size of the - bus: {_POOLS}",
        "snnctl genome 0,0,0,0,0,1,1            # Fig. 2 B1, the shortest word",
        "snnctl genome 1,0,1,1,0,15,15          # Fig. 2 B2",
        "snnctl genome 1,1,1,1,1,50,50 --line   # Fig. 2 B3 on one line"))
    g.add_argument("genome", metavar="GENOME", help="seven comma-separated genes speed,fac+,fac-,adapt+,adapt-,n+,n-")
    g.add_argument("--line", action="store_true", help="print the word on one line")
    g.set_defaults(func=_genome)

    d = sub.add_parser("draw", help="draw a word's network (the paper's Fig. 2B style)", **command_help(
        "Compile a word to its network (neurons and synapses, Fig. 2B) and draw it as a PNG: the + bus above,\n"
        "the - bus below, a legend of neuron kinds and synapse types.",
        "snnctl draw examples/words/fig2_b3.snn -o net.png",
        "snnctl genome 1,0,1,1,0,15,15 | snnctl draw - -o b2.png"))
    d.add_argument("file", help="word file, or - for standard input")
    d.add_argument("-o", "--output", required=True, help="image to write (.png, .svg or .pdf)")
    d.add_argument("--seed", type=seed_arg, default=0, help="seed of the motor weights (default 0)")
    d.set_defaults(func=_draw)


def _word_from(path):
    text, source = read_text_arg(path)
    return parse_word(text, source=source)


def _parse(args):
    word = _word_from(args.file)
    G = word_to_graph(word)
    counts = count_by_kind(G)
    reason = genome_reason(word)
    genome = G.graph["genome"]
    if args.json:
        print_json({"word": format_word(word), "word_line": format_word(word, layout="line"),
                    "genome": genome, "genome_reason": reason, **counts,
                    "n_neurons": sum(counts["neurons"].values()), "n_synapses": sum(counts["synapses"].values())})
        return 0
    print(format_word(word), end="")
    print(f"genome:   {format_genome(genome)}" if genome else f"genome:   none ({reason})")
    print("neurons:  " + ", ".join(f"{k} {v}" for k, v in counts["neurons"].items())
          + f"  (total {sum(counts['neurons'].values())})")
    print("synapses: " + ", ".join(f"{k} {v}" for k, v in counts["synapses"].items())
          + f"  (total {sum(counts['synapses'].values())})")
    return 0


def _genome(args):
    word = genome_to_word(parse_genome(args.genome))
    print(format_word(word, layout="line" if args.line else "block"), end="\n" if args.line else "")
    return 0


def _draw(args):
    check_output(args.output, inputs=[] if args.file == "-" else [args.file])
    word = _word_from(args.file)
    save_drawing(word_to_graph(word, seed=args.seed), args.output)
    print(f"wrote {args.output}")
    return 0
