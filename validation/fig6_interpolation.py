"""Fig. 6 / §4.1: SNN reconstruction against cubic (and PCHIP, linear) interpolation through the same triggers.

The paper: cubic interpolation "lagged behind the original movement"; the best controller of the grammar
"performed better than the cubic interpolation ... avoiding the lag". We measure, on every DOF of the
DeepMimic walk and run clips and of the CMU clip, the per-sample mean ERR of each method, the fraction of
DOFs on which the SNN beats each baseline, and each method's lag behind the reference (peak of the
cross-correlation; positive = behind).

Run: ``python validation/fig6_interpolation.py [--out DIR] [--quick]``
"""

from __future__ import annotations

import numpy as np
from scipy.stats import spearmanr

import params as P
from _figures import COLORS, METHODS, plot_track, plt
from snnctl.motion import load_bundled
from snnctl.search import reconstruct

NAME = "fig6_interpolation"
SHOW_DOF = ("walk", "RightKnee.z")


def speed_spread(triggers):
    """Coefficient of variation of the segment speeds |Δθ|/Δt between triggers (time-weighted)."""
    t, v = np.asarray(triggers.times), np.asarray(triggers.values)
    sp, w = np.abs(np.diff(v)) / np.diff(t), np.diff(t)
    mean = np.average(sp, weights=w)
    return float(np.sqrt(np.average((sp - mean) ** 2, weights=w)) / mean) if mean > 0 else 0.0


def summarize(rows):
    out = {"n_dofs": len(rows)}
    snn = np.array([r["snn"] for r in rows])
    for m in METHODS:
        e = np.array([r[m] for r in rows])
        lag = np.array([r[f"lag_{m}"] for r in rows])
        out[f"mean_err_{m}"] = float(e.mean())
        out[f"median_err_{m}"] = float(np.median(e))
        out[f"mean_lag_{m}_s"] = float(lag.mean())
        out[f"mean_abs_lag_{m}_s"] = float(np.abs(lag).mean())
        out[f"frac_{m}_behind"] = float(np.mean(lag > 0))
        out[f"frac_{m}_ahead"] = float(np.mean(lag < 0))
        if m != "snn":
            out[f"snn_beats_{m}"] = float(np.mean(snn < e))
    return out


def main(argv=None):
    args = P.parse_args(__doc__.splitlines()[0], argv)
    per_clip, all_rows, fits, show = {}, [], {}, None
    for clip in P.INTERPOLATION_CLIPS:
        motion = load_bundled(clip)
        cs, info = P.controllers(motion, args.out, dofs=P.clip_dofs(clip, args.quick), workers=args.workers)
        _, rep = reconstruct(cs, motion)
        rows = [dict(r, clip=clip, dof=d, speed_cv=speed_spread(rep["tracks"][d]["triggers"]))
                for d, r in rep["dofs"].items()]
        per_clip[clip] = {"summary": summarize(rows), "dofs": rep["dofs"], "skipped": cs.skipped,
                          "duration_s": motion.duration}
        fits[clip] = info
        all_rows += rows
        if clip == SHOW_DOF[0]:
            show = rep["tracks"].get(SHOW_DOF[1]) or next(iter(rep["tracks"].values()))
    total = summarize(all_rows)
    # A first look at why: is the SNN worse than linear interpolation where segment speeds vary more (one
    # controller, one speed)? Spearman's rho over all DOFs.
    total["spearman_speed_cv_vs_snn_minus_linear"] = float(spearmanr(
        [r["speed_cv"] for r in all_rows], [r["snn"] - r["linear"] for r in all_rows])[0])
    total["spearman_n_triggers_per_s_vs_snn"] = float(spearmanr(
        [r["n_triggers"] / per_clip[r["clip"]]["duration_s"] for r in all_rows], [r["snn"] for r in all_rows])[0])
    holds_err = total["mean_err_snn"] < total["mean_err_cubic"] and total["snn_beats_cubic"] > 0.5
    holds_lag = total["mean_lag_cubic_s"] > 0 and total["mean_abs_lag_snn_s"] < total["mean_abs_lag_cubic_s"]

    fig = plt.figure(figsize=(13, 7.5))
    ax = fig.add_subplot(2, 1, 1)
    plot_track(ax, show, METHODS, label=f"Fig. 6: {SHOW_DOF[0]} {SHOW_DOF[1]} — SNN vs interpolation "
                                        "through the same triggers")
    ax.legend(fontsize=7, ncol=7, loc="upper right")
    clips = list(per_clip) + ["all"]
    width = 0.2
    for k, (key, ylabel) in enumerate((("mean_err_{}", "mean per-sample ERR"),
                                       ("mean_lag_{}_s", "mean lag (s, + = behind)"))):
        ax = fig.add_subplot(2, 2, 3 + k)
        for i, m in enumerate(METHODS):
            vals = [(per_clip[c]["summary"] if c != "all" else total)[key.format(m)] for c in clips]
            ax.bar(np.arange(len(clips)) + (i - 1.5) * width, vals, width, color=COLORS[m],
                   label="SNN" if m == "snn" else m)
        counts = [(per_clip[c]["summary"] if c != "all" else total)["n_dofs"] for c in clips]
        ax.set_xticks(np.arange(len(clips)), [f"{c}\n({n} DOFs)" for c, n in zip(clips, counts)], fontsize=8)
        ax.set_ylabel(ylabel)
        ax.axhline(0, color="k", lw=0.5)
        ax.legend(fontsize=7)
    fig.suptitle(f"SNN beats cubic on {total['snn_beats_cubic']:.0%} of {total['n_dofs']} DOFs, "
                 f"PCHIP on {total['snn_beats_pchip']:.0%}, linear on {total['snn_beats_linear']:.0%}")
    fig.tight_layout()

    data = {"claim": "§4.1: SNN reconstructs better than cubic interpolation through the same keyframes and "
                     "avoids cubic's lag",
            "all": total, "per_clip": per_clip, "fits": fits, "shown_dof": list(SHOW_DOF),
            "holds": {"err_vs_cubic": bool(holds_err), "lag": bool(holds_lag)}}
    P.save_results(args.out, NAME, fig, data, args)
    print(f"{NAME}: {total['n_dofs']} DOFs; mean ERR snn {total['mean_err_snn']:.3f}, cubic "
          f"{total['mean_err_cubic']:.3f}, pchip {total['mean_err_pchip']:.3f}, linear "
          f"{total['mean_err_linear']:.3f}; SNN beats cubic on {total['snn_beats_cubic']:.0%}, pchip on "
          f"{total['snn_beats_pchip']:.0%}, linear on {total['snn_beats_linear']:.0%}; mean lag (ms) "
          + ", ".join(f"{m} {1e3 * total[f'mean_lag_{m}_s']:+.1f}" for m in METHODS)
          + f"; claim holds: ERR {holds_err}, lag {holds_lag}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
