"""``snnctl parse``, ``snnctl genome`` and ``snnctl draw``: words as text."""

from __future__ import annotations

from snnctl.cli._common import check_output, print_json, read_text_arg, seed_arg
from snnctl.lang import format_genome, format_word, genome_reason, genome_to_word, parse_genome, parse_word
from snnctl.network import count_by_kind, save_drawing, word_to_graph

__all__ = ["register"]


def register(sub):
    p = sub.add_parser("parse", help="parse a word file; print its canonical form, genome and counts")
    p.add_argument("file", help="word file, or - for standard input")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_parse)

    g = sub.add_parser("genome", help="print the canonical word of a genome, e.g. 1,0,1,1,0,15,15")
    g.add_argument("genome")
    g.add_argument("--line", action="store_true", help="print the word on one line")
    g.set_defaults(func=_genome)

    d = sub.add_parser("draw", help="draw a word's network (the paper's Fig. 2B style)")
    d.add_argument("file", help="word file, or - for standard input")
    d.add_argument("-o", "--output", required=True, help="PNG to write")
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
