"""Generalisation: the default search on motion it was never calibrated on, against every in-betweener.

The model's parameters and the search's settings were chosen on the calibration clips only (the bundled walk,
run, jump, kick and punch; ``docs/model.md``, "Calibration protocol"). This script fits every DOF of

* the calibration clips (for reference), and
* the held-out clips of ``validation/data/`` (six DeepMimic clips and 8 s of CMU 01_01 disjoint from the
  bundled excerpt), never used to choose anything,

with the default search, reconstructs each clip with its own controllers and compares the SNN with natural
cubic, PCHIP and linear interpolation through the same trigger points (per-sample ERR, win rates, means and
medians, lag). Then transfer to similar unseen motion:

* leave-one-out in the walker family: fit one controller set on four of the five bundled walker clips at once
  (``fit_character([...])``), drive the fifth, and compare with the fifth's own fit;
* CMU: controllers fitted on the bundled 4-s excerpt of 01_01 drive the held-out 8-s excerpt (the same subject
  and trial — no second trial is available here).

Every own-fit row also carries the SNN's own drive alone: the eased interpolant through the same triggers with
the ease fitted on the clip (lead 0), so the pooled rows say how often the SNN beats the signal it follows
(``snn_beats_ease``). Each transfer row carries two yardsticks that are not an SNN: that drive alone (the ease
fitted on the same clips as the controllers), and the **learned segment shape**, the
least-squares mean shape ``h(τ)`` of one DOF's motion between consecutive triggers in normalised segment time
(``θ(t) = θ_k + (θ_{k+1} - θ_k) h((t - t_k) / (t_{k+1} - t_k))``, :data:`SHAPE_BINS` bins), fitted on the same
clips as the controllers and applied to the same target triggers. It is the simplest in-betweener that learns
from the fitted clips, so its own-fit/transfer ratio says how much of the transfer criterion any per-DOF,
trigger-driven method can meet on these clips.

Run: ``python validation/generalisation.py [--out DIR] [--quick]``
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import params as P
from _figures import plt
from snnctl.motion import load_bundled, load_motion
from snnctl.search import Execution, fit_character, make_task, reconstruct

NAME = "generalisation"
DATA = Path(__file__).resolve().parent / "data"
CALIBRATION = ("walk", "run", "jump", "kick", "punch")
HELD_OUT = ("dance_a", "dance_b", "crawl", "getup_facedown", "spinkick", "cartwheel", "cmu_01_01_test")
WALKERS = ("0walk_forward", "turn_left0", "turn_left1", "turn_right0", "turn_right1")
METHODS = ("snn", "cubic", "pchip", "linear")
QUICK_DOFS = ("RightKnee.z", "RightHip.z", "LeftShoulder.z", "RightElbow.z", "Chest.z")
QUICK_CMU = ("RightFingerBase.z", "RightHand.x", "RightForeArm.z", "LeftUpLeg.z", "Spine.z")
#: What the default search is asked to reach on held-out clips (the criteria are ours, see the README).
TARGETS = {"pchip": 0.60, "linear": 0.50, "cubic": 0.85}
LAG_TOLERANCE_S = 0.005
TRANSFER_RATIO = 1.25
TRANSFER_BEATS_PCHIP = 0.50


def load(name: str):
    if name in CALIBRATION or name in WALKERS or name == "cmu_01_01":
        return load_bundled(name)
    path = DATA / (f"{name}.bvh" if name.startswith("cmu") else f"humanoid3d_{name}.txt")
    return load_motion(path, name=name)


def dofs_of(motion, quick):
    if not quick:
        return None
    pool = QUICK_CMU if motion.name.startswith("cmu") else QUICK_DOFS
    return [d for d in pool if d in motion.dof_names][:3]


def pooled(rows):
    out = {"n_dofs": len(rows)}
    snn = np.array([r["snn"] for r in rows])
    if all("ease" in r for r in rows):  # the SNN's own drive alone (see the module docstring)
        ease = np.array([r["ease"] for r in rows])
        out["mean_ease"], out["median_ease"] = float(ease.mean()), float(np.median(ease))
        out["snn_beats_ease"] = float(np.mean(snn < ease))
    for m in METHODS:
        e = np.array([r[m] for r in rows])
        out[f"mean_{m}"], out[f"median_{m}"] = float(e.mean()), float(np.median(e))
        lags = np.array([r[f"lag_{m}"] for r in rows])
        out[f"mean_lag_{m}_s"] = float(lags.mean())
        out[f"median_lag_{m}_s"] = float(np.median(lags))
        # DOFs whose cross-correlation peak sits at the edge of the ±0.3 s search: a lag that is not defined
        out[f"n_lag_at_bound_{m}"] = int(np.sum(np.abs(lags) >= 0.3 - 1e-9))
        out[f"mean_abs_lag_{m}_s"] = float(np.abs(lags).mean())
        # the same of the velocities: when the movements happen, whatever the offsets and slow trends
        vl = np.array([r[f"velocity_lag_{m}"] for r in rows])
        out[f"mean_velocity_lag_{m}_s"] = float(vl.mean())
        out[f"median_velocity_lag_{m}_s"] = float(np.median(vl))
        out[f"n_velocity_lag_at_bound_{m}"] = int(np.sum(np.abs(vl) >= 0.3 - 1e-9))
        if m != "snn":
            out[f"snn_beats_{m}"] = float(np.mean(snn < e))
    return out


#: Bins of the learned segment shape (the transfer yardstick, see the module docstring).
SHAPE_BINS = 20


def _segments(triggers, t):
    k = np.clip(np.searchsorted(triggers.times, t, side="right") - 1, 0, len(triggers.times) - 2)
    tau = np.clip((t - triggers.times[k]) / np.diff(triggers.times)[k], 0.0, 1.0)
    return k, tau


def segment_shape_fit(tasks, bins=SHAPE_BINS):
    """The least-squares shape ``h`` (one value per bin of τ) of the tasks' motion between their triggers.

    >>> from snnctl.search.task import task_from_track
    >>> t = np.arange(0, 1.001, 1e-3)
    >>> task = task_from_track("x", t, np.sin(np.pi * t) ** 2)
    >>> h = segment_shape_fit([task], bins=4)
    >>> bool(np.all(np.diff(h[:2]) > 0))
    True
    """
    num, den = np.zeros(bins), np.zeros(bins)
    for task in tasks:
        k, tau = _segments(task.triggers, task.t)
        b = np.minimum((tau * bins).astype(int), bins - 1)
        a = np.diff(task.triggers.values)[k]
        np.add.at(num, b, a * (task.reference - task.triggers.values[k]))
        np.add.at(den, b, a * a)
    return num / np.maximum(den, 1e-300)


def segment_shape(triggers, t, h):
    """The in-betweener of ``h`` through ``triggers`` at times ``t`` (``h`` read linearly between bin centres)."""
    k, tau = _segments(triggers, np.clip(t, triggers.times[0], triggers.times[-1]))
    n = len(h)
    hh = np.interp(tau, np.r_[0.0, (np.arange(n) + 0.5) / n, 1.0], np.r_[0.0, h, 1.0])
    return triggers.values[k] + np.diff(triggers.values)[k] * hh


def shape_alone(tasks_from, target_task):
    """ERR on ``target_task`` of the learned segment shape alone, fitted on ``tasks_from``."""
    from snnctl.motion.error import SEARCH_ERROR

    x = segment_shape(target_task.triggers, target_task.t, segment_shape_fit(tasks_from))
    return float(SEARCH_ERROR(target_task.reference, x[None, :])[0])


def ease_alone(tasks_from, target_task):
    """ERR on ``target_task`` of the eased interpolant alone (lead 0), its ease fitted on ``tasks_from`` as the
    default search fits it (its ``ease`` policy: co-articulated)."""
    from snnctl.motion.drive import drive_signal, fit_ease
    from snnctl.motion.error import SEARCH_ERROR
    from snnctl.search import SearchSettings

    policy = SearchSettings.preset("refine").ease
    ease = fit_ease([(t.triggers, t.t, t.reference) for t in tasks_from], directional=policy == "directional",
                    coarticulated=policy == "coarticulated")
    x = drive_signal(target_task.triggers, target_task.t, "ease", 0.0, ease)
    return float(SEARCH_ERROR(target_task.reference, x[None, :])[0])


def yardstick(method, sources, target, dofs):
    """An in-betweener that learns from clips (``method(tasks_from, target_task) -> ERR``), fitted on ``sources``
    (motions) and on ``target`` itself, scored on ``target``: own and transferred ERR, their ratio, PCHIP wins."""
    from snnctl.errors import MotionError
    from snnctl.motion.drive import drive_signal
    from snnctl.motion.error import SEARCH_ERROR

    own, moved, pchip = [], [], []
    for d in dofs:
        tt = make_task(target, d)
        fitted = []
        for m in sources:
            try:
                fitted.append(make_task(m, d))
            except MotionError:  # the DOF does not move in this source
                pass
        own.append(method([tt], tt))
        moved.append(method(fitted, tt) if fitted else np.nan)
        pchip.append(float(SEARCH_ERROR(tt.reference, drive_signal(tt.triggers, tt.t, "pchip", 0.0)[None, :])[0]))
    own, moved, pchip = map(np.array, (own, moved, pchip))
    ok = np.isfinite(moved)
    return {"mean_own": float(own[ok].mean()), "mean_transfer": float(moved[ok].mean()),
            "ratio": float(moved[ok].mean() / own[ok].mean()),
            "transfer_beats_pchip": float(np.mean(moved[ok] < pchip[ok])), "n_dofs": int(ok.sum())}


def shape_yardstick(sources, target, dofs):
    """The learned segment shape fitted on ``sources`` (motions) and on ``target`` itself, scored on ``target``."""
    return {"bins": SHAPE_BINS, **yardstick(shape_alone, sources, target, dofs)}


def ease_yardstick(sources, target, dofs):
    """The SNN's drive alone: the ease fitted on ``sources`` (motions) and on ``target`` itself, scored on it."""
    return yardstick(ease_alone, sources, target, dofs)


def transfer_row(fitted, own, target):
    """``target`` driven by the controllers ``fitted`` on other clips and by its ``own``: their mean ERRs over
    the DOFs both have, the ratio and how often each beats PCHIP; and those DOFs."""
    _, rt = reconstruct(fitted, target)
    _, ro = reconstruct(own, target)
    common = sorted(set(rt["dofs"]) & set(ro["dofs"]))
    t = np.array([rt["dofs"][d]["snn"] for d in common])
    o = np.array([ro["dofs"][d]["snn"] for d in common])
    p = np.array([rt["dofs"][d]["pchip"] for d in common])
    return {"n_dofs": len(common), "mean_transfer": float(t.mean()), "mean_own": float(o.mean()),
            "ratio": float(t.mean() / o.mean()), "transfer_beats_pchip": float(np.mean(t < p)),
            "own_beats_pchip": float(np.mean(o < p)), "mean_pchip": float(p.mean())}, common


def own_fit(name, motion, args, dofs=None):
    cs = fit_character(motion, dofs=dofs if dofs is not None else dofs_of(motion, args.quick), seed=P.SEED,
                       execution=Execution(workers=args.workers, progress=False))
    _, rep = reconstruct(cs, motion)
    return cs, rep


def main(argv=None):
    args = P.parse_args(__doc__.splitlines()[0], argv)
    sets = {"calibration": CALIBRATION, "held_out": HELD_OUT}
    if args.quick:
        sets = {"calibration": ("walk",), "held_out": ("dance_a", "cmu_01_01_test")}
    per_clip, pooled_rows = {}, {}
    for label, clips in sets.items():
        rows = []
        for clip in clips:
            motion = load(clip)
            _, rep = own_fit(clip, motion, args)
            r = []
            for d, v in rep["dofs"].items():
                tt = make_task(motion, d)
                r.append(dict(v, clip=clip, dof=d, ease=ease_alone([tt], tt)))
            per_clip[clip] = {"set": label, **pooled(r), "triggers": {d: v.get("triggers") for d, v in
                                                                      rep["dofs"].items()}}
            rows += r
            print(f"  {label:11s} {clip:16s} {len(r):3d} DOFs: SNN beats cubic "
                  f"{per_clip[clip]['snn_beats_cubic']:.0%}, "
                  f"PCHIP {per_clip[clip]['snn_beats_pchip']:.0%}, linear {per_clip[clip]['snn_beats_linear']:.0%}",
                  flush=True)
        pooled_rows[label] = pooled(rows)

    # transfer: leave one walker out of a family fit
    transfer = {}
    walkers = WALKERS[:2] if args.quick else WALKERS
    for held in walkers:
        family = [load(w) for w in WALKERS if w != held]
        target = load(held)
        dofs = dofs_of(target, args.quick)
        fam = fit_character(family, dofs=dofs, seed=P.SEED, execution=Execution(workers=args.workers, progress=False))
        own, _ = own_fit(held, target, args, dofs)
        row, common = transfer_row(fam, own, target)
        transfer[held] = {"fitted_on": fam.motion, **row, "segment_shape": shape_yardstick(family, target, common),
                          "ease_alone": ease_yardstick(family, target, common)}
        ys, ye = transfer[held]["segment_shape"], transfer[held]["ease_alone"]
        print(f"  transfer -> {held}: ERR {row['mean_transfer']:.4f} vs own {row['mean_own']:.4f} "
              f"(x{row['ratio']:.2f}); beats PCHIP on {row['transfer_beats_pchip']:.0%}; learned segment shape "
              f"x{ys['ratio']:.2f}, "
              f"beats PCHIP on {ys['transfer_beats_pchip']:.0%}; the drive alone {ye['mean_own']:.4f} -> "
              f"{ye['mean_transfer']:.4f}", flush=True)
    src, dst = load("cmu_01_01"), load("cmu_01_01_test")
    dofs = dofs_of(dst, args.quick)
    cs_src, _ = own_fit("cmu_01_01", src, args, dofs)
    cs_dst, _ = own_fit("cmu_01_01_test", dst, args, dofs)
    row, common = transfer_row(cs_src, cs_dst, dst)
    transfer["cmu_01_01_test"] = {"fitted_on": "cmu_01_01", **row, "segment_shape": shape_yardstick([src], dst, common),
                                  "ease_alone": ease_yardstick([src], dst, common)}
    ys = transfer["cmu_01_01_test"]["segment_shape"]
    print(f"  transfer cmu_01_01 -> cmu_01_01_test: ERR {row['mean_transfer']:.4f} vs own {row['mean_own']:.4f}; "
          f"beats PCHIP on {row['transfer_beats_pchip']:.0%}; learned segment shape x{ys['ratio']:.2f}, beats PCHIP on "
          f"{ys['transfer_beats_pchip']:.0%}", flush=True)

    held = pooled_rows["held_out"]
    holds = {f"beats_{b}": held[f"snn_beats_{b}"] >= v for b, v in TARGETS.items()}
    holds["lag"] = abs(held["mean_lag_snn_s"] - held["mean_lag_pchip_s"]) <= LAG_TOLERANCE_S
    # reported next to the criterion, not instead of it: the lag of the velocities
    holds["velocity_lag"] = (abs(held["mean_velocity_lag_snn_s"] - held["mean_velocity_lag_pchip_s"])
                             <= LAG_TOLERANCE_S)
    holds["transfer_ratio"] = all(v["ratio"] <= TRANSFER_RATIO for v in transfer.values())
    holds["transfer_beats_pchip"] = all(v["transfer_beats_pchip"] >= TRANSFER_BEATS_PCHIP for v in transfer.values())

    fig, axes = plt.subplots(1, 2, figsize=(13, 4.5))
    ax = axes[0]
    labels = list(pooled_rows)
    for i, b in enumerate(("cubic", "pchip", "linear")):
        ax.bar(np.arange(len(labels)) + (i - 1) * 0.25, [100 * pooled_rows[k][f"snn_beats_{b}"] for k in labels],
               0.25, label=f"SNN beats {b}")
    for b, v in TARGETS.items():
        ax.axhline(100 * v, color="0.5", lw=0.6, ls=":")
    ax.set_xticks(np.arange(len(labels)), [f"{k}\n({pooled_rows[k]['n_dofs']} DOFs)" for k in labels])
    ax.set_ylabel("% of DOFs")
    ax.set_ylim(0, 100)
    ax.set_title("default search, own fit, pooled over clips (dotted: targets)", fontsize=9)
    ax.legend(fontsize=8, loc="upper right")
    ax = axes[1]
    names = list(transfer)
    x = np.arange(len(names))
    ax.bar(x - 0.3, [transfer[n]["mean_own"] for n in names], 0.2, label="SNN, own fit")
    ax.bar(x - 0.1, [transfer[n]["mean_transfer"] for n in names], 0.2, label="SNN, transfer")
    ax.bar(x + 0.1, [transfer[n]["ease_alone"]["mean_transfer"] for n in names], 0.2,
           label="its drive alone (eased interpolant), transferred")
    ax.bar(x + 0.3, [transfer[n]["segment_shape"]["mean_transfer"] for n in names], 0.2,
           label="learned segment shape, transferred (not an SNN)")
    ax.set_xticks(np.arange(len(names)), names, rotation=20, fontsize=8)
    ax.set_ylabel("mean per-sample ERR")
    ax.set_title("transfer to similar unseen motion (held-out member of a family fit)", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()

    data = {"claim": "the default search beats every in-betweener on motion it was never calibrated on, and its "
                     "controllers transfer to similar unseen motion",
            "calibration_clips": list(CALIBRATION), "held_out_clips": list(HELD_OUT),
            "targets": {"snn_beats": TARGETS, "lag_within_s_of_pchip": LAG_TOLERANCE_S,
                        "transfer_ratio_at_most": TRANSFER_RATIO, "transfer_beats_pchip_at_least":
                        TRANSFER_BEATS_PCHIP},
            "pooled": pooled_rows, "per_clip": per_clip, "transfer": transfer, "holds": holds}
    P.save_results(args.out, NAME, fig, data, args)
    print(f"{NAME}: held-out {held['n_dofs']} DOFs: SNN beats cubic {held['snn_beats_cubic']:.0%}, PCHIP "
          f"{held['snn_beats_pchip']:.0%}, linear {held['snn_beats_linear']:.0%}; lag SNN "
          f"{1e3 * held['mean_lag_snn_s']:+.1f} ms vs PCHIP {1e3 * held['mean_lag_pchip_s']:+.1f} ms (velocities "
          f"{1e3 * held['mean_velocity_lag_snn_s']:+.1f} vs {1e3 * held['mean_velocity_lag_pchip_s']:+.1f} ms); "
          "transfer ratio "
          + ", ".join(f"{k} x{v['ratio']:.2f}" for k, v in transfer.items()) + f"; holds {holds}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
