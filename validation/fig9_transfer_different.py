"""Fig. 9 / §4.4: transfer to different dynamics — walk controllers drive run, run controllers drive walk.

The paper: walk → run "could not cover the full range" and "consistently lagged behind"; run → (sad) walk
"consistently preceded the recorded ones". We measure, over the DOFs both clips move, the mean lag of the
transferred reconstruction behind the reference (cross-correlation peak, positive = behind) and the covered
range ratio (range of the reconstruction / range of the reference), next to the same numbers for controllers
fitted on the driven clip itself (the SNN's own lag bias, so the shift due to the transfer can be read off).

Criterion: walk → run mean lag > 0 and mean range ratio < 1; run → walk mean lag < 0.

Run: ``python validation/fig9_transfer_different.py [--out DIR] [--quick]``
"""

from __future__ import annotations

import numpy as np

import params as P
from _figures import COLORS, plot_track, plt
from snnctl.motion import load_bundled
from snnctl.search import reconstruct

NAME = "fig9_transfer_different"
PAIRS = (("walk", "run"), ("run", "walk"))
SHOW_DOF = "RightKnee.z"


def main(argv=None):
    args = P.parse_args(__doc__.splitlines()[0], argv)
    motions = {c: load_bundled(c) for c in ("walk", "run")}
    sets = {c: P.controllers(m, args.out, dofs=P.clip_dofs(c, args.quick), workers=args.workers)[0]
            for c, m in motions.items()}
    pairs, shown = {}, {}
    for src, dst in PAIRS:
        motion = motions[dst]
        dofs = P.moving_dofs(motion, [d for d in sets[src].entries if d in sets[dst].entries])
        _, rt = reconstruct(sets[src], motion, dofs=dofs)
        _, ro = reconstruct(sets[dst], motion, dofs=dofs)
        lag_t = np.array([rt["dofs"][d]["lag_snn"] for d in dofs])
        lag_o = np.array([ro["dofs"][d]["lag_snn"] for d in dofs])
        rr_t = np.array([rt["dofs"][d]["range_ratio"] for d in dofs])
        rr_o = np.array([ro["dofs"][d]["range_ratio"] for d in dofs])
        pairs[f"{src}->{dst}"] = {
            "n_dofs": len(dofs), "mean_lag_s": float(lag_t.mean()), "median_lag_s": float(np.median(lag_t)),
            "frac_lagging": float(np.mean(lag_t > 0)), "frac_leading": float(np.mean(lag_t < 0)),
            "mean_range_ratio": float(rr_t.mean()), "frac_range_below_1": float(np.mean(rr_t < 1)),
            "own_mean_lag_s": float(lag_o.mean()), "own_mean_range_ratio": float(rr_o.mean()),
            "lag_shift_s": float((lag_t - lag_o).mean()),
            "mean_err_transfer": float(np.mean([rt["dofs"][d]["snn"] for d in dofs])),
            "mean_err_own": float(np.mean([ro["dofs"][d]["snn"] for d in dofs])),
            "dofs": {d: {"lag_transfer": rt["dofs"][d]["lag_snn"], "lag_own": ro["dofs"][d]["lag_snn"],
                         "range_ratio_transfer": rt["dofs"][d]["range_ratio"],
                         "range_ratio_own": ro["dofs"][d]["range_ratio"], "err_transfer": rt["dofs"][d]["snn"],
                         "err_own": ro["dofs"][d]["snn"]} for d in dofs}}
        d = SHOW_DOF if SHOW_DOF in dofs else dofs[0]
        shown[f"{src}->{dst}"] = (d, rt["tracks"][d], ro["tracks"][d]["snn"])

    wr, rw = pairs["walk->run"], pairs["run->walk"]
    holds = {"walk->run lags": wr["mean_lag_s"] > 0, "walk->run covers less range": wr["mean_range_ratio"] < 1,
             "run->walk leads": rw["mean_lag_s"] < 0}

    fig = plt.figure(figsize=(13, 8))
    gs = fig.add_gridspec(2, 2)
    for i, (key, (d, tr, own)) in enumerate(shown.items()):
        ax = fig.add_subplot(gs[0, i])
        plot_track(ax, tr, ("snn",), label=f"B{i + 1}: {key} {d}")
        ax.lines[2].set_color(COLORS["transfer"])
        ax.lines[2].set_label(f"SNN ({key})")
        ax.plot(tr["t"], own * 180 / np.pi, color=COLORS["snn"], lw=1, ls="--", label="SNN (own fit)")
        ax.legend(fontsize=6)
    for i, (field, own_field, ylabel) in enumerate((("mean_lag_s", "own_mean_lag_s", "mean lag (s, + = behind)"),
                                                    ("mean_range_ratio", "own_mean_range_ratio",
                                                     "covered range ratio"))):
        ax = fig.add_subplot(gs[1, i])
        x = np.arange(len(pairs))
        ax.bar(x - 0.2, [p[field] for p in pairs.values()], 0.4, color=COLORS["transfer"], label="transfer")
        ax.bar(x + 0.2, [p[own_field] for p in pairs.values()], 0.4, color=COLORS["snn"],
               label="fitted on the driven clip")
        ax.axhline(1.0 if "range" in field else 0.0, color="k", lw=0.6)
        ax.set_xticks(x, [f"{k} ({p['n_dofs']} DOFs)" for k, p in pairs.items()])
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=7)
    fig.suptitle("Fig. 9: transfer to different dynamics")
    fig.tight_layout()

    data = {"claim": "§4.4: walk -> run lags and covers less range; run -> walk leads", "pairs": pairs,
            "holds": {k: bool(v) for k, v in holds.items()}}
    P.save_results(args.out, NAME, fig, data, args)
    print(f"{NAME}: walk->run mean lag {1e3 * wr['mean_lag_s']:+.1f} ms (own fit {1e3 * wr['own_mean_lag_s']:+.1f}), "
          f"range ratio {wr['mean_range_ratio']:.2f} (own {wr['own_mean_range_ratio']:.2f}); run->walk mean lag "
          f"{1e3 * rw['mean_lag_s']:+.1f} ms (own {1e3 * rw['own_mean_lag_s']:+.1f}), range ratio "
          f"{rw['mean_range_ratio']:.2f}; holds: " + ", ".join(f"{k} {v}" for k, v in holds.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
