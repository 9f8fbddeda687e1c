"""Benchmark: how fast the studio answers a retrain (issue #7: under a second for one DOF of a 1-2 s clip).

Measures, through the real FastAPI app (in-process TestClient, the real search layer), the wall time of
``POST /api/dofs/{dof}/retrain`` for every rotation DOF of the bundled walk (1.27 s) and for a few DOFs of a 2 s
slice of the 120 fps CMU capture, after one warm-up retrain (the first call pays numba's compile/cache load,
reported separately). Prints medians and spreads and saves JSON (``--out``, default ``validation/out/``).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from dataclasses import replace
from pathlib import Path


def _retrain(client, dof):
    t0 = time.perf_counter()
    r = client.post(f"/api/dofs/{dof}/retrain", json={})
    dt = time.perf_counter() - t0
    if r.status_code != 200:
        raise SystemExit(f"retrain of {dof} failed: {r.status_code} {r.text}")
    return dt, client.get(f"/api/dofs/{dof}").json()["stopped"]


def _measure(motion, dofs):
    from fastapi.testclient import TestClient

    from snnctl.studio.app import create_app

    with TestClient(create_app(motion)) as c:
        cold, _ = _retrain(c, dofs[0])
        rows = {d: _retrain(c, d) for d in dofs}
    times = [t for t, _ in rows.values()]
    return {"cold_first_s": cold, "median_s": statistics.median(times), "max_s": max(times),
            "min_s": min(times), "n": len(times), "per_dof": {d: {"s": t, "stopped": s} for d, (t, s) in rows.items()}}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="validation/out")
    args = ap.parse_args(argv)
    from snnctl.motion import load_bundled
    from snnctl.search import character_dofs

    walk = load_bundled("walk")
    dofs = [d for d in character_dofs(walk) if not d.startswith("Neck.")]
    cmu = load_bundled("cmu_01_01")
    n = int(2.0 * cmu.fps) + 1
    cmu = replace(cmu, angles=cmu.angles[:n], times=cmu.times[:n], root_positions=cmu.root_positions[:n])
    res = {"machine": {"platform": platform.platform(), "python": platform.python_version()},
           "walk_1.27s": _measure(walk, dofs),
           "cmu_2s_120fps": _measure(cmu, ["RightLeg.z", "LeftUpLeg.x", "RightArm.z", "RightForeArm.z"])}
    print(f"{'clip':<16} {'n':>3} {'median s':>9} {'max s':>7} {'cold first s':>13}  target: < 1 s")
    for k in ("walk_1.27s", "cmu_2s_120fps"):
        r = res[k]
        print(f"{k:<16} {r['n']:>3} {r['median_s']:9.3f} {r['max_s']:7.3f} {r['cold_first_s']:13.3f}  "
              f"{'reached' if r['max_s'] < 1 else 'NOT reached'}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_studio.json").write_text(json.dumps(res, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
