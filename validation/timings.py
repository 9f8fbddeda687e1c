"""§4.7 timings: training time per DOF and inference time for 1 s of motion, against the paper's way.

Measured in one run on this machine (the project's timing benchmark):

* **training per DOF** — Algorithm 2 on the first 1 s of the bundled walk (ε = 0.08, at most 270 genomes) for
  every moving DOF: the batched reference backend (one batch per generation) on all DOFs, the batched Brian2
  backend on a few DOFs, and the paper's way — one separate Brian2 run per candidate, in sequence
  (``batched=False``) — on a capped number of candidates of a few DOFs, **extrapolated** to the number of genomes
  the full search evaluated for that DOF (labelled as such in the table and the JSON);
* **inference for 1 s of motion** — all DOFs of the character driven in one batch (reference, Brian2), and one
  Brian2 run per DOF in sequence (the paper's way); also the whole ``reconstruct()`` call;
* **fitting every DOF of the bundled walk** (1.27 s) with 1 and 2 worker processes.

Times are wall-clock (``time.perf_counter``), after one untimed warm-up of each backend (graph building,
Brian2's code generation). The paper: 40.12 s ± 32.24 s per joint (1 s of motion, 8-core i5 at 1 GHz, no
parallelization) and 273.26 ms ± 16.62 ms per second of motion.

Targets: one DOF's search < 0.1 s median on one core (reference); inference of all DOFs for 1 s < 50 ms;
>= 100x faster than the sequential Brian2 baseline.

Run: ``python validation/timings.py [--out DIR] [--quick]``
"""

from __future__ import annotations

import time

import numpy as np

import params as P
from _figures import plt
from snnctl.motion import load_bundled
from snnctl.network import genome_graph
from snnctl.search import Execution, SearchSettings, evaluate_genomes, fit_character, fit_dof, make_task
from snnctl.search.evaluate import candidate_batch, candidate_template
from snnctl.sim import DEFAULT_PARAMS, simulate

NAME = "timings"
TARGET_SEARCH_S = 0.1
TARGET_INFER_S = 0.050
TARGET_SPEEDUP = 100.0


def _fmt(v):
    """A time for the table: seconds from 0.1 s, else milliseconds; a dash when not measured."""
    return "—" if v is None else (f"{v:.3f} s" if v >= 0.1 else f"{1e3 * v:.1f} ms")


def stats(xs):
    xs = np.asarray(xs, float)
    q1, med, q3 = np.percentile(xs, [25, 50, 75])
    return {"n": int(xs.size), "median": float(med), "iqr": float(q3 - q1), "q1": float(q1), "q3": float(q3),
            "mean": float(xs.mean()), "std": float(xs.std(ddof=1)) if xs.size > 1 else 0.0,
            "min": float(xs.min()), "max": float(xs.max())}


def timed(fn, *a, **kw):
    t0 = time.perf_counter()
    out = fn(*a, **kw)
    return time.perf_counter() - t0, out


def _import_search(_):
    import snnctl.search  # noqa: F401 - what a fresh worker process pays before its first DOF

    return True


def pool_start(workers):
    """Start ``workers`` spawned processes (as fit_character does) and import snnctl in each."""
    import concurrent.futures as cf
    import multiprocessing

    with cf.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as ex:
        return list(ex.map(_import_search, range(workers)))


def main(argv=None):
    args = P.parse_args(__doc__.splitlines()[0], argv)
    q = args.quick
    walk = load_bundled("walk")
    clip = P.crop(walk, 1.0)
    dofs = P.moving_dofs(clip, P.clip_dofs("walk", q))
    tasks = {d: make_task(clip, d) for d in dofs}
    # the paper's search (Algorithm 2 as printed), and the default search (refinement and continuous genes)
    paper = SearchSettings.preset("paper", eps=P.EPS, limit=P.LIMIT)
    opts = dict(seed=P.SEED)
    print(f"{NAME}: {len(dofs)} DOFs of the first {clip.duration:.2f} s of walk")

    # -- training: batched reference, every DOF ---------------------------------------------------------
    fit_dof(tasks[dofs[0]], paper, **opts)  # warm-up: builds the graphs (cached per process, as in a worker)
    ref_fit = {}
    for d in dofs:
        s, r = timed(fit_dof, tasks[d], paper, **opts)
        ref_fit[d] = {"seconds": s, "n_evaluated": r.n_evaluated, "error": r.error, "stopped": r.stopped,
                      "genome": list(r.genome)}
    train_ref = stats([v["seconds"] for v in ref_fit.values()])
    per_cand_ref = stats([v["seconds"] / v["n_evaluated"] for v in ref_fit.values()])
    fit_dof(tasks[dofs[0]], seed=P.SEED)  # warm-up of the default search's candidates
    default_fit = {}
    for d in dofs:
        s, r = timed(fit_dof, tasks[d], seed=P.SEED)
        default_fit[d] = {"seconds": s, "n_evaluated": r.n_evaluated, "error": r.error,
                          "paper_search_error": ref_fit[d]["error"]}
    train_default = stats([v["seconds"] for v in default_fit.values()])

    # -- training: batched Brian2, a few DOFs -------------------------------------------------------------
    b2_dofs = dofs[: 1 if q else 3]
    evaluate_genomes([(0, 0, 0, 0, 0, 1, 1)], tasks[b2_dofs[0]], backend="brian2")  # warm-up
    b2_fit = {}
    for d in b2_dofs:
        s, r = timed(fit_dof, tasks[d], paper, execution=Execution(backend="brian2", progress=False), **opts)
        b2_fit[d] = {"seconds": s, "n_evaluated": r.n_evaluated, "error": r.error,
                     "same_genome_as_reference": list(r.genome) == ref_fit[d]["genome"]}
    train_b2 = stats([v["seconds"] for v in b2_fit.values()])

    # -- training: the paper's way, one Brian2 run per candidate in sequence (capped, extrapolated) --------
    seq_dofs = dofs[: 1 if q else 2]
    cap = 3 if q else 12
    seq = {}
    for d in seq_dofs:
        s, r = timed(fit_dof, tasks[d], SearchSettings.preset("refine", eps=P.EPS, limit=cap), seed=P.SEED,
                     execution=Execution(backend="brian2", batched=False, progress=False))
        per = s / r.n_evaluated
        seq[d] = {"measured_candidates": r.n_evaluated, "measured_seconds": s, "seconds_per_candidate": per,
                  "full_search_candidates": ref_fit[d]["n_evaluated"],
                  "extrapolated_seconds": per * ref_fit[d]["n_evaluated"]}
    per_cand_seq = float(np.mean([v["seconds_per_candidate"] for v in seq.values()]))
    # extrapolated for every DOF of the reference run: per-candidate time x the genomes its search evaluated
    train_seq = stats([per_cand_seq * v["n_evaluated"] for v in ref_fit.values()])

    # -- inference: 1 s of motion, every DOF of the character -----------------------------------------------
    graphs = [genome_graph(tuple(ref_fit[d]["genome"]), seed=P.SEED) for d in dofs]
    target = np.vstack([tasks[d].target for d in dofs])
    theta0 = np.array([tasks[d].reference[0] for d in dofs])
    reps = 5 if q else 20
    simulate(graphs, target, params=DEFAULT_PARAMS, theta0=theta0)
    inf_ref = stats([timed(simulate, graphs, target, params=DEFAULT_PARAMS, theta0=theta0)[0] for _ in range(reps)])
    simulate(graphs, target, params=DEFAULT_PARAMS, theta0=theta0, backend="brian2")
    inf_b2 = stats([timed(simulate, graphs, target, params=DEFAULT_PARAMS, theta0=theta0, backend="brian2")[0]
                    for _ in range(2 if q else 5)])
    seq_n = min(len(dofs), 2 if q else 6)

    def one_by_one():
        for k in range(seq_n):
            simulate([graphs[k]], target[k:k + 1], params=DEFAULT_PARAMS, theta0=theta0[k:k + 1], backend="brian2")

    per_dof_seq = [timed(one_by_one)[0] / seq_n for _ in range(1 if q else 2)]
    inf_seq = stats([p * len(dofs) for p in per_dof_seq])
    inf_seq_per_dof = stats(per_dof_seq)

    # -- whole character: every DOF of the bundled walk, 1 and 2 workers -----------------------------------
    whole = {}
    for w in (1, 2):
        candidate_template.cache_clear()  # both runs start without this process's warm compiled candidates
        candidate_batch.cache_clear()
        s, cs = timed(fit_character, walk, paper, dofs=P.clip_dofs("walk", q),
                      execution=Execution(workers=w, progress=False), **opts)
        whole[w] = {"seconds": s, "n_dofs": len(cs.entries)}
    whole_speedup = whole[1]["seconds"] / whole[2]["seconds"]
    pool_startup, _ = timed(pool_start, 2)

    speedup_train = train_seq["median"] / train_ref["median"]
    speedup_infer = inf_seq["median"] / inf_ref["median"]
    targets = {
        "search_median_below_0.1s": {"value_s": train_ref["median"], "target_s": TARGET_SEARCH_S,
                                     "reached": train_ref["median"] < TARGET_SEARCH_S},
        "default_search_median_below_0.25s": {"value_s": train_default["median"], "target_s": 0.25,
                                              "reached": train_default["median"] <= 0.25},
        "inference_all_dofs_below_50ms": {"value_s": inf_ref["median"], "target_s": TARGET_INFER_S,
                                          "reached": inf_ref["median"] < TARGET_INFER_S},
        "training_100x_sequential_brian2": {"value": speedup_train, "target": TARGET_SPEEDUP,
                                            "reached": speedup_train >= TARGET_SPEEDUP},
        "inference_100x_sequential_brian2": {"value": speedup_infer, "target": TARGET_SPEEDUP,
                                             "reached": speedup_infer >= TARGET_SPEEDUP},
    }

    rows = [
        ("training / DOF, reference batched", train_ref, len(dofs), ""),
        ("training / DOF, Brian2 batched", train_b2, len(b2_dofs), ""),
        ("training / DOF, Brian2 one run per candidate", train_seq, len(dofs),
         f"extrapolated from {sum(v['measured_candidates'] for v in seq.values())} candidates"),
        ("training / joint, paper", {"median": P.PAPER_TRAIN_S[0], "iqr": None, "std": P.PAPER_TRAIN_S[1]}, None,
         "mean ± std, " + P.PAPER_CPU),
        (f"inference 1 s, all {len(dofs)} DOFs, reference batched", inf_ref, reps, ""),
        (f"inference 1 s, all {len(dofs)} DOFs, Brian2 batched", inf_b2, inf_b2["n"], ""),
        (f"inference 1 s, all {len(dofs)} DOFs, Brian2 one run per DOF", inf_seq, inf_seq["n"],
         f"measured on {seq_n} DOFs, x {len(dofs)}"),
        ("inference 1 s, paper", {"median": P.PAPER_INFER_MS[0] / 1e3, "iqr": None,
                                  "std": P.PAPER_INFER_MS[1] / 1e3}, None, "mean ± std"),
    ]
    base = train_ref["median"]
    lines = [f"{'what':58s} {'median':>10s} {'IQR':>9s} {'std':>9s} {'n':>4s} {'x ref':>9s}  note"]
    for label, st, n, note in rows:
        ref_med = base if label.startswith("training") else inf_ref["median"]
        lines.append(f"{label:58s} {_fmt(st['median']):>10s} {_fmt(st.get('iqr')):>9s} {_fmt(st.get('std')):>9s} "
                     f"{'' if n is None else n:>4} {st['median'] / ref_med:>8.1f}x  {note}")
    lines.append(f"whole walk ({whole[1]['n_dofs']} DOFs, {walk.duration:.2f} s): "
                 f"1 worker {whole[1]['seconds']:.1f} s, "
                 f"2 workers {whole[2]['seconds']:.1f} s (x{whole_speedup:.2f}); starting 2 spawned workers "
                 f"(import snnctl) alone takes {pool_startup:.1f} s")
    lines.append(f"reference search evaluates {per_cand_ref['median'] * 1e3:.2f} ms per candidate (median); "
                 f"one Brian2 run per candidate takes {per_cand_seq * 1e3:.0f} ms")
    for k, v in targets.items():
        val = v.get("value_s", v.get("value"))
        lines.append(f"target {k}: {val:.4g} -> {'REACHED' if v['reached'] else 'not reached'}")
    table = "\n".join(lines)
    print(table)

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    ax = axes[0]
    series = [("reference\nbatched", [v["seconds"] for v in ref_fit.values()]),
              ("Brian2\nbatched", [v["seconds"] for v in b2_fit.values()]),
              ("Brian2 per\ncandidate (extrap.)", [per_cand_seq * v["n_evaluated"] for v in ref_fit.values()])]
    ax.boxplot([s for _, s in series], tick_labels=[n for n, _ in series])
    ax.axhline(P.PAPER_TRAIN_S[0], color="k", ls="--", lw=0.8, label="paper 40.12 s")
    ax.axhline(TARGET_SEARCH_S, color="tab:green", ls=":", lw=0.8, label="target 0.1 s")
    ax.set_yscale("log")
    ax.set_ylabel("training time per DOF, 1 s of motion (s)")
    ax.legend(fontsize=7)
    ax = axes[1]
    names = ["reference\nbatched", "Brian2\nbatched", "Brian2\nper DOF", "paper"]
    vals = [inf_ref["median"], inf_b2["median"], inf_seq["median"], P.PAPER_INFER_MS[0] / 1e3]
    ax.bar(names, np.array(vals) * 1e3, color=["tab:red", "tab:blue", "tab:purple", "grey"])
    ax.axhline(TARGET_INFER_S * 1e3, color="tab:green", ls=":", lw=0.8, label="target 50 ms")
    ax.set_yscale("log")
    ax.set_ylabel(f"inference, 1 s of motion, {len(dofs)} DOFs (ms)")
    ax.legend(fontsize=7)
    fig.suptitle("§4.7 timings on this machine")
    fig.tight_layout()

    data = {"claim": "§4.7: 40.12 s ± 32.24 s training per joint, 273.26 ms ± 16.62 ms inference per 1 s",
            "clip": {"name": clip.name, "duration_s": clip.duration, "n_dofs": len(dofs)},
            "training": {"reference_batched": train_ref, "default_search": train_default,
                         "per_dof_default_search": default_fit, "brian2_batched": train_b2,
                         "brian2_sequential_extrapolated": train_seq, "reference_per_candidate": per_cand_ref,
                         "brian2_sequential_per_candidate_s": per_cand_seq, "per_dof_reference": ref_fit,
                         "per_dof_brian2_batched": b2_fit, "sequential_measured": seq},
            "inference": {"reference_batched": inf_ref, "brian2_batched": inf_b2,
                          "brian2_sequential_all_dofs": inf_seq, "brian2_sequential_per_dof": inf_seq_per_dof,
                          "sequential_measured_dofs": seq_n},
            "whole_walk": {"workers": whole, "speedup_2_vs_1": whole_speedup, "duration_s": walk.duration,
                           "pool_startup_2_workers_s": pool_startup},
            "speedup_vs_sequential_brian2": {"training": speedup_train, "inference": speedup_infer},
            "paper": {"training_s": {"mean": P.PAPER_TRAIN_S[0], "std": P.PAPER_TRAIN_S[1]},
                      "inference_ms": {"mean": P.PAPER_INFER_MS[0], "std": P.PAPER_INFER_MS[1]},
                      "machine": P.PAPER_CPU},
            "targets": targets, "table": table}
    P.save_results(args.out, NAME, fig, data, args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
