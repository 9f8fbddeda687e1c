"""Scaling: what a fit costs against clip length, DOF count, batch size and workers, side by side in one run.

Rows, all measured in this run on this machine (medians where repeated; the machine is shared, so read ratios):

* **clip length** 1–60 s (a long capture: the held-out CMU 01_01 excerpt played forwards and backwards,
  :func:`params.long_clip`), three DOFs, one core: the default search (screening windows on clips of
  12 s or more, :mod:`snnctl.search.screen`), the same search evaluating every candidate on the whole clip
  (``screen=False``; up to 20 s) with the ERR of both choices, the paper's search (Algorithm 2 as printed),
  and the paper's way of running it, one Brian2 run per candidate, **extrapolated** from the time of one run
  times the candidates the paper search evaluated;
* **DOF count** on the bundled CMU 01_01 excerpt (4 s, 120 fps): 5, 10, 20, 40 and all moving DOFs, 2 workers;
* **batch size**: 1, 2 and 4 walker clips fitted one after the other through the same warm pool of 2;
* **workers**: the bundled walk and the bundled CMU excerpt with 1 worker, the local pool of 2 and Dask
  LocalCluster(2), after setup (compiling or loading the simulator and starting the processes, timed apart);
* **the long clip**: a 36-s, 71-moving-DOF capture fitted whole with 2 workers, and the ERR of its screened
  choices against the full evaluation's on a sample of DOFs.

Targets (issue "speed at every scale"): walk 2 workers >= 1.6x faster than 1 and < 2 s; CMU excerpt and the
36-s clip <= 60 s on 2 workers; the screened choices' mean ERR within 2 % of the full evaluation's.

Run: ``python validation/bench_scaling.py [--out DIR] [--quick]``
"""

from __future__ import annotations

import os
import statistics
import time

import numpy as np

import params as P
from _figures import plt
from snnctl.motion import load_bundled
from snnctl.motion.clean import still_dofs
from snnctl.network import genome_graph
from snnctl.search import Execution, SearchSettings, fit_character, fit_dof, make_task
from snnctl.search.character import shutdown_pool, start_pool, warm_simulator
from snnctl.sim import ABSOLUTE_PARAMS, simulate

NAME = "bench_scaling"
DOFS = ("RightUpLeg.z", "LeftArm.z", "RightForeArm.z")
TARGET_RATIO, TARGET_WALL_S, TARGET_LONG_S, TARGET_ERR = 1.6, 2.0, 60.0, 0.02


def timed(fn, *a, **kw):
    t0 = time.perf_counter()
    out = fn(*a, **kw)
    return time.perf_counter() - t0, out


def brian2_run_s(task, params):
    """One Brian2 run of one candidate over the task (the paper's way), after one untimed run."""
    g = genome_graph((1, 0, 1, 1, 0, 15, 15))
    simulate([g], task.target, params=params, backend="brian2", spikes=False)
    return timed(simulate, [g], task.target, params=params, backend="brian2", spikes=False)[0]


def length_rows(lengths, full_up_to, log):
    rows = []
    for L in lengths:
        m = P.long_clip(L)
        for d in DOFS:
            task = make_task(m, d)
            t_s, r_s = timed(fit_dof, task)
            row = {"seconds": L, "dof": d, "default_s": t_s, "default_err": r_s.error, "windows": r_s.windows,
                   "n_evaluated": r_s.n_evaluated}
            if L <= full_up_to:
                t_f, r_f = timed(fit_dof, task, SearchSettings.preset("refine", screen=False))
                row.update(full_s=t_f, full_err=r_f.error, same_choice=(r_f.genome, r_f.gain, r_f.speed, r_f.lead)
                           == (r_s.genome, r_s.gain, r_s.speed, r_s.lead))
            t_p, r_p = timed(fit_dof, task, SearchSettings.preset("paper"))
            row.update(paper_s=t_p, paper_n=r_p.n_evaluated)
            if d == DOFS[0]:
                one = brian2_run_s(task, ABSOLUTE_PARAMS)
                row.update(brian2_one_run_s=one)
            rows.append(row)
            log(f"  {L:5.1f} s {d:15s} default {t_s:6.2f} s ({r_s.windows} windows, ERR {r_s.error:.4f})"
                + (f"  full {row['full_s']:6.2f} s (ERR {row['full_err']:.4f})" if "full_s" in row else "")
                + f"  paper {t_p:5.2f} s")
    # one Brian2 run per candidate: the first DOF's run time times each row's paper-search candidates
    for L in lengths:
        one = next(r["brian2_one_run_s"] for r in rows if r["seconds"] == L and "brian2_one_run_s" in r)
        for r in rows:
            if r["seconds"] == L:
                r["brian2_per_candidate_extrapolated_s"] = one * r["paper_n"]
    return rows


def fit_wall(motion, dofs=None, **execution):
    t, cs = timed(fit_character, motion, dofs=dofs, execution=Execution(progress=False, **execution))
    return t, cs


def main(argv=None):
    args = P.parse_args(__doc__.splitlines()[0], argv)
    quick = args.quick
    log = print
    t0 = time.perf_counter()
    warm_simulator()
    setup = {"simulator_s": time.perf_counter() - t0}

    log("clip length (one core, per DOF):")
    lengths = (1.0, 5.0, 10.0) if quick else (1.0, 2.0, 5.0, 10.0, 20.0, 40.0, 60.0)
    rows_len = length_rows(lengths, 5.0 if quick else 20.0, log)

    walk, cmu = load_bundled("walk"), load_bundled("cmu_01_01")
    cmu_moving = [d for d in cmu.dof_names if d not in still_dofs(cmu)]
    reps = 1 if quick else 3

    log("workers (after setup):")
    workers = {}
    for name, motion in (("walk", walk), ("cmu_01_01", cmu)):
        if quick and name == "cmu_01_01":
            continue
        fit_wall(motion, workers=1)  # fills this process's caches
        w1 = [fit_wall(motion, workers=1)[0] for _ in range(reps)]
        t = time.perf_counter()
        start_pool(2)
        setup[f"pool_of_2_{name}_s"] = time.perf_counter() - t
        fit_wall(motion, workers=2)
        w2 = [fit_wall(motion, workers=2)[0] for _ in range(reps)]
        workers[name] = {"1 worker": w1, "local pool of 2": w2}
        try:
            from distributed import Client, LocalCluster

            t = time.perf_counter()
            cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
            client = Client(cluster)
            client.run(warm_simulator)
            setup[f"dask_{name}_s"] = time.perf_counter() - t
            fit_wall(motion, client=client)
            workers[name]["Dask LocalCluster(2)"] = [fit_wall(motion, client=client)[0] for _ in range(reps)]
            client.close()
            cluster.close()
        except ImportError:  # pragma: no cover - distributed is a declared dependency
            pass
        med = {k: statistics.median(v) for k, v in workers[name].items()}
        log(f"  {name}: " + ", ".join(f"{k} {v:.2f} s" for k, v in med.items())
            + f"; 2 vs 1: {med['1 worker'] / med['local pool of 2']:.2f}x")

    start_pool(2)
    log("DOF count (CMU excerpt, 2 workers):")
    counts = (5, 10) if quick else (5, 10, 20, 40, len(cmu_moving))
    rows_dofs = []
    for n in counts:
        t, _ = fit_wall(cmu, dofs=cmu_moving[:n], workers=2)
        rows_dofs.append({"n_dofs": n, "wall_s": t})
        log(f"  {n:3d} DOFs: {t:6.2f} s")

    log("batch size (walker clips through one warm pool of 2):")
    walkers = [load_bundled(n) for n in ("0walk_forward", "turn_left0", "turn_right0", "turn_left1")]
    rows_batch = []
    for k in ((1, 2) if quick else (1, 2, 4)):
        t = time.perf_counter()
        for m in walkers[:k]:
            fit_character(m, execution=Execution(workers=2, progress=False))
        rows_batch.append({"clips": k, "wall_s": time.perf_counter() - t})
        log(f"  {k} clips: {rows_batch[-1]['wall_s']:6.2f} s")

    long = {}
    if not quick:
        log("the long clip (36 s, 2 workers):")
        m = P.long_clip(36.0)
        moving = [d for d in m.dof_names if d not in still_dofs(m)]
        t, cs = fit_wall(m, workers=2)
        sample = moving[:: max(1, len(moving) // 8)][:8]
        full = {}
        for d in sample:
            full[d] = fit_dof(make_task(m, d), SearchSettings.preset("refine", screen=False)).error
        screened = float(np.mean([cs.entries[d].error for d in sample]))
        whole = float(np.mean(list(full.values())))
        long = {"seconds": 36.0, "n_moving_dofs": len(moving), "wall_s": t, "sample": sample,
                "screened_err": {d: cs.entries[d].error for d in sample}, "full_err": full,
                "mean_screened_err": screened, "mean_full_err": whole, "err_ratio": screened / whole}
        log(f"  {len(moving)} DOFs in {t:.1f} s; sample of {len(sample)}: ERR screened {screened:.4f} vs full "
            f"{whole:.4f} ({screened / whole:.3f}x)")
    shutdown_pool()

    med = {k: {e: statistics.median(v) for e, v in w.items()} for k, w in workers.items()}
    met = {"walk_ratio": med["walk"]["1 worker"] / med["walk"]["local pool of 2"] >= TARGET_RATIO,
           "walk_wall": med["walk"]["local pool of 2"] < TARGET_WALL_S}
    if "cmu_01_01" in med:
        met["cmu_wall"] = med["cmu_01_01"]["local pool of 2"] <= TARGET_LONG_S
    if long:
        met["long_wall"] = long["wall_s"] <= TARGET_LONG_S
        met["long_err"] = long["err_ratio"] <= 1 + TARGET_ERR
    full_rows = [r for r in rows_len if "full_s" in r]
    agree = {"n": len(full_rows), "same_choice": sum(r["same_choice"] for r in full_rows),
             "mean_err_ratio": float(np.mean([r["default_err"] / r["full_err"] for r in full_rows]))}

    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    Ls = sorted({r["seconds"] for r in rows_len})

    def per_len(key):
        return [statistics.median([r[key] for r in rows_len if r["seconds"] == L and key in r] or [np.nan])
                for L in Ls]

    for key, label in (("default_s", "default search (screened from 6 s)"), ("full_s", "full evaluation"),
                       ("paper_s", "paper search"),
                       ("brian2_per_candidate_extrapolated_s", "one Brian2 run per candidate (extrap.)")):
        ax[0].loglog(Ls, per_len(key), "o-", label=label)
    ax[0].set_xlabel("clip length (s)")
    ax[0].set_ylabel("time per DOF, one core (s)")
    ax[0].legend(fontsize=7)
    ax[1].plot([r["n_dofs"] for r in rows_dofs], [r["wall_s"] for r in rows_dofs], "o-")
    ax[1].set_xlabel("DOFs (CMU excerpt, 4 s)")
    ax[1].set_ylabel("wall (s), 2 workers")
    names = list(med)
    engines = list(next(iter(med.values())))
    for i, e in enumerate(engines):
        ax[2].bar(np.arange(len(names)) + 0.25 * i, [med[n].get(e, np.nan) for n in names], 0.25, label=e)
    ax[2].set_xticks(np.arange(len(names)) + 0.25, names)
    ax[2].set_ylabel("wall after setup (s)")
    ax[2].legend(fontsize=7)
    fig.suptitle(f"fit cost at every scale ({os.cpu_count()} CPUs)")
    P.save_results(args.out, NAME, fig, {
        "setup": setup, "lengths": rows_len, "screen_agreement": agree, "workers_s": workers,
        "workers_median_s": med, "dof_count": rows_dofs, "batch": rows_batch, "long_clip": long,
        "targets": {"walk_ratio": TARGET_RATIO, "walk_wall_s": TARGET_WALL_S, "long_wall_s": TARGET_LONG_S,
                    "err_within": TARGET_ERR}, "met": met}, args)
    log(f"screened vs full: same choice on {agree['same_choice']} of {agree['n']} rows, mean ERR ratio "
        f"{agree['mean_err_ratio']:.3f}; met: {met}")


if __name__ == "__main__":
    main()
