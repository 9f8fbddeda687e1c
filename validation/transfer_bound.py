"""Transfer: what a less specialised fit or more fitting data would change (the transfer ratio's bound).

``generalisation.py`` measures transfer to similar unseen motion with the default fit: the SNN costs ×1.3–1.8
its target's own fit, against a criterion of ×1.25. This script asks two questions of the same rows and says
what the answers are:

1. **Would a gene shared across DOFs transfer better, or a freer one?** (the issue's "genes shared across
   DOFs or across clips"). The eased drive's tangents are the one gene of the drive that is fitted per DOF.
   Each row is fitted four ways (:func:`snnctl.search.fit_character`'s ``ease``): each DOF's own pair (the
   default), a pair per direction for each DOF (``"directional"``: more freedom), one pair shared by the whole
   character (``"shared"``, fitted on the clips the controllers are fitted on; the target's own fit shares one
   fitted on the target), and one fixed pair for everything, the one shared by the calibration clips (walk,
   run, jump, kick, punch; never the rows' clips). For each: the own fit, the transfer, their ratio and how
   often each beats PCHIP.
2. **Is it for lack of fitting data?** CMU 01_01: controllers fitted on 4 s (the bundled excerpt, frames
   360–839) and on 8 s (``validation/data/cmu_01_01_train.bvh``, frames 480–1439) of the same trial drive the
   held-out 8 s (frames 1440–2399).

Rows: leave-one-out in the walker family (0walk_forward and turn_right0 held out; the other four fitted at
once) and the CMU excerpts.

Run: ``python validation/transfer_bound.py [--out DIR] [--quick]``
"""

from __future__ import annotations

import numpy as np

import params as P
from _figures import plt
from generalisation import DATA, WALKERS, dofs_of, load, transfer_row
from snnctl.errors import MotionError
from snnctl.motion import load_bundled, load_motion
from snnctl.search import Execution, SearchSettings, character_dofs, fit_character, make_task, shared_ease

NAME = "transfer_bound"
CALIBRATION = ("walk", "run", "jump", "kick", "punch")
HELD_WALKERS = ("0walk_forward", "turn_right0")
POLICIES = ("own", "directional", "shared", "calibration")


def calibration_ease():
    """The one ease the calibration clips share (every moving DOF of every clip, each in units of its range)."""
    tasks = []
    for name in CALIBRATION:
        m = load_bundled(name)
        for d in character_dofs(m):
            try:
                tasks.append(make_task(m, d))
            except MotionError:  # a DOF that does not move
                pass
    return shared_ease(tasks)


def main(argv=None):
    args = P.parse_args(__doc__.splitlines()[0], argv)
    fixed = calibration_ease()
    print(f"  the calibration clips' shared ease: ({fixed[0]:.3f}, {fixed[1]:.3f})", flush=True)
    rows = [([w for w in WALKERS if w != h], h) for h in (HELD_WALKERS[:1] if args.quick else HELD_WALKERS)]
    rows.append((["cmu_01_01"], "cmu_01_01_test"))

    def fit(motions, policy, dofs):
        ease = fixed if policy == "calibration" else policy
        return fit_character(motions if len(motions) > 1 else motions[0], SearchSettings.preset("refine", ease=ease),
                             dofs=dofs, seed=P.SEED, execution=Execution(workers=args.workers, progress=False))

    sharing = {}
    for sources, held in rows:
        src = [load(s) for s in sources]
        target = load(held)
        dofs = dofs_of(target, args.quick)
        sharing[held] = {"fitted_on": "+".join(sources)}
        for policy in POLICIES:
            r, _ = transfer_row(fit(src, policy, dofs), fit([target], policy, dofs), target)
            sharing[held][policy] = r
            print(f"  {held:15s} ease {policy:11s}: own {r['mean_own']:.4f} (beats PCHIP {r['own_beats_pchip']:.0%}),"
                  f" transferred {r['mean_transfer']:.4f} (x{r['ratio']:.2f}, beats PCHIP "
                  f"{r['transfer_beats_pchip']:.0%})", flush=True)

    target = load("cmu_01_01_test")
    dofs = dofs_of(target, args.quick)
    own = fit([target], "own", dofs)
    length = {}
    for label, motion in (("4 s (bundled, frames 360-839)", load("cmu_01_01")),
                          ("8 s (frames 480-1439)", load_motion(DATA / "cmu_01_01_train.bvh",
                                                                name="cmu_01_01_train"))):
        length[label], _ = transfer_row(fit([motion], "own", dofs), own, target)
        r = length[label]
        print(f"  cmu_01_01_test fitted on {label}: own {r['mean_own']:.4f}, transferred {r['mean_transfer']:.4f} "
              f"(x{r['ratio']:.2f}, beats PCHIP {r['transfer_beats_pchip']:.0%})", flush=True)

    fig, axes = plt.subplots(1, 2, figsize=(13, 4.5), gridspec_kw={"width_ratios": [3, 1]})
    ax = axes[0]
    names = list(sharing)
    x = np.arange(len(names))
    step = 0.8 / len(POLICIES)  # each row's bars fill 80 % of its slot: own fit (pale) and transferred per choice
    for i, policy in enumerate(POLICIES):
        at = x + (i - (len(POLICIES) - 1) / 2) * step
        ax.bar(at - step / 4, [sharing[n][policy]["mean_own"] for n in names], step / 2,
               color=f"C{i}", alpha=0.5, label=f"ease {policy}: own fit")
        ax.bar(at + step / 4, [sharing[n][policy]["mean_transfer"] for n in names], step / 2,
               color=f"C{i}", label=f"ease {policy}: transferred")
    ax.set_xticks(x, names, fontsize=8)
    ax.set_ylabel("mean per-sample ERR")
    ax.set_title("each DOF's ease, a pair per direction, one per character, the calibration clips' (pale: own fit)",
                 fontsize=9)
    ax.set_ylim(0, 1.3 * max(sharing[n][p]["mean_transfer"] for n in names for p in POLICIES))
    ax.legend(fontsize=7, ncol=4, loc="upper left")
    ax = axes[1]
    labels = list(length)
    ax.bar(np.arange(len(labels)), [length[k]["mean_transfer"] for k in labels], 0.5, label="transferred")
    own_err = length[labels[0]]["mean_own"]
    ax.axhline(own_err, color="k", lw=0.8, ls="--", label="target's own fit")
    ax.axhline(1.25 * own_err, color="0.5", lw=0.8, ls=":", label="1.25 × own fit (the criterion)")
    ax.set_xticks(np.arange(len(labels)), [k.split(" (")[0] for k in labels])
    ax.set_xlabel("CMU 01_01 fitted on")
    ax.set_title("more fitting data", fontsize=9)
    ax.legend(fontsize=7, loc="lower center")
    fig.tight_layout()

    data = {"claim": "what sharing the drive's gene across DOFs, or fitting on more data, does to transfer",
            "calibration_clips": list(CALIBRATION), "calibration_ease": list(fixed),
            "ease_sharing": sharing, "fitting_length": length}
    P.save_results(args.out, NAME, fig, data, args)
    print(f"{NAME}: transfer ratio with each DOF's own ease / a pair per direction / one per character / the "
          "calibration clips': "
          + "; ".join(f"{k} " + " / ".join(f"x{v[p]['ratio']:.2f}" for p in POLICIES) for k, v in sharing.items())
          + "; CMU fitted on 4 s / 8 s: " + " / ".join(f"x{v['ratio']:.2f}" for v in length.values()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
