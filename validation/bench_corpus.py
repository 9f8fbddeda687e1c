"""The corpus fit: the controller library over every bundled clip, on 1 worker, the local pool of 2 and Dask.

The batch job that outgrows a laptop (:func:`snnctl.search.library.build_library`: one family fit per kind of
joint, 13 families of 2 to 66 DOFs). Measured side by side in one run, each from an empty output file:

* **1 worker**, in this process;
* the persistent **local pool of 2** worker processes;
* **Dask LocalCluster(2)** (2 worker processes, one thread each);
* a **Dask scheduler and 2 workers started as separate processes** (``dask scheduler``, ``dask worker``), as
  on a cluster, the fit sent to the scheduler's address.

Setup (compiling the simulator, starting the pool or the cluster) is timed apart from the fit. Each engine fits
twice: from fresh processes (what ``make library`` costs; the per-process caches of compiled candidate networks
are empty) and again with those caches filled. Every run must write the same bytes as the first. Target: 2
workers >= 1.6x one worker.

The model for N workers: the families are independent tasks, sent largest first; the serial part is reading
the clips and making the tasks in the caller (about a second), and each family's fit is serial in its worker,
so the wall time is at least the largest family's fit (the 66-DOF families: about 1/6 of the 1-worker time).
What travels to a worker is one family's tasks (its members' reference, triggers and drive samples on the 1-ms
grid: about 25 kB per DOF-second) and back one controller; no clip file is read on a worker.

Run: ``python validation/bench_corpus.py [--out DIR] [--quick]`` (``--quick``: three clips, a short search).
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import params as P
from snnctl.motion import load_bundled
from snnctl.search import Execution, SearchSettings
from snnctl.search.character import shutdown_pool, start_pool, warm_simulator
from snnctl.search.library import TRAINING, build_library

NAME = "bench_corpus"
TARGET_RATIO = 1.6
ROOT = Path(__file__).resolve().parent.parent


def _fit(motions, settings, out, **execution):
    out.unlink(missing_ok=True)
    t0 = time.perf_counter()
    lib = build_library(motions, settings, seed=P.SEED, out=out, execution=Execution(progress=False, **execution))
    return time.perf_counter() - t0, out.read_bytes(), lib


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _separate_processes(motions, settings, out):
    """A scheduler and two workers as processes of their own, the fit sent to the scheduler's address: setup
    time, then the cold and the warm fit's (wall, bytes)."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    procs = [subprocess.Popen([*dask, "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        t0 = time.perf_counter()
        deadline = time.time() + 60
        while True:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                if time.time() > deadline:
                    raise
                time.sleep(0.2)
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers",
                                       "2", "--nthreads", "1", "--no-dashboard"], env=env,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client

        with Client(address) as client:
            client.wait_for_workers(2, timeout=120)
            client.run(warm_simulator)
            setup = time.perf_counter() - t0
        cold = _fit(motions, settings, out, scheduler=address)[:2]
        warm = _fit(motions, settings, out, scheduler=address)[:2]
        return setup, cold, warm
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()


def main(argv=None):
    args = P.parse_args(__doc__.splitlines()[0], argv)
    names = ("walk", "turn_left0", "cmu_01_01") if args.quick else TRAINING
    motions = [load_bundled(n) for n in names]
    settings = SearchSettings.preset("refine", limit=20) if args.quick else SearchSettings.preset("refine")
    setup, cold, warm, same = {}, {}, {}, {}
    pool, one = "local pool of 2", "1 worker"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        t0 = time.perf_counter()
        warm_simulator()
        setup[one] = time.perf_counter() - t0
        t0 = time.perf_counter()
        start_pool(2)  # forked before this process has fitted anything: its workers start as cold as it does
        setup[pool] = time.perf_counter() - t0
        (cold[pool], ref), (cold[one], data) = (_fit(motions, settings, tmp / f"{k}.json", workers=w)[:2]
                                                for k, w in (("pool", 2), ("one", 1)))
        same[one] = data == ref
        lib = build_library(motions, settings, seed=P.SEED)
        n_members = {k: len(v) for k, v in lib.members.items()}
        for k, w in ((one, 1), (pool, 2)):  # again, each process's caches filled by its first fit
            warm[k], data = _fit(motions, settings, tmp / "again.json", workers=w)[:2]
            same[k] = same.get(k, True) and data == ref
        shutdown_pool()

        from distributed import Client, LocalCluster

        key = "Dask LocalCluster(2)"
        t0 = time.perf_counter()
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
                Client(cluster) as client:
            client.run(warm_simulator)
            setup[key] = time.perf_counter() - t0
            (cold[key], a), (warm[key], b) = (_fit(motions, settings, tmp / "dask.json", client=client)[:2]
                                              for _ in range(2))
        same[key] = a == ref and b == ref

        key = "Dask scheduler + 2 workers, separate processes"
        setup[key], (cold[key], a), (warm[key], b) = _separate_processes(motions, settings, tmp / "separate.json")
        same[key] = a == ref and b == ref

    load = os.getloadavg()[0]
    ratio_cold = {k: cold[one] / v for k, v in cold.items()}
    ratio_warm = {k: warm[one] / v for k, v in warm.items()}
    rows = [f"| {k} | {setup[k]:.1f} | {cold[k]:.1f} | {ratio_cold[k]:.2f}x | {warm[k]:.1f} | {ratio_warm[k]:.2f}x | "
            f"{same[k]} |" for k in (one, pool, "Dask LocalCluster(2)", "Dask scheduler + 2 workers, separate "
                                                                        "processes")]
    table = "\n".join(["| engine | setup (s) | corpus fit, fresh processes (s) | speed-up | again, warm caches (s) | "
                       "speed-up | same bytes |", "|---|---|---|---|---|---|---|", *rows])
    print(table)
    print(f"{len(motions)} clips, {sum(n_members.values())} family members in {len(n_members)} families; load "
          f"average {load:.1f} on {os.cpu_count()} CPUs")
    print(f"2 workers vs 1, fresh: local pool {ratio_cold[pool]:.2f}x, Dask {ratio_cold['Dask LocalCluster(2)']:.2f}x; "
          f"warm: {ratio_warm[pool]:.2f}x, {ratio_warm['Dask LocalCluster(2)']:.2f}x (target >= {TARGET_RATIO}x)")
    P.save_results(args.out, NAME, None, {
        "clips": list(names), "families": n_members, "setup_s": setup, "fit_cold_s": cold, "fit_warm_s": warm,
        "ratio_cold_vs_1": ratio_cold, "ratio_warm_vs_1": ratio_warm, "same_bytes": same, "load_1min": load,
        "machine": P.machine_info(), "targets": {"ratio": TARGET_RATIO},
        "met": {"ratio_pool": ratio_cold[pool] >= TARGET_RATIO,
                "ratio_dask": ratio_cold["Dask LocalCluster(2)"] >= TARGET_RATIO, "same_bytes": all(same.values())},
        "table": table}, args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
