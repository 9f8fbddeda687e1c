"""Fig. 12 / §4.6: real human motion capture — hand and arm DOFs of the CMU clip.

The paper trained controllers on sensor-glove recordings of hand gestures (Jarque-Bou et al. 2020), which we do
not have; we use the hand and arm DOFs (fingers, thumb, wrist, elbow/forearm) of the bundled CMU clip
``cmu_01_01`` (120 fps; triggers from the robust detector). The figure shows recorded vs reconstructed angles of
four representative DOFs — per group, the fitted DOF with the largest range — and the reconstructed arm/hand
pose next to the recorded one at a few instants.

Criterion: mean per-sample ERR of the hand/arm DOFs <= ε (the search's own success threshold).

Run: ``python validation/fig12_mocap_hand.py [--out DIR] [--quick]``
"""

from __future__ import annotations

import numpy as np

import params as P
from _figures import COLORS, draw_stick, forward_kinematics, frame_at, plot_track, plt
from snnctl.motion import load_bundled
from snnctl.search import reconstruct

NAME = "fig12_mocap_hand"
ARM_ROOT = "RightArm"
HAND_ROOT = "RightHand"
N_POSES = 4


def arm_joints(motion, root=ARM_ROOT):
    keep = {root}
    for j in motion.skeleton.joints:
        if j.parent in keep:
            keep.add(j.name)
    return keep


def main(argv=None):
    args = P.parse_args(__doc__.splitlines()[0], argv)
    motion = load_bundled(P.MOCAP_CLIP)
    cs, info = P.controllers(motion, args.out, dofs=P.clip_dofs(P.MOCAP_CLIP, args.quick), workers=args.workers)
    dofs = [d for d in P.HAND_DOFS if d in cs.entries]
    rec, rep = reconstruct(cs, motion, dofs=dofs)
    rows = {d: {k: rep["dofs"][d][k] for k in ("snn", "cubic", "pchip", "linear", "lag_snn", "range_ratio",
                                              "n_triggers")} for d in dofs}
    groups, shown = {}, []
    for g, names in P.HAND_GROUPS.items():
        have = [d for d in names if d in rows]
        if not have:
            continue
        groups[g] = {"dofs": have, "mean_err_snn": float(np.mean([rows[d]["snn"] for d in have])),
                     "mean_err_cubic": float(np.mean([rows[d]["cubic"] for d in have]))}
        shown.append((g, max(have, key=lambda d: np.ptp(motion.dof(d)))))
    mean_snn = float(np.mean([r["snn"] for r in rows.values()]))
    mean_cubic = float(np.mean([r["cubic"] for r in rows.values()]))
    holds = mean_snn <= P.EPS

    fig = plt.figure(figsize=(14, 11))
    gs = fig.add_gridspec(3, max(4, N_POSES), height_ratios=(1.2, 1, 1))
    for i, (g, d) in enumerate(shown):
        ax = fig.add_subplot(gs[0, i])
        plot_track(ax, rep["tracks"][d], ("snn",), label=f"B: {g} — {d} (ERR {rows[d]['snn']:.3f})")
        if i == 0:
            ax.legend(fontsize=6)
    times = np.linspace(0, motion.duration, N_POSES + 1)[:-1] + motion.duration / (2 * N_POSES)
    for row, (root, what) in enumerate(((ARM_ROOT, "right arm"), (HAND_ROOT, "right hand (close-up)")), start=1):
        joints = arm_joints(motion, root)
        ref_pos = np.array([[forward_kinematics(motion, k)[n] - forward_kinematics(motion, k)[root]
                             for n in sorted(joints)] for k in range(0, motion.n_frames, 8)])
        spread = ref_pos.reshape(-1, 3).std(axis=0)
        axes = tuple(sorted(np.argsort(spread)[-2:]))  # the plane in which the chain moves most
        for i, t in enumerate(times):
            ax = fig.add_subplot(gs[row, i])
            k = frame_at(motion, t)
            pr, pc = forward_kinematics(motion, k), forward_kinematics(rec, k)
            draw_stick(ax, motion, {n: v - pr[root] for n, v in pr.items()}, axes=axes, joints=joints, color="k",
                       label="recorded")
            draw_stick(ax, rec, {n: v - pc[root] for n, v in pc.items()}, axes=axes, joints=joints,
                       color=COLORS["snn"], alpha=0.75, label="SNN")
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(f"A: {what}, t = {motion.times[k] - motion.times[0]:.2f} s", fontsize=8)
            if i == 0:
                ax.legend(fontsize=6)
    fig.suptitle(f"Fig. 12 (CMU {P.MOCAP_CLIP}): {len(rows)} hand/arm DOFs, mean ERR SNN {mean_snn:.3f}, "
                 f"cubic {mean_cubic:.3f}")
    fig.tight_layout()

    data = {"claim": "§4.6: controllers capture real human (hand) joint dynamics from motion capture",
            "criterion": f"mean per-sample ERR of the hand/arm DOFs <= eps = {P.EPS}",
            "data_note": "CMU 01_01 hand/arm DOFs instead of the paper's glove data (not available)",
            "n_dofs": len(rows), "mean_err_snn": mean_snn, "mean_err_cubic": mean_cubic,
            "snn_beats_cubic": float(np.mean([r["snn"] < r["cubic"] for r in rows.values()])),
            "reached_eps": float(np.mean([r["snn"] <= P.EPS for r in rows.values()])),
            "groups": groups, "shown": dict(shown), "dofs": rows, "skipped": cs.skipped, "fit": info,
            "holds": bool(holds)}
    P.save_results(args.out, NAME, fig, data, args)
    print(f"{NAME}: {len(rows)} hand/arm DOFs, mean ERR {mean_snn:.3f} (cubic {mean_cubic:.3f}), "
          f"{data['reached_eps']:.0%} <= eps; per group " + ", ".join(f"{g} {v['mean_err_snn']:.3f}"
                                                                     for g, v in groups.items())
          + f"; claim holds: {holds}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
