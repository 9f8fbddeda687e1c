"""Library: the shipped controller library driving motion it was never fitted on, from its keys alone.

The library (:mod:`snnctl.search.library`) holds one controller per kind of joint, fitted on the bundled clips
(the DeepMimic humanoid and CMU 01_01). Here it drives, through each DOF's own trigger points and with nothing
fitted (``snnctl reconstruct --library CLIP``):

* **a new skeleton**: the Boxing take of assimp's test models (``boxing_toes_a.bvh``, ``boxing_toes_b.bvh``), a
  rig of other joint names, axes and proportions, in no clip the library saw: the issue's criterion;
* **new motion of the skeletons it knows**: CMU 01_03 (two 10-s excerpts, another trial of the same subject)
  and the six held-out DeepMimic clips of ``validation/data`` (dance, crawl, getting up, spin kick,
  cartwheel).

Per clip and pooled per group: the share of DOFs on which the SNN beats linear, PCHIP, the auto-clamped Bezier
and its drive alone through the same keys, mean ERRs, and the drive alone against linear (what the library's
eased, co-articulated interpolant gives without the network). None of these clips chose anything in the
library: its kind table and its fit were fixed before this script first ran.

Run: ``python validation/library.py [--out DIR] [--quick]`` (``--quick``: one clip per group).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

import params as P
from _figures import plt
from snnctl.motion import load_motion
from snnctl.search import reconstruct
from snnctl.search.library import library_controllers, load_library

NAME = "library"
DATA = Path(__file__).resolve().parent / "data"
GROUPS = {
    "new skeleton (Boxing)": ("boxing_toes_a.bvh", "boxing_toes_b.bvh"),
    "new take, CMU skeleton (01_03)": ("cmu_01_03_a.bvh", "cmu_01_03_b.bvh"),
    "new motion, DeepMimic skeleton": ("humanoid3d_dance_a.txt", "humanoid3d_dance_b.txt", "humanoid3d_crawl.txt",
                                       "humanoid3d_getup_facedown.txt", "humanoid3d_spinkick.txt",
                                       "humanoid3d_cartwheel.txt"),
}
COMPARED = ("linear", "pchip", "bezier", "drive_alone")
LABELS = {"linear": "linear", "pchip": "PCHIP", "bezier": "auto-clamped Bezier", "drive_alone": "its drive alone"}
#: What the library's in-betweens of a new skeleton are asked to reach (the issue's criterion).
TARGET_NEW_SKELETON_LINEAR = 0.55


def clip_rows(path, lib):
    """Per DOF of one clip: the SNN's and every compared method's ERR."""
    motion = load_motion(path, name=Path(path).stem)
    _, rep = reconstruct(library_controllers(motion, lib), motion)
    return [{"dof": d, "snn": r["snn"], **{m: r[m] for m in COMPARED}} for d, r in rep["dofs"].items()]


def stats(rows):
    snn = np.array([r["snn"] for r in rows])
    col = {m: np.array([r[m] for r in rows]) for m in COMPARED}
    return {"n_dofs": len(rows), "snn_beats": {m: float(np.mean(snn < col[m])) for m in COMPARED},
            "drive_beats_linear": float(np.mean(col["drive_alone"] < col["linear"])),
            "mean": {"snn": float(snn.mean()), **{m: float(col[m].mean()) for m in COMPARED}},
            "median": {"snn": float(np.median(snn)), **{m: float(np.median(col[m])) for m in COMPARED}}}


def figure(groups):
    fig, ax = plt.subplots(figsize=(9, 3.8))
    names = list(groups)
    x = np.arange(len(COMPARED) + 1)
    for i, g in enumerate(names):
        s = groups[g]["stats"]
        vals = [s["snn_beats"][m] for m in COMPARED] + [s["drive_beats_linear"]]
        ax.bar(x + (i - 1) * 0.27, vals, 0.27, label=f"{g} ({s['n_dofs']} DOFs)")
    ax.axhline(TARGET_NEW_SKELETON_LINEAR, color="k", lw=0.8, ls="--")
    ax.set_xticks(x, [f"SNN beats\n{LABELS[m]}" for m in COMPARED] + ["its drive alone\nbeats linear"])
    ax.set_ylim(0, 1)
    ax.set_ylabel("share of DOFs")
    ax.legend(fontsize=8)
    ax.set_title("The shipped controller library on motion it was never fitted on (keys alone, nothing fitted)",
                 fontsize=10)
    return fig


def main(argv=None):
    args = P.parse_args(__doc__.splitlines()[0], argv)
    lib = load_library()
    t0 = time.perf_counter()
    groups = {}
    for g, files in GROUPS.items():
        per_clip = {}
        for f in files[:1] if args.quick else files:
            per_clip[Path(f).stem] = clip_rows(DATA / f, lib)
            s = stats(per_clip[Path(f).stem])
            print(f"  {g}: {Path(f).stem}: {s['n_dofs']} DOFs, SNN beats " + ", ".join(
                f"{LABELS[m]} {s['snn_beats'][m]:.0%}" for m in COMPARED)
                + f"; its drive alone beats linear {s['drive_beats_linear']:.0%}", flush=True)
        pooled = [r for rows in per_clip.values() for r in rows]
        groups[g] = {"clips": {c: stats(rows) for c, rows in per_clip.items()}, "stats": stats(pooled),
                     "rows": per_clip}
    new = groups["new skeleton (Boxing)"]["stats"]
    data = {"claim": "the shipped controller library's in-betweens of a new skeleton, from its keys alone, beat linear "
                     f"on >= {TARGET_NEW_SKELETON_LINEAR:.0%} of DOFs",
            "protocol": "none of these clips chose anything in the library (its kind table and fit were fixed "
                        "before this script first ran); the library is fitted on the bundled clips only",
            "library": {"trained_on": list(lib.trained_on), "kinds": sorted(lib.kinds)},
            "groups": {g: {k: v for k, v in d.items() if k != "rows"} for g, d in groups.items()},
            "rows": {g: d["rows"] for g, d in groups.items()},
            "holds": bool(new["snn_beats"]["linear"] >= TARGET_NEW_SKELETON_LINEAR),
            "drive_alone_holds": bool(new["drive_beats_linear"] >= TARGET_NEW_SKELETON_LINEAR),
            "seconds": time.perf_counter() - t0, "machine": P.machine_info()}
    P.save_results(args.out, NAME, figure(groups), data, args)
    print(f"{NAME}: new skeleton ({new['n_dofs']} DOFs): SNN beats linear {new['snn_beats']['linear']:.0%} (target "
          f"{TARGET_NEW_SKELETON_LINEAR:.0%}), its drive alone beats linear {new['drive_beats_linear']:.0%}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
