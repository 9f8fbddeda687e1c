"""Benchmark: how fast the studio answers (a retrain of one DOF of a 1-2 s clip in under a second).

Measures, through the real FastAPI app (in-process TestClient, the real search layer, the start-up warm-up):

- the wall time of ``POST /api/dofs/{dof}/retrain`` for every rotation DOF of the bundled walk (1.27 s) and for
  a few DOFs of a 2 s slice of the 120 fps CMU capture; the first retrain after start-up is reported apart,
  with the number of controllers it evaluated against the second's (the warm-up should make them equal);
- how soon a superseded retrain answers 409 after the edit that supersedes it (it stops at its next poll);
- how fast ``GET /api/state`` answers while a retrain runs (retrains run off the event loop);
- how fast oversized words are refused (900 feed-forward paths per bus, a 5000-digit pool size).

Prints medians and spreads and saves JSON (``--out``, default: a scratch folder).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import params as P


def _client(motion):
    from fastapi.testclient import TestClient

    from snnctl.studio.app import create_app

    app = create_app(motion)
    return TestClient(app, base_url="http://127.0.0.1:8765", headers={"X-Snnctl-Token": app.state.token})


def _retrain(client, dof, **body):
    t0 = time.perf_counter()
    r = client.post(f"/api/dofs/{dof}/retrain", json=body)
    dt = time.perf_counter() - t0
    if r.status_code != 200:
        raise SystemExit(f"retrain of {dof} failed: {r.status_code} {r.text}")
    d = r.json()
    return dt, d["stopped"], d["n_evaluated"]


def _measure(motion, dofs):
    with _client(motion) as c:
        first = _retrain(c, dofs[0])
        second = _retrain(c, dofs[0])
        rows = {d: _retrain(c, d) for d in dofs}
    times = [t for t, _, _ in rows.values()]
    return {"first_after_start": {"s": first[0], "stopped": first[1], "n_evaluated": first[2]},
            "second": {"s": second[0], "stopped": second[1], "n_evaluated": second[2]},
            "median_s": statistics.median(times), "max_s": max(times), "min_s": min(times), "n": len(times),
            "per_dof": {d: {"s": t, "stopped": s, "n_evaluated": n} for d, (t, s, n) in rows.items()}}


def _supersede_and_reads(motion, dof, repeats=5):
    """Seconds from a superseding edit to the retrain's 409, and GET /api/state latency during a retrain."""
    stop_s, read_s = [], []
    with _client(motion) as c:
        _retrain(c, dof)  # warm
        for _ in range(repeats):
            det = c.get(f"/api/dofs/{dof}").json()
            out = {}
            th = threading.Thread(target=lambda o=out: o.setdefault(
                "r", c.post(f"/api/dofs/{dof}/retrain", json={"seconds": 30, "eps": 1e-9})))
            th.start()
            time.sleep(0.05)
            t0 = time.perf_counter()
            c.get("/api/state")
            read_s.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            c.put(f"/api/dofs/{dof}/triggers", json={"times": det["trigger_times"]})
            th.join(60)
            stop_s.append(time.perf_counter() - t0)
            if out["r"].status_code != 409:
                raise SystemExit(f"the retrain was not superseded: {out['r'].status_code}")
    return {"superseded_answer_s_median": statistics.median(stop_s), "superseded_answer_s_max": max(stop_s),
            "state_read_during_retrain_s_median": statistics.median(read_s),
            "state_read_during_retrain_s_max": max(read_s), "repeats": repeats}


def _refusals(motion):
    """Seconds to refuse the oversized inputs (a 20 k-character word with 900 ff paths per bus, a 5000-digit
    pool size) and peak RSS growth of the process meanwhile."""
    import resource

    ff = " ".join(["ff eN=>syn"] * 900)
    words = {"900_ff_paths_per_bus": f"net theta_d->theta{{bus +{{{ff} MN[1]}}bus -{{{ff} MN[1]}}}}",
             "pool_5000_digits": "net theta_d -> theta { bus + { ff eN => syn MN[" + "9" * 5000
                                 + "] } bus - { ff eN => syn MN[1] } }"}
    out = {}
    with _client(motion) as c:
        for name, text in words.items():
            rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
            t0 = time.perf_counter()
            r = c.put("/api/dofs/RightKnee.z/word", json={"text": text})
            out[name] = {"s": time.perf_counter() - t0, "status": r.status_code, "chars": len(text),
                         "peak_rss_growth_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0}
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=P.DEFAULT_OUT, help="output folder (default validation/scratch)")
    args = ap.parse_args(argv)
    from snnctl.motion import load_bundled
    from snnctl.search import character_dofs

    walk = load_bundled("walk")
    dofs = [d for d in character_dofs(walk) if not d.startswith("Neck.")]
    cmu = load_bundled("cmu_01_01")
    n = int(2.0 * cmu.fps) + 1
    cmu = replace(cmu, angles=cmu.angles[:n], times=cmu.times[:n], root_positions=cmu.root_positions[:n])
    res = {"walk_1.27s": _measure(walk, dofs),
           "cmu_2s_120fps": _measure(cmu, ["RightLeg.z", "LeftUpLeg.x", "RightArm.z", "RightForeArm.z"]),
           "walk_concurrency": _supersede_and_reads(walk, "RightKnee.z"),
           "refusals": _refusals(walk)}
    print(f"{'clip':<16} {'n':>3} {'median s':>9} {'max s':>7} {'1st s':>6} {'1st/2nd evaluated':>18}  target: < 1 s")
    for k in ("walk_1.27s", "cmu_2s_120fps"):
        r = res[k]
        f, s = r["first_after_start"], r["second"]
        print(f"{k:<16} {r['n']:>3} {r['median_s']:9.3f} {r['max_s']:7.3f} {f['s']:6.3f} "
              f"{f['n_evaluated']:>8}/{s['n_evaluated']:<9}  {'reached' if r['max_s'] < 1 else 'NOT reached'}")
    cc = res["walk_concurrency"]
    print(f"superseded retrain answers 409 in {cc['superseded_answer_s_median']:.3f} s (max "
          f"{cc['superseded_answer_s_max']:.3f}); GET /api/state during a retrain "
          f"{cc['state_read_during_retrain_s_median']:.3f} s "
          f"(max {cc['state_read_during_retrain_s_max']:.3f})")
    for name, r in res["refusals"].items():
        print(f"refused {name} ({r['chars']} chars) with {r['status']} in {r['s']:.3f} s, "
              f"peak RSS +{r['peak_rss_growth_kb'] / 1024:.1f} MB")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    P.save_results(out, "bench_studio", None, res, args)
    print("wrote", out / "bench_studio.json", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
