"""Reading time of large BVH hierarchies and of the bundled clips, in every format snnctl writes.

Flat hierarchies of 1,000 / 10,000 / 40,000 joints (one channel each, one frame) check that reading is linear in
the hierarchy's size; the bundled CMU clip is read as BVH and glTF. Medians of repeats; printed and saved as JSON.

    python validation/bench_motion_io.py [--out DIR (default validation/scratch)] [--repeats 3]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import params as P


def _flat(n):
    body = "".join(f"JOINT J{k}\n{{\nOFFSET 0 1 0\nCHANNELS 1 Zrotation\nEnd Site\n{{\nOFFSET 0 1 0\n}}\n}}\n"
                   for k in range(n))
    return ("HIERARCHY\nROOT R\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n" + body + "}\nMOTION\nFrames: 1\n"
            "Frame Time: 0.1\n" + " ".join(["0"] * (n + 1)) + "\n")


def _median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main(argv=None):
    from snnctl.motion import load_bundled, load_motion, parse_bvh, save_motion

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=P.DEFAULT_OUT, help="output folder (default validation/scratch)")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    result = {"flat_hierarchy_s": {}, "cmu_01_01_s": {}}
    for n in (1_000, 10_000, 40_000):
        text = _flat(n)
        result["flat_hierarchy_s"][n] = _median_time(lambda: parse_bvh(text), args.repeats)
        print(f"flat hierarchy of {n:>6} joints: {result['flat_hierarchy_s'][n]:.3f} s")
    cmu = load_bundled("cmu_01_01")
    with tempfile.TemporaryDirectory() as d:
        for ext in (".bvh", ".glb", ".gltf"):
            path = Path(d) / f"cmu{ext}"
            save_motion(cmu, path)
            result["cmu_01_01_s"][ext] = _median_time(lambda: load_motion(path), args.repeats)
            print(f"cmu_01_01 ({cmu.n_frames} frames, {cmu.n_dofs} DOFs) as {ext}: {result['cmu_01_01_s'][ext]:.3f} s")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    P.save_results(out, "bench_motion_io", None, result, args)
    print(f"wrote {out / 'bench_motion_io.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
