"""Whole-character fit of the bundled walk: 1 worker, the persistent local pool of 2, and Dask LocalCluster(2).

Measured side by side in one run. Setup — compiling or loading the simulator, starting the pool or the cluster —
is timed separately from the fit itself ("after setup"): the local pool is started and warmed once
(:func:`snnctl.search.character.start_pool`), then reused for every repeat, as a batch of clips reuses it.
Medians are over the warm repeats (the first repeat of each engine, which fills its processes' graph caches, is
left out). Each fit starts from an empty controller file; every run must give the same bytes as the 1-worker fit.

Targets: 2 workers >= 1.6x faster than 1 after setup, and under 2 s wall.

Run: ``python validation/bench_workers.py [--out DIR] [--quick] [--repeats N]``
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

import params as P
from snnctl.motion import load_bundled
from snnctl.search import Execution, SearchSettings, fit_character
from snnctl.search.character import shutdown_pool, start_pool, warm_simulator

NAME = "bench_workers"


def _kernel_cache(_=None):
    """In a worker: how the compiled simulator got there (numba's cache hits and misses) and the process id."""
    from snnctl.sim import kernel

    st = kernel._compiled.stats
    return os.getpid(), sum(st.cache_hits.values()), sum(st.cache_misses.values())
TARGET_RATIO = 1.6
TARGET_WALL_S = 2.0


def _cpu(_=None):
    return os.getpid(), time.process_time()


def _fit(walk, folder, tag, pool=None, **execution):
    """Wall time, bytes written and CPU time of the busiest process (this one, or the busiest pool worker)."""
    out = Path(folder) / f"{tag}.json"
    out.unlink(missing_ok=True)
    c0 = dict(pool.map(_cpu, range(32))) if pool is not None else None
    t0, p0 = time.perf_counter(), time.process_time()
    fit_character(walk, SearchSettings.preset("refine", eps=P.EPS, limit=P.LIMIT), out=out, seed=P.SEED,
                  execution=Execution(progress=False, **execution))
    wall, cpu = time.perf_counter() - t0, time.process_time() - p0
    if pool is not None:
        c1 = dict(pool.map(_cpu, range(32)))
        cpu = max(c1[k] - c0.get(k, 0.0) for k in c1)
    return wall, out.read_bytes(), cpu


def main(argv=None):
    args = P.parse_args(__doc__.splitlines()[0], argv,
                        extra=lambda p: p.add_argument("--repeats", type=int, default=4))
    walk = load_bundled("walk")
    reps = 1 if args.quick else args.repeats
    setup, fits, same = {}, {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        warm_simulator()
        setup["simulator"] = time.perf_counter() - t0
        _fit(walk, tmp, "warm", workers=1)  # graph templates, caches of this process
        runs = [_fit(walk, tmp, "w1", workers=1) for _ in range(reps)]
        fits["1 worker"], ref = [r[0] for r in runs], runs[0][1]
        cpus = {"1 worker": [r[2] for r in runs]}
        same["1 worker"] = all(r[1] == ref for r in runs)

        t0 = time.perf_counter()
        start_pool(2)
        setup["local pool of 2"] = time.perf_counter() - t0
        from snnctl.search.character import _local_pool

        cache = {pid: {"hits": h, "misses": m} for pid, h, m in _local_pool(2).map(_kernel_cache, range(8))}
        print(f"numba cache in the pool's workers: {cache}")
        runs = [_fit(walk, tmp, "w2", pool=_local_pool(2), workers=2) for _ in range(reps)]
        fits["local pool of 2"] = [r[0] for r in runs]
        cpus["local pool of 2"] = [r[2] for r in runs]
        same["local pool of 2"] = all(r[1] == ref for r in runs)
        shutdown_pool()

        try:
            from distributed import Client, LocalCluster

            t0 = time.perf_counter()
            cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
            client = Client(cluster)
            client.run(warm_simulator)
            setup["Dask LocalCluster(2)"] = time.perf_counter() - t0
            _fit(walk, tmp, "warm-dask", client=client)
            runs = [_fit(walk, tmp, "dask", client=client) for _ in range(reps)]
            fits["Dask LocalCluster(2)"] = [r[0] for r in runs]
            same["Dask LocalCluster(2)"] = all(r[1] == ref for r in runs)
            client.close()
            cluster.close()
        except ImportError:  # pragma: no cover - distributed is a declared dependency
            pass

    load = os.getloadavg()[0]
    median = {k: statistics.median(v[1:] if len(v) > 1 else v) for k, v in fits.items()}  # warm repeats
    ratio = median["1 worker"] / median["local pool of 2"]
    cpu = {k: statistics.median(v[1:] if len(v) > 1 else v) for k, v in cpus.items()}
    ratio_cpu = cpu["1 worker"] / cpu["local pool of 2"]
    rows = [f"| {k} | {setup.get(k, setup['simulator']):.2f} | {median[k]:.2f} | "
            f"{median['1 worker'] / median[k]:.2f}x | {same[k]} |" for k in fits]
    table = "\n".join(["| engine | setup (s) | fit after setup (s, median) | speed-up | same bytes |",
                       "|---|---|---|---|---|", *rows])
    print(table)
    print(f"load average {load:.1f} on {os.cpu_count()} CPUs")
    print(f"CPU time of the busiest process: 1 worker {cpu['1 worker']:.2f} s, pool of 2 "
          f"{cpu['local pool of 2']:.2f} s ({ratio_cpu:.2f}x): the wall time on an idle machine")
    print(f"2 workers vs 1: {ratio:.2f}x (target >= {TARGET_RATIO}x); 2 workers {median['local pool of 2']:.2f} s "
          f"(target < {TARGET_WALL_S} s)")
    P.save_results(args.out, NAME, None, {
        "setup_s": setup, "fit_s": fits, "worker_numba_cache": cache, "load_1min": load,
        "median_s": median, "same_bytes": same,
        "ratio_2_vs_1": ratio,
        "busiest_process_cpu_s": cpu, "ratio_2_vs_1_cpu": ratio_cpu,
        "targets": {"ratio": TARGET_RATIO, "wall_s": TARGET_WALL_S},
        "met": {"ratio": ratio >= TARGET_RATIO, "wall": median["local pool of 2"] < TARGET_WALL_S},
        "table": table}, args)


if __name__ == "__main__":
    main()
