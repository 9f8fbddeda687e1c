"""Carry probes: where the transferred SNN loses to linear, measured on the calibration pairs of ``carry.py`` only.

Two questions, each on pairs of takes of one skeleton (the calibration pairs of :func:`carry.pairs`: the CMU
01_01 split both ways and the five walkers left out in turn; never the test pairs):

1. **Does a drive carry?** The drive alone (no SNN) through the target take's own trigger points, with the
   ease fitted on the source take(s), per DOF, one pair of tangents or a pair per direction, shrunk toward
   linear by ``alpha`` (each tangent ``1 + alpha (m - 1)``: 1 is the fitted ease, 0 linear), and the
   co-articulated ease (``fit_ease(..., coarticulated=True)``, the default search's). Per pair: the share of
   the target's DOFs on which it beats linear (ERR, per sample, 1-ms grid).
2. **Does the network follow it?** The default search fits the *tracker* of such a drive: its reference is the
   source take's own shrunk directional drive (so the search selects what follows that drive best, not what
   reproduces the take), and the controllers then drive the target take. Reported: the SNN's tracking error
   (ERR of the SNN against its drive alone, lead 0) on the source and on the target, the share of it that is
   ripple (above a 20-ms moving mean), the SNN against its drive alone and against linear, and the same with
   the SNN's samples within ``w`` of a trigger replaced by the drive's (``splice``): how much of the loss sits
   at the keys, where linear and the drive pass exactly through the take.

Run: ``python validation/carry_probes.py [--out DIR] [--alpha A] [--quick]``; writes ``OUT/carry_probes.json``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import carry
import params as P
from snnctl._io import atomic_write_text
from snnctl.motion.drive import drive_signal, fit_ease
from snnctl.motion.metrics import err_mean
from snnctl.motion.triggers import detect_triggers
from snnctl.search import Execution, SearchSettings, fit_character, reconstruct

NAME = "carry_probes"
ALPHAS = (1.0, 0.75, 0.5, 0.25)
SPLICE_S = (0.02, 0.04, 0.08)
DT = 1e-3


def _tracks(motion):
    """Every DOF that moves: ``{dof: (triggers, t, reference)}`` on the 1-ms grid."""
    t = np.arange(0.0, motion.duration, DT)
    out = {}
    for d in motion.dof_names:
        v = motion.dof(d)
        if np.ptp(v) < 1e-3:
            continue
        tr = detect_triggers(motion.times, v)
        if len(tr.times) >= 3:
            out[d] = (tr, t, np.interp(t, motion.times, v))
    return out


def _shrink(ease, alpha):
    return tuple(1.0 + alpha * (m - 1.0) for m in ease)


def drive_table(pairs):
    """Question 1: per pair and pooled, the share of DOFs on which each shrunk drive beats linear."""
    rows, pooled = [], {}
    for pair in pairs:
        sources = [_tracks(carry.load(n)) for n in pair["sources"]]
        target = _tracks(carry.load(pair["target"]))
        wins = {}
        n = 0
        for d, (tr, t, ref) in target.items():
            if not all(d in s for s in sources):
                continue
            n += 1
            linear = err_mean(ref, drive_signal(tr, t, "ease", 0.0, (1.0, 1.0)))
            for directional in (False, True):
                ease = fit_ease([s[d] for s in sources], directional=directional)
                for a in ALPHAS:
                    key = f"{'directional' if directional else 'one pair'}, alpha {a}"
                    won = err_mean(ref, drive_signal(tr, t, "ease", 0.0, _shrink(ease, a))) < linear
                    wins.setdefault(key, []).append(won)
                    pooled.setdefault(key, []).append(won)
            # the co-articulated ease (the default search's): its own pull toward linear instead of alpha
            ease = fit_ease([s[d] for s in sources], coarticulated=True)
            won = err_mean(ref, drive_signal(tr, t, "ease", 0.0, ease)) < linear
            wins.setdefault("coarticulated", []).append(won)
            pooled.setdefault("coarticulated", []).append(won)
        rows.append({"pair": pair["name"], "n_dofs": n,
                     "beats_linear": {k: float(np.mean(v)) for k, v in wins.items()}})
    return {"pairs": rows, "pooled": {k: float(np.mean(v)) for k, v in pooled.items()},
            "n_dofs": len(next(iter(pooled.values())))}


def _synthetic(motion, alpha):
    """``motion`` with every moving DOF replaced by its own shrunk directional drive (lead 0) at the frames."""
    angles = motion.angles.copy()
    for d, (tr, t, ref) in _tracks(motion).items():
        ease = _shrink(fit_ease([(tr, t, ref)], directional=True), alpha)
        angles[:, motion.dof_index(d)] = drive_signal(tr, motion.times, "ease", 0.0, ease)
    return motion.with_angles(angles)


def tracking(source_name, target_name, alpha, workers, dofs=None):
    """Question 2 for one pair (``dofs``: only these, else every DOF that moves)."""
    source = carry.load(source_name)
    t0 = time.perf_counter()
    cs = fit_character(_synthetic(source, alpha), SearchSettings.preset("refine", ease="directional"), dofs=dofs,
                       seed=P.SEED, execution=Execution(workers=workers, progress=False))
    fit_s = time.perf_counter() - t0
    _, rep = reconstruct(cs, carry.load(target_name))
    col = {k: [] for k in ("track", "ripple_share", "snn", "drive", "linear", *(f"splice_{w}" for w in SPLICE_S))}
    for d, tr in rep["tracks"].items():
        e = cs.entries[d]
        ref, t, snn = tr["reference"], tr["t"], tr["snn"]
        drive = drive_signal(tr["triggers"], t, e.drive, 0.0, e.ease)
        dev = snn - drive
        col["track"].append(float(np.mean(np.abs(dev)) / np.ptp(ref)))
        smooth = np.convolve(dev, np.ones(20) / 20, mode="same")
        col["ripple_share"].append(float(np.mean(np.abs(dev - smooth)) / max(np.mean(np.abs(dev)), 1e-12)))
        col["snn"].append(rep["dofs"][d]["snn"])
        col["linear"].append(rep["dofs"][d]["linear"])
        col["drive"].append(err_mean(ref, drive))
        near_key = np.min(np.abs(t[:, None] - np.asarray(tr["triggers"].times)[None, :]), axis=1)
        for w in SPLICE_S:
            col[f"splice_{w}"].append(err_mean(ref, np.where(near_key < w, drive, snn)))
    c = {k: np.array(v) for k, v in col.items()}
    own = np.array([e.error for e in cs.entries.values()])
    out = {"pair": f"{source_name} -> {target_name}", "alpha": alpha, "n_dofs": int(c["snn"].size),
           "fit_seconds": fit_s, "own_tracking_error_mean": float(own.mean()),
           "tracking_error_median": float(np.median(c["track"])), "tracking_error_mean": float(c["track"].mean()),
           "ripple_share_median": float(np.median(c["ripple_share"])),
           "mean": {k: float(c[k].mean()) for k in ("snn", "drive", "linear")},
           "snn_beats": {"drive_alone": float(np.mean(c["snn"] < c["drive"])),
                         "linear": float(np.mean(c["snn"] < c["linear"]))},
           "drive_beats_linear": float(np.mean(c["drive"] < c["linear"])),
           "spliced_beats": {str(w): {"drive_alone": float(np.mean(c[f"splice_{w}"] < c["drive"])),
                                      "linear": float(np.mean(c[f"splice_{w}"] < c["linear"])),
                                      "mean": float(c[f"splice_{w}"].mean())} for w in SPLICE_S}}
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=P.DEFAULT_OUT, help="output folder (default validation/scratch)")
    ap.add_argument("--alpha", type=float, default=0.25, help="the shrink of the tracked drive (question 2)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="one pair of each kind; the tracker on three CMU DOFs")
    args = ap.parse_args(argv)
    pairs = [p for p in carry.pairs(quick=args.quick) if p["set"] == "calibration" and p["kind"] != "excerpts"]
    directions = (("cmu_01_01_train", "cmu_01_01_test"), ("cmu_01_01_test", "cmu_01_01_train"))
    dofs = list(carry.QUICK_DOFS["cmu"]) if args.quick else None
    result = {"protocol": "calibration pairs of carry.py only (CMU 01_01 split both ways, walkers left out in "
                          "turn); the test pairs are never run here", "machine": P.machine_info(),
              "drive": drive_table(pairs),
              "quick": args.quick,
              "tracking": [tracking(a, b, args.alpha, args.workers, dofs)
                           for a, b in directions[:1 if args.quick else 2]]}
    print(f"1. the drive alone beats linear on (pooled over {result['drive']['n_dofs']} DOFs of "
          f"{len(pairs)} calibration pairs):")
    for k, v in result["drive"]["pooled"].items():
        print(f"   {k:28s} {v:.0%}")
    for r in result["tracking"]:
        print(f"2. {r['pair']} (tracker of the alpha {r['alpha']} directional drive, {r['n_dofs']} DOFs): tracking "
              f"error {r['own_tracking_error_mean']:.4f} on its own take, {r['tracking_error_mean']:.4f} on the "
              f"target (ripple {r['ripple_share_median']:.0%}); beats its drive {r['snn_beats']['drive_alone']:.0%}, "
              f"linear {r['snn_beats']['linear']:.0%} (the drive alone: {r['drive_beats_linear']:.0%}); with the "
              "drive's samples near the keys: " + ", ".join(
                  f"±{float(w) * 1000:.0f} ms {s['linear']:.0%}" for w, s in r["spliced_beats"].items()))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / f"{NAME}.json", json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
