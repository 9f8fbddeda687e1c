"""Throughput of the simulators: controller-seconds simulated per wall-second.

Batches of 1, 16, 180 and 1,000 random genome controllers on a 1-s random-walk
input (1,000 steps of 1 ms), plus "one controller" run alone; medians of
repeats. Compile (graph → arrays / Network build) and run times are reported
separately and together. Ratios are against the reference at batch 1, measured
in the same run: the compiled reference loop (default), the NumPy loop (`reference-numpy`, its specification)
and Brian2 (numpy target); the last two run batches up to ``--brian2-max``.

    python validation/bench_simulators.py [--out DIR (default validation/scratch)] [--repeats 5] [--brian2-max 1000]
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import numpy as np

import params as P


def _cpu():
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=P.DEFAULT_OUT, help="output folder (default validation/scratch)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--brian2-max", type=int, default=1000)
    ap.add_argument("--batches", default="1,16,180,1000")
    args = ap.parse_args(argv)

    import brian2

    from snnctl.lang import all_genomes
    from snnctl.network import genome_graph
    from snnctl.sim import brian2_backend, reference

    rng = np.random.default_rng(0)
    genomes = list(all_genomes())
    n_steps = 1000
    rows = []

    def bench(backend, B):
        idx = rng.choice(len(genomes), B, replace=B > len(genomes))
        graphs = [genome_graph(list(genomes[i]), seed=int(i)) for i in idx]
        td = np.cumsum(rng.normal(0, 0.02, (B, n_steps)), axis=1)
        comp, run = [], []
        reps = args.repeats if backend.startswith("reference") else max(1, min(3, args.repeats))
        for _ in range(reps):
            if backend.startswith("reference"):
                # "reference": the compiled loop (the default engine); "reference-numpy": the NumPy loop
                engine = "numpy" if backend == "reference-numpy" else "auto"
                t0 = time.perf_counter()
                net = reference.compile_batch(graphs)
                t1 = time.perf_counter()
                reference.simulate(net, td, spikes=True, engine=engine)
                t2 = time.perf_counter()
            else:
                brian2.start_scope()
                t0 = time.perf_counter()
                network, objs = brian2_backend.build_network(graphs, td, target="numpy")
                t1 = time.perf_counter()
                brian2_backend.run_network(network, objs)
                t2 = time.perf_counter()
            comp.append(t1 - t0)
            run.append(t2 - t1)
        c, r = float(np.median(comp)), float(np.median(run))
        return {"backend": backend, "batch": B, "compile_s": c, "run_s": r, "total_s": c + r,
                "ctrl_s_per_wall_s": B * n_steps * 1e-3 / (c + r), "run_only_ctrl_s_per_wall_s": B * n_steps * 1e-3 / r,
                "repeats": reps}

    batches = [int(b) for b in args.batches.split(",")]
    for backend in ("reference", "reference-numpy", "brian2"):
        for B in batches:
            if backend != "reference" and B > args.brian2_max:
                rows.append({"backend": backend, "batch": B, "skipped": f"batch > --brian2-max {args.brian2_max}"})
                continue
            rows.append(bench(backend, B))
            print(rows[-1], flush=True)
    base = next(r for r in rows if r["backend"] == "reference" and r["batch"] == 1)["ctrl_s_per_wall_s"]
    print(f"\n{'backend':15} {'batch':>6} {'compile s':>10} {'run s':>8} {'ctrl-s/wall-s':>14} {'ratio':>8}")
    for r in rows:
        if "skipped" in r:
            print(f"{r['backend']:15} {r['batch']:>6} {'skipped: ' + r['skipped']}")
            continue
        r["ratio_vs_reference_batch1"] = r["ctrl_s_per_wall_s"] / base
        print(f"{r['backend']:15} {r['batch']:>6} {r['compile_s']:>10.4f} {r['run_s']:>8.4f} "
              f"{r['ctrl_s_per_wall_s']:>14.1f} {r['ratio_vs_reference_batch1']:>8.2f}")
    gen = next((r for r in rows if r["backend"] == "reference" and r["batch"] == 180), None)
    if gen:
        print(f"\ngeneration of 180 controllers x 1 s (reference): run {gen['run_s']:.3f} s, "
              f"compile {gen['compile_s']:.3f} s, total {gen['total_s']:.3f} s (target < 0.1 s)")
    # cost against duration: a generation (180 controllers) on 0.5, 1, 2 and 4 s of input, reference backend
    graphs = [genome_graph(list(genomes[i]), seed=int(i)) for i in rng.choice(len(genomes), 180, replace=False)]
    net = reference.compile_batch(graphs)
    durations = []
    for seconds in (0.5, 1.0, 2.0, 4.0):
        steps = int(round(seconds / 1e-3))
        td = np.cumsum(rng.normal(0, 0.02, (180, steps)), axis=1)
        ts = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            reference.simulate(net, td, spikes=True)
            ts.append(time.perf_counter() - t0)
        durations.append({"seconds": seconds, "run_s": float(np.median(ts)),
                          "run_s_per_simulated_s": float(np.median(ts)) / seconds})
    print("\nreference, 180 controllers, cost against duration (linear if the last column is flat):")
    for d in durations:
        print(f"  {d['seconds']:4.1f} s of input: run {d['run_s']:.3f} s, {d['run_s_per_simulated_s']:.3f} s per s")
    info = {"platform": platform.platform(), "python": platform.python_version(), "cpu": _cpu(),
            "numpy": np.__version__, "brian2": brian2.__version__, "n_steps": n_steps, "dt_s": 1e-3}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    P.save_results(out, "bench_simulators", None, {"run": info, "rows": rows, "durations": durations}, args)
    print(f"machine: {info}\nwrote {out / 'bench_simulators.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
