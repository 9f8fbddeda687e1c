"""Realism beyond position: SNN vs cubic, PCHIP and linear by velocity profile and smoothness.

The paper's claim is *visually realistic* motion; ERR (Eq. 5) compares positions only. We measure, on every
moving DOF, the realism measures of ``snnctl.motion.realism`` (docs/motion.md, "Realism"): velocity error
``mean|v − v_ref| / mean|v_ref|``, peak-speed timing error within trigger segments, and the distance of each
segment's smoothness (SPARC) from the reference's — for the SNN and for each interpolation through the same
trigger points, on the clips the model was calibrated on (walk, run: the controllers are fitted on them, and
the model constants were tuned on them) and on clips not used for tuning (the walker variants turn_left0,
turn_right0, 0walk_forward and the CMU motion-capture clip cmu_01_01, each fitted on itself). The figure shows
the velocity profiles of typical segments (the DOF of median SNN velocity error, its segment of median length)
for the reference and each method.

Second part: the search's weighted objective ERR + w · velocity error (``snnctl fit --velocity-weight W``),
refitting walk and run with a few weights and measuring position and velocity error of the result (own fit and
walk → walker variants).

Criterion (ours; the paper has no velocity measure): the SNN is "more realistic than interpolation" on held-out
clips if its velocity error is below PCHIP's — the best interpolation by ERR — on at least half of their DOFs,
and likewise for the SPARC distance.

Run: ``python validation/realism.py [--out DIR] [--quick] [--workers 2]``
"""

from __future__ import annotations

import time

import numpy as np

import params as P
from _figures import COLORS, METHODS, plt
from snnctl.motion import load_bundled
from snnctl.motion.realism import PositionVelocityError, segment_bounds, smoothing_for_fps, velocity
from snnctl.search import Execution, SearchSettings, fit_character, reconstruct

NAME = "realism"
CALIBRATION = P.TRAIN_CLIPS
HELD_OUT = (*P.SIMILAR_VARIANTS, P.MOCAP_CLIP)
MEASURES = ("err", "velocity_error", "peak_timing_error", "sparc_error")
LABELS = {"err": "ERR", "velocity_error": "velocity error", "peak_timing_error": "peak-speed timing",
          "sparc_error": "SPARC distance"}
#: (velocity weight, ε): w = 0 at the default ε is the cached fit; a weighted objective never reaches ε = 0.08,
#: so it always spends the whole budget of 270 genomes — w = 0 with ε = 0 spends it too, to tell the effect of
#: the objective from that of the longer search.
WEIGHTS = ((0.0, P.EPS), (0.0, 0.0), (0.1, P.EPS), (0.3, P.EPS), (1.0, P.EPS))
QUICK_WEIGHTS = ((0.0, P.EPS), (0.0, 0.0), (0.3, P.EPS))
FIGURE_CLIPS = ("walk", "turn_left0", "cmu_01_01")


def _value(row, measure, method):
    return row[method] if measure == "err" else row[f"{measure}_{method}"]


def pool(rows):
    """Mean, median and SNN win rate (fraction of DOFs) per measure and method over ``rows``."""
    out = {"n_dofs": len(rows)}
    for measure in MEASURES:
        vals = {m: np.array([_value(r, measure, m) for r in rows], dtype=float) for m in METHODS}
        ok = np.all([np.isfinite(v) for v in vals.values()], axis=0)
        out[measure] = {"n": int(ok.sum()),
                        "mean": {m: float(np.mean(v[ok])) for m, v in vals.items()},
                        "median": {m: float(np.median(v[ok])) for m, v in vals.items()},
                        "snn_beats": {m: float(np.mean(vals["snn"][ok] < v[ok])) for m, v in vals.items()
                                      if m != "snn"}}
    sp = {m: np.array([r[f"sparc_{m}"] for r in rows], dtype=float) for m in (*METHODS, "reference")}
    out["sparc_mean"] = {m: float(np.nanmean(v)) for m, v in sp.items()}
    fr = {m: np.array([r[f"peak_fraction_{m}"] for r in rows], dtype=float) for m in (*METHODS, "reference")}
    out["peak_fraction_mean"] = {m: float(np.nanmean(v)) for m, v in fr.items()}
    return out


def dof_rows(rep):
    """The per-DOF numbers kept in the JSON: each measure of each method (4 digits)."""
    keys = [_key for m in METHODS for _key in (m, *(f"{ms}_{m}" for ms in MEASURES[1:]))] + ["sparc_reference"]
    return {d: {k: round(r[k], 4) if np.isfinite(r[k]) else None for k in keys} for d, r in rep["dofs"].items()}


def typical_segment(rep):
    """The DOF of median SNN velocity error and its trigger segment of median length: (dof, (i0, i1))."""
    dofs = sorted(rep["dofs"], key=lambda d: rep["dofs"][d]["velocity_error_snn"])
    dof = dofs[len(dofs) // 2]
    tr = rep["tracks"][dof]
    bounds = segment_bounds(tr["triggers"].times, len(tr["t"]), float(tr["t"][1] - tr["t"][0]))
    order = np.argsort(bounds[:, 1] - bounds[:, 0])
    return dof, tuple(bounds[order[len(order) // 2]])


def weighted_fits(clip, args, walk_variants):
    """Refit ``clip`` with each velocity weight; ERR and velocity error of the own fit (and walk → variants)."""
    motion = load_bundled(clip)
    dofs = P.clip_dofs(clip, args.quick)
    out = {}
    for w, eps in (QUICK_WEIGHTS if args.quick else WEIGHTS):
        t0 = time.perf_counter()
        if w == 0 and eps == P.EPS:
            cs, _ = P.controllers(motion, args.out, dofs=dofs, workers=args.workers)
        else:
            objective = PositionVelocityError(w, smoothing=smoothing_for_fps(motion.fps)) if w > 0 else None
            cs = fit_character(motion, SearchSettings.preset("paper", eps=eps, limit=P.LIMIT), dofs=dofs, seed=P.SEED,
                               error=objective, execution=Execution(workers=args.workers, progress=False))
        seconds = time.perf_counter() - t0
        _, rep = reconstruct(cs, motion)
        entry = {"velocity_weight": w, "eps": eps, "fit_seconds": seconds, "own": pool(list(rep["dofs"].values()))}
        if clip == "walk":
            rows = []
            for v in walk_variants:
                _, r = reconstruct(cs, load_bundled(v))
                rows += list(r["dofs"].values())
            entry["walk_to_variants"] = pool(rows)
        out[f"w={w:g}" + (f", eps={eps:g}" if eps != P.EPS else "")] = entry
    return out


def main(argv=None):
    args = P.parse_args(__doc__.splitlines()[0], argv)
    per_clip, groups, shown = {}, {"calibration": [], "held_out": []}, {}
    for clip in (*CALIBRATION, *HELD_OUT):
        motion = load_bundled(clip)
        cs, info = P.controllers(motion, args.out, dofs=P.clip_dofs(clip, args.quick), workers=args.workers,
                                 search="refine")
        _, rep = reconstruct(cs, motion)
        rows = list(rep["dofs"].values())
        groups["calibration" if clip in CALIBRATION else "held_out"] += rows
        per_clip[clip] = {"fps": motion.fps, "smoothing_s": rep["smoothing_s"], "summary": pool(rows),
                          "dofs": dof_rows(rep), "fit": info}
        if clip in FIGURE_CLIPS:
            dof, seg = typical_segment(rep)
            shown[clip] = (dof, seg, rep["tracks"][dof], rep["smoothing_s"], rep["dofs"][dof])
    pooled = {g: pool(rows) for g, rows in groups.items()}
    weights = {c: weighted_fits(c, args, P.SIMILAR_VARIANTS) for c in CALIBRATION}

    fig = plt.figure(figsize=(15, 10))
    gs = fig.add_gridspec(3, 6)
    for col, (g, p) in enumerate(pooled.items()):
        ax = fig.add_subplot(gs[0, 3 * col:3 * col + 3])
        x = np.arange(len(MEASURES))
        for k, m in enumerate(METHODS):
            ax.bar(x + (k - 1.5) * 0.2, [p[ms]["median"][m] for ms in MEASURES], 0.2, color=COLORS[m],
                   label="SNN" if m == "snn" else m)
            ax.plot(x + (k - 1.5) * 0.2, [p[ms]["mean"][m] for ms in MEASURES], "k_", ms=9)
        ax.set_xticks(x, [f"{LABELS[ms]}\nSNN better: " + " / ".join(f"{p[ms]['snn_beats'][b]:.0%}"
                                                                      for b in METHODS[1:]) for ms in MEASURES],
                      fontsize=7)
        ax.set_title(f"{g.replace('_', ' ')} ({p['n_dofs']} DOFs): median per method (bar), mean (—); "
                     "SNN better than cubic / pchip / linear", fontsize=8)
        ax.legend(fontsize=7, ncol=4, loc="upper left")
    for col, clip in enumerate(FIGURE_CLIPS):
        if clip not in shown:
            continue
        dof, (a, b), tr, sigma, row = shown[clip]
        ax = fig.add_subplot(gs[1, 2 * col:2 * col + 2])
        dt = float(tr["t"][1] - tr["t"][0])
        pad = (b - a) // 4
        lo, hi = max(a - pad, 0), min(b + pad, len(tr["t"]))
        tt = tr["t"][lo:hi]
        for m in ("reference", *METHODS):
            v = np.degrees(velocity(tr[m], dt, smoothing=sigma))[lo:hi]
            ax.plot(tt, v, color=COLORS[m], lw=2 if m == "reference" else 1.2,
                    label=("SNN" if m == "snn" else m)
                    + ("" if m == "reference" else f" {row[f'velocity_error_{m}']:.2f}"))
        for k in (a, b - 1):
            ax.axvline(tr["t"][k], color="0.6", lw=0.8, ls=":")
        ax.set_title(f"{clip} {dof}: a typical segment (velocity error in legend)", fontsize=8)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("velocity (deg/s)")
        ax.legend(fontsize=6, loc="best")
    for col, clip in enumerate(CALIBRATION):
        ax = fig.add_subplot(gs[2, 3 * col:3 * col + 3])
        runs = weights[clip]
        ws = [k for k, e in runs.items() if e["eps"] == P.EPS]
        ctl = [k for k, e in runs.items() if e["eps"] != P.EPS]
        xs = [runs[k]["velocity_weight"] for k in ws]
        for measure, style in (("err", "o-"), ("velocity_error", "s--")):
            parts = [("own", COLORS["snn"], f"{clip} own fit")]
            if "walk_to_variants" in runs[ws[0]]:
                parts.append(("walk_to_variants", COLORS["transfer"], "walk → variants"))
            for part, color, what in parts:
                ax.plot(xs, [runs[k][part][measure]["mean"]["snn"] for k in ws], style, color=color,
                        label=f"{what}: mean {LABELS[measure]}")
                for k in ctl:
                    ax.plot([0.0], [runs[k][part][measure]["mean"]["snn"]], style[0], mfc="none", color=color, ms=9,
                            label=f"{what}: {LABELS[measure]}, w=0 with ε=0 (whole budget)")
            ax.axhline(runs[ws[0]]["own"][measure]["mean"]["pchip"], color=COLORS["pchip"], ls=style[1:],
                       lw=0.8, label=f"PCHIP {LABELS[measure]} ({clip})")
        ax.set_yscale("log")
        ax.set_xlabel("velocity weight w (objective ERR + w · velocity error)")
        ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()

    h = pooled["held_out"]
    holds = {"velocity_vs_pchip_held_out": h["velocity_error"]["snn_beats"]["pchip"] >= 0.5,
             "smoothness_vs_pchip_held_out": h["sparc_error"]["snn_beats"]["pchip"] >= 0.5}
    data = {"claim": "(ours) the SNN's motion is more realistic than interpolation through the same triggers: "
                     "closer velocity profile and smoothness",
            "criterion": "on held-out clips, SNN velocity error (and SPARC distance) below PCHIP's on >= 50% of DOFs",
            "protocol": {"calibration": list(CALIBRATION), "held_out": list(HELD_OUT),
                         "note": "every clip is reconstructed by controllers fitted on itself; the model constants "
                                 "were tuned on walk and run"},
            "pooled": pooled, "clips": per_clip, "velocity_weight": weights,
            "typical_segments": {c: {"dof": v[0], "segment": list(map(int, v[1]))} for c, v in shown.items()},
            "holds": {k: bool(v) for k, v in holds.items()}}
    P.save_results(args.out, NAME, fig, data, args)

    def line(g):
        p = pooled[g]
        return (f"{g} ({p['n_dofs']} DOFs): " + "; ".join(
            f"{LABELS[ms]} mean SNN {p[ms]['mean']['snn']:.3f} / cubic {p[ms]['mean']['cubic']:.3f} / pchip "
            f"{p[ms]['mean']['pchip']:.3f} / linear {p[ms]['mean']['linear']:.3f}, SNN better on "
            + " / ".join(f"{p[ms]['snn_beats'][b]:.0%}" for b in METHODS[1:]) for ms in MEASURES))
    wtxt = "; ".join(f"{c} {w}: ERR {e['own']['err']['mean']['snn']:.3f}, velocity error "
                     f"{e['own']['velocity_error']['mean']['snn']:.3f}" for c in CALIBRATION
                     for w, e in weights[c].items())
    print(f"{NAME}: {line('calibration')} | {line('held_out')} | weighted objective: {wtxt}; holds: "
          + ", ".join(f"{k} {v}" for k, v in holds.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
