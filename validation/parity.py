"""Parity of the two simulators on >= 200 seeded random words x inputs.

Every case (a word, a seed for W, an input) is run by the reference and by
Brian2 (``numpy`` and optionally ``cython`` targets), all cases in one Brian2
Network. Identical = same spike steps for every neuron and θ within 1e-9.
Prints a summary, writes ``parity.json`` into ``--out`` and exits 0 only if
every case agrees.

    python validation/parity.py [--words 200] [--steps 600] [--targets numpy,cython]
        [--out DIR (default validation/scratch)]
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import numpy as np

import params as P


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--words", type=int, default=200, help="random words (each with 8 inputs); default 200")
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--seed", type=int, default=2023)
    ap.add_argument("--targets", default="numpy", help="comma-separated Brian2 targets: numpy,cython")
    ap.add_argument("--out", default=P.DEFAULT_OUT, help="output folder (default validation/scratch)")
    args = ap.parse_args(argv)

    from snnctl.lang import PAPER_GENOMES, genome_to_word, sample_words
    from snnctl.network import word_to_graph
    from snnctl.sim.parity_cases import compare, make_inputs

    words = list(sample_words(args.words, seed=args.seed)) + [genome_to_word(list(g)) for g in PAPER_GENOMES.values()]
    graphs, inputs, labels = [], [], []
    for i, w in enumerate(words):
        xs = make_inputs(args.steps, seed=args.seed + i)
        for j, x in enumerate(xs):
            graphs.append(word_to_graph(w, seed=args.seed + 100 * i + j))
            inputs.append(x)
            labels.append({"word": i, "input": j})
    td = np.array(inputs)
    report = {"cases": len(graphs), "steps": args.steps, "seed": args.seed, "python": platform.python_version(),
              "targets": {}}
    ok = True
    for target in args.targets.split(","):
        backend = "brian2" if target == "numpy" else f"brian2-{target}"
        t = time.perf_counter()
        r = compare(graphs, td, backend=backend)
        r["wall_s"] = time.perf_counter() - t
        r["failed_cases"] = [labels[k] for k in r.pop("failed")]
        report["targets"][target] = r
        ok &= r["identical"] == r["cases"]
        print(f"brian2[{target}] vs reference: {r['cases']} cases ({len(words)} words x {len(xs)} inputs, "
              f"{args.steps} steps), {r['identical']} identical, largest |Δθ| = {r['max_theta_diff']:.3g} rad, "
              f"{r['n_spikes']} spikes, {r['wall_s']:.1f} s")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    P.save_results(out, "parity", None, report, args)
    print(f"{'ALL AGREE' if ok else 'MISMATCH'}; wrote {out / 'parity.json'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
