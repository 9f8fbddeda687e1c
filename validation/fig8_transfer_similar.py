"""Fig. 8 / §4.3: controllers fitted on walk drive walking variants (turning left and right, walking forward).

The paper (with "sad" and "sneaky" walking, which we do not have): the walk controllers "accurately recreated
the reference joint motions" of the variants "although not explicitly trained on" them. For each variant we
compare the transfer's per-DOF ERR with that of controllers fitted on the variant itself (and with cubic
interpolation through the variant's triggers). Triggers are recomputed on each variant, as in the paper.

Criterion: the transfer's mean ERR is within 25% of the variant's own fit.

Run: ``python validation/fig8_transfer_similar.py [--out DIR] [--quick]``
"""

from __future__ import annotations

import numpy as np
from scipy.stats import spearmanr

import params as P
from _figures import COLORS, plot_track, plt
from snnctl.motion import load_bundled
from snnctl.search import reconstruct

NAME = "fig8_transfer_similar"
TOLERANCE = 1.25
SHOW_DOF = "RightKnee.z"


def main(argv=None):
    args = P.parse_args(__doc__.splitlines()[0], argv)
    walk = load_bundled("walk")
    cs_walk, _ = P.controllers(walk, args.out, dofs=P.clip_dofs("walk", args.quick), workers=args.workers)
    variants, tracks = {}, {}
    for name in P.SIMILAR_VARIANTS:
        motion = load_bundled(name)
        dofs = P.moving_dofs(motion, [d for d in cs_walk.entries if d in motion.dof_names])
        cs_own, info = P.controllers(motion, args.out, dofs=P.clip_dofs(name, args.quick), workers=args.workers)
        dofs = [d for d in dofs if d in cs_own.entries]
        _, rep_t = reconstruct(cs_walk, motion, dofs=dofs)
        _, rep_o = reconstruct(cs_own, motion, dofs=dofs)
        rows = {d: {"transfer": rep_t["dofs"][d]["snn"], "own": rep_o["dofs"][d]["snn"],
                    "cubic": rep_t["dofs"][d]["cubic"], "lag_transfer": rep_t["dofs"][d]["lag_snn"],
                    "range_ratio_transfer": rep_t["dofs"][d]["range_ratio"],
                    "range_variant_over_walk": float(np.ptp(motion.dof(d)) / np.ptp(walk.dof(d)))} for d in dofs}
        # is the transfer worse where the variant's range differs more from walk's?
        worse = np.log([r["transfer"] / r["own"] for r in rows.values()])
        differ = np.abs(np.log([r["range_variant_over_walk"] for r in rows.values()]))
        rho = float(spearmanr(worse, differ)[0]) if len(rows) > 2 else None
        mt = float(np.mean([r["transfer"] for r in rows.values()]))
        mo = float(np.mean([r["own"] for r in rows.values()]))
        mc = float(np.mean([r["cubic"] for r in rows.values()]))
        variants[name] = {"n_dofs": len(dofs), "mean_err_transfer": mt, "mean_err_own": mo, "mean_err_cubic": mc,
                          "ratio_transfer_own": mt / mo,
                          "transfer_beats_cubic": float(np.mean([r["transfer"] < r["cubic"] for r in rows.values()])),
                          "holds": bool(mt <= TOLERANCE * mo), "dofs": rows, "own_fit": info,
                          "spearman_worse_vs_range_difference": rho,
                          "frac_transfer_beats_own": float(np.mean([r["transfer"] < r["own"] for r in rows.values()]))}
        d = SHOW_DOF if SHOW_DOF in dofs else dofs[0]
        tracks[name] = (d, rep_t["tracks"][d], rep_o["tracks"][d]["snn"])

    fig = plt.figure(figsize=(14, 8))
    gs = fig.add_gridspec(2, len(variants))
    for i, (name, (d, tr, own)) in enumerate(tracks.items()):
        ax = fig.add_subplot(gs[0, i])
        plot_track(ax, tr, ("snn",), label=f"B: {name} {d}, walk controllers")
        ax.lines[2].set_color(COLORS["transfer"])
        ax.lines[2].set_label("SNN (walk → variant)")
        ax.plot(tr["t"], own * 180 / np.pi, color=COLORS["snn"], lw=1, ls="--", label="SNN (own fit)")
        ax.legend(fontsize=6)
    ax = fig.add_subplot(gs[1, :])
    names = list(variants)
    x = np.arange(len(names))
    for k, (key, label, c) in enumerate((("mean_err_transfer", "walk controllers (transfer)", COLORS["transfer"]),
                                         ("mean_err_own", "fitted on the variant", COLORS["snn"]),
                                         ("mean_err_cubic", "cubic", COLORS["cubic"]))):
        ax.bar(x + (k - 1) * 0.25, [variants[n][key] for n in names], 0.25, color=c, label=label)
    ax.set_xticks(x, [f"{n} ({variants[n]['n_dofs']} DOFs)" for n in names])
    ax.set_ylabel("mean per-sample ERR")
    ax.legend(fontsize=8)
    fig.suptitle("Fig. 8: transfer of the walk controllers to similar motions")
    fig.tight_layout()

    holds = all(v["holds"] for v in variants.values())
    data = {"claim": "§4.3: walk controllers drive walking variants about as well as controllers fitted on them",
            "criterion": f"mean ERR of the transfer <= {TOLERANCE} x mean ERR of the variant's own fit",
            "variants": variants, "holds": bool(holds)}
    P.save_results(args.out, NAME, fig, data, args)
    print(f"{NAME}: " + "; ".join(
        f"{n}: transfer {v['mean_err_transfer']:.3f} vs own {v['mean_err_own']:.3f} (x{v['ratio_transfer_own']:.2f}), "
        f"cubic {v['mean_err_cubic']:.3f}, rho(worse, range diff) {v['spearman_worse_vs_range_difference'] or 0:+.2f}"
        for n, v in variants.items()) + f"; claim holds: {holds}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
