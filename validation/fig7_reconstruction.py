"""Fig. 7 / §4.2: walk and run reconstructed by controllers fitted on them.

The paper: the controllers "recreated the reference joint motions"; the motions were "not identical to the
reference ones" but the character "closely resembled the reference". We measure the per-DOF per-sample ERR
(and how many DOFs reached the search's ε), the mean joint-position error of the whole skeleton (forward
kinematics, as a fraction of the character's height), and draw reference and reconstructed stick figures side
by side at a few instants.

Criteria: mean per-DOF ERR of each clip <= ε (the joint motions), and mean joint-position error <= 5% of the
character's height (the paper's "closely resembled the reference").

Run: ``python validation/fig7_reconstruction.py [--out DIR] [--quick]``
"""

from __future__ import annotations

import numpy as np

import params as P
from _figures import COLORS, forward_kinematics, plot_track, plt, pose_strip
from snnctl.lang import all_genomes
from snnctl.motion import load_bundled
from snnctl.search import evaluate_genomes, make_task, reconstruct

NAME = "fig7_reconstruction"
N_POSES = 4
SHOW_DOF = "RightKnee.z"
#: "closely resembled the reference": joints off by at most this fraction of the character's height.
POSE_TOLERANCE = 0.05


def position_error(ref, rec):
    """Mean distance between reference and reconstructed joint positions, and the character's height."""
    d, height = [], 0.0
    for k in range(ref.n_frames):
        a, b = forward_kinematics(ref, k), forward_kinematics(rec, k)
        d.append(np.mean([np.linalg.norm(a[n] - b[n]) for n in a]))
        ys = np.array([p[1] for p in a.values()])
        height = max(height, float(np.ptp(ys)))
    return float(np.mean(d)), height


def exhaustive_best(motion, dof, chunk=256):
    """Best per-sample ERR over all 1,568 genome words (is ε out of the grammar's reach, or of the search's?)."""
    from dataclasses import replace

    from snnctl.sim import ABSOLUTE_PARAMS

    # the same model as the paper's search the figure's controllers come from: absolute units, its parameters
    task = replace(make_task(motion, dof, params=ABSOLUTE_PARAMS, drive="staircase", lead=0.0), scale=1.0)
    genomes = list(all_genomes())
    errs = np.concatenate([evaluate_genomes(genomes[i:i + chunk], task, seed=P.SEED, params=ABSOLUTE_PARAMS)[0]
                           for i in range(0, len(genomes), chunk)])
    k = int(np.argmin(errs))
    return {"best_err": float(errs[k]), "best_genome": list(genomes[k]), "n_genomes": len(genomes),
            "n_below_eps": int(np.sum(errs <= P.EPS))}


def reconstruct_clip(clip, args):
    motion = load_bundled(clip)
    cs, info = P.controllers(motion, args.out, dofs=P.clip_dofs(clip, args.quick), workers=args.workers)
    rec, rep = reconstruct(cs, motion)
    err = {d: r["snn"] for d, r in rep["dofs"].items()}
    pos_err, height = position_error(motion, rec)
    summary = {"n_dofs": len(err), "mean_err_snn": float(np.mean(list(err.values()))),
               "median_err_snn": float(np.median(list(err.values()))),
               "max_err_snn": float(max(err.values())), "worst_dof": max(err, key=err.get),
               "reached_eps": float(np.mean([e <= P.EPS for e in err.values()])),
               "mean_err_cubic": float(np.mean([r["cubic"] for r in rep["dofs"].values()])),
               "joint_position_error_m": pos_err, "height_m": height,
               "joint_position_error_rel": pos_err / height, "skipped": cs.skipped, "fit": info}
    # For the DOFs the search left above ε: would the whole language (all 1,568 genomes) reach it?
    above = sorted((d for d, e in err.items() if e > P.EPS), key=err.get, reverse=True)
    above = above[:1] if args.quick else above
    ex = {d: dict(exhaustive_best(motion, d), search_err=err[d]) for d in above}
    summary["above_eps"] = {"n": len(above), "exhaustive": ex,
                            "n_reachable": sum(v["best_err"] <= P.EPS for v in ex.values()),
                            "mean_search_err": float(np.mean([v["search_err"] for v in ex.values()])) if ex else None,
                            "mean_exhaustive_err": float(np.mean([v["best_err"] for v in ex.values()])) if ex else None}
    return motion, rec, rep, summary


def main(argv=None):
    args = P.parse_args(__doc__.splitlines()[0], argv)
    results, shown = {}, {}
    for clip in P.TRAIN_CLIPS:
        motion, rec, rep, summary = reconstruct_clip(clip, args)
        results[clip] = {"summary": summary,
                         "dofs": {d: {k: r[k] for k in ("snn", "cubic", "lag_snn", "range_ratio")}
                                  for d, r in rep["dofs"].items()}}
        shown[clip] = (motion, rec, rep)

    fig = plt.figure(figsize=(14, 11))
    gs = fig.add_gridspec(4, N_POSES + 2)
    for row, clip in enumerate(P.TRAIN_CLIPS):
        motion, rec, rep = shown[clip]
        times = np.linspace(0, motion.duration, N_POSES + 1)[:-1] + motion.duration / (2 * N_POSES)
        axes = [fig.add_subplot(gs[row, i]) for i in range(N_POSES)]
        pose_strip(axes, motion, rec, times, center="Root", title=f"A{row + 1} {clip}")
        axes[0].legend(fontsize=6, loc="lower left")
        ax = fig.add_subplot(gs[row, N_POSES:])
        dof = SHOW_DOF if SHOW_DOF in rep["tracks"] else next(iter(rep["tracks"]))
        plot_track(ax, rep["tracks"][dof], ("snn",), label=f"B{row + 1} {clip} {dof} "
                   f"(ERR {rep['dofs'][dof]['snn']:.3f})")
        ax.legend(fontsize=6, ncol=4)
    for row, clip in enumerate(P.TRAIN_CLIPS):
        ax = fig.add_subplot(gs[2 + row, :])
        dofs = list(results[clip]["dofs"])
        x = np.arange(len(dofs))
        ax.bar(x - 0.2, [results[clip]["dofs"][d]["snn"] for d in dofs], 0.4, color=COLORS["snn"], label="SNN")
        ax.bar(x + 0.2, [results[clip]["dofs"][d]["cubic"] for d in dofs], 0.4, color=COLORS["cubic"],
               label="cubic")
        ax.axhline(P.EPS, color="k", ls="--", lw=0.8, label=f"ε = {P.EPS}")
        ax.set_xticks(x, dofs, rotation=70, fontsize=7)
        ax.set_ylabel(f"{clip}: ERR")
        ax.legend(fontsize=7)
    fig.tight_layout()

    holds = {"err_le_eps": all(results[c]["summary"]["mean_err_snn"] <= P.EPS for c in P.TRAIN_CLIPS),
             "poses_close": all(results[c]["summary"]["joint_position_error_rel"] <= POSE_TOLERANCE
                                for c in P.TRAIN_CLIPS)}
    data = {"claim": "§4.2: controllers fitted on walk and run recreate the reference joint motions; the "
                     "character closely resembles the reference",
            "criterion": {"err_le_eps": f"mean per-sample ERR of each clip <= eps = {P.EPS}",
                          "poses_close": f"mean joint-position error <= {POSE_TOLERANCE:.0%} of the height"},
            "clips": results, "holds": {k: bool(v) for k, v in holds.items()}}
    P.save_results(args.out, NAME, fig, data, args)
    print(f"{NAME}: " + "; ".join(
        f"{c}: mean ERR {s['mean_err_snn']:.3f} (cubic {s['mean_err_cubic']:.3f}), {s['reached_eps']:.0%} of "
        f"{s['n_dofs']} DOFs <= eps, worst {s['worst_dof']} {s['max_err_snn']:.3f}, joint positions off by "
        f"{100 * s['joint_position_error_m']:.1f} cm ({100 * s['joint_position_error_rel']:.1f}% of height); "
        f"of {s['above_eps']['n']} DOFs above eps, {s['above_eps']['n_reachable']} reach it with all 1,568 genomes "
        f"(mean ERR {s['above_eps']['mean_search_err'] or 0:.3f} -> {s['above_eps']['mean_exhaustive_err'] or 0:.3f})"
        for c, s in ((c, results[c]["summary"]) for c in P.TRAIN_CLIPS))
        + "; holds: " + ", ".join(f"{k} {v}" for k, v in holds.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
