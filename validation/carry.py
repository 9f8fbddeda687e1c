"""Carry: what a fit carries to a new take of the same kind of motion, against everything through the same keys.

The measurement future model work is judged by. Controllers are fitted on one take with the default search, as a
user's ``snnctl fit`` does (:func:`snnctl.search.fit_character`), and drive another take of the same skeleton
through that take's own trigger points (:func:`snnctl.search.reconstruct`, no refit). Pairs:

* **split takes, both directions** (first half → second half and second half → first half): CMU 01_01
  (``validation/data/cmu_01_01_train.bvh``, frames 480–1439, and ``cmu_01_01_test.bvh``, frames 1440–2399, two
  disjoint 8-s excerpts of the trial), CMU 01_03 (``cmu_01_03_a.bvh``, ``cmu_01_03_b.bvh``: 10 s each) and the
  Boxing take of assimp's test models (``boxing_toes_a.bvh``, ``boxing_toes_b.bvh``: 10 s each);
* **leave one out** over the five bundled walker clips: four fitted as a family (``fit_character([m1, m2, m3,
  m4])``), the fifth driven;
* the bundled 4-s **CMU 01_01 excerpt** → ``cmu_01_01_test`` (as in ``generalisation.py``).

Every pair is marked. **Calibration**: the walkers and everything of CMU 01_01, looked at for a long time while
the model was built. **Test**: CMU 01_03 and Boxing, added with this script and never to be used to choose
anything; the criteria are judged on the test pool.

For each pair, over the target take's DOFs that move and that the fitted controllers drive, the transferred
SNN's per-sample ERR is compared with: its **drive alone** transferred (the controller file's own drive and ease,
read with lead 0, through the target's triggers: what the network follows), linear, PCHIP and natural cubic
interpolation, the auto-clamped Bezier (Blender's Auto Clamped F-curve handles) and minimum jerk through the same
triggers (:data:`snnctl.motion.baselines.INBETWEENERS`), and the target's **own fit** (the default search on the
target take itself). Per comparison: the SNN's win rate, means and medians, the Wilcoxon signed-rank test
(:func:`scipy.stats.wilcoxon`, two-sided) with its p-value and the median paired difference (SNN − it); the
five DOFs with the largest excess over linear; and the velocity error (RMS of ``v − v_ref`` over the range of
``v_ref``, :func:`snnctl.search.reconstruct.velocity_rms_error`) with the SNN's win rate against linear. The own
fit's win rates against PCHIP, linear and its own drive alone are reported too: a **training error** (the own
fit is scored on the take it was chosen on). The same numbers pooled over the calibration pairs and over the
test pairs (each pair's DOFs once).

Fits are cached in ``OUT/controllers/`` under a hash of every setting they depend on (``params.py``).

Run: ``python validation/carry.py [--out DIR] [--quick]``
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

import numpy as np
from scipy.stats import wilcoxon

import params as P
from _figures import plt
from snnctl._io import atomic_write_text
from snnctl.motion import load_bundled, load_motion
from snnctl.search import Execution, fit_character, load_controllers, reconstruct

NAME = "carry"
DATA = Path(__file__).resolve().parent / "data"
WALKERS = ("0walk_forward", "turn_left0", "turn_left1", "turn_right0", "turn_right1")
#: The transferred SNN is compared with these (row keys of a reconstruction report, and ``"own"``).
COMPARED = ("drive_alone", "linear", "pchip", "cubic", "bezier", "min_jerk", "own")
LABELS = {"snn": "SNN, transferred", "drive_alone": "its drive alone", "linear": "linear", "pchip": "PCHIP",
          "cubic": "natural cubic", "bezier": "auto-clamped Bezier", "min_jerk": "minimum jerk",
          "own": "target's own fit"}
#: What the transferred SNN is asked to reach on the test pool: win rate against each (the issue's criteria).
TARGETS = {"linear": 0.60, "bezier": 0.65, "pchip": 0.75, "drive_alone": 0.55}
#: ... the target's own fit (a training error) against PCHIP, linear and its own drive alone.
OWN_TARGETS = {"pchip": 0.85, "linear": 0.75, "drive_alone": 0.60}
#: ... and the transferred SNN's velocity error below linear's on this share of the DOFs.
VELOCITY_TARGET = 0.55
N_WORST = 5

#: ``--quick``: three DOFs per skeleton that move in every take of it.
QUICK_DOFS = {"cmu": ("RightFingerBase.z", "RightForeArm.z", "LeftUpLeg.z"),
              "walker": ("RightKnee.z", "RightHip.z", "RightElbow.z"),
              "boxing": ("RightElbow.z", "LeftShoulder.z", "RightKnee.z")}


def pairs(quick=False):
    """The pairs: ``{"name", "set", "kind", "sources", "target"}`` each (the clip names of :func:`load`)."""
    out = []

    def add(kind, sources, target, label):
        source = sources[0] if len(sources) == 1 else f"the {len(sources)} other walkers"
        out.append({"name": f"{source} -> {target}", "set": label, "kind": kind, "sources": list(sources),
                    "target": target})

    splits = [("cmu_01_01_train", "cmu_01_01_test", "calibration"), ("cmu_01_03_a", "cmu_01_03_b", "test"),
              ("boxing_toes_a", "boxing_toes_b", "test")]
    for first, second, label in splits:
        add("split", [first], second, label)
        if not quick:
            add("split", [second], first, label)
    for held in (WALKERS[:1] if quick else WALKERS):
        add("leave_one_out", [w for w in WALKERS if w != held], held, "calibration")
    add("excerpts", ["cmu_01_01"], "cmu_01_01_test", "calibration")
    return out


def load(name):
    """A clip of the suite by name: a bundled one, or one of ``validation/data/``."""
    if name in WALKERS or name == "cmu_01_01":
        return load_bundled(name)
    return load_motion(DATA / f"{name}.bvh", name=name)


def skeleton_of(name):
    return "walker" if name in WALKERS else "boxing" if name.startswith("boxing") else "cmu"


def fit(names, args, log=print):
    """The default search's controllers of the clips ``names`` (one take, or a family fitted at once), from the
    cache in ``OUT/controllers/`` or fitted now; and ``{"seconds", "cached"}``: how long the fit took (when it
    was made, if cached)."""
    motions = [load(n) for n in names]
    dofs = list(QUICK_DOFS[skeleton_of(names[0])]) if args.quick else None
    key = hashlib.sha1("+".join(P._key(m, dofs, "refine") for m in motions).encode()).hexdigest()[:10]
    path = Path(args.out) / "controllers" / f"carry_{'+'.join(names)}_{key}.json"
    marker = path.with_suffix(".done")
    if marker.exists() and path.exists():
        log(f"  controllers of {'+'.join(names)}: reused {path.name}")
        return load_controllers(path), {"seconds": json.loads(marker.read_text())["fit_seconds"], "cached": True}
    path.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    cs = fit_character(motions if len(motions) > 1 else motions[0], dofs=dofs, seed=P.SEED, out=path,
                       execution=Execution(workers=args.workers, progress=False))
    seconds = time.perf_counter() - t0
    atomic_write_text(marker, json.dumps({"fit_seconds": seconds, "n_fitted": len(cs.entries)}))
    log(f"  controllers of {'+'.join(names)}: fitted {len(cs.entries)} DOFs in {seconds:.1f} s")
    return cs, {"seconds": seconds, "cached": False}


def pair_rows(transfer, own):
    """One row per DOF that both reports drive: every method's ERR and velocity error on the target.

    ``transfer``: the report of the controllers fitted on the sources driving the target; ``own``: the target's
    own fit on it. The in-betweeners and the transferred drive are the transfer report's (the target's triggers,
    found anew); ``own`` and ``own_drive_alone`` are the own fit's (its stored triggers, found the same way).
    """
    rows = []
    for dof in sorted(set(transfer["dofs"]) & set(own["dofs"])):
        t, o = transfer["dofs"][dof], own["dofs"][dof]
        row = {"dof": dof, "snn": t["snn"], "own": o["snn"], "own_drive_alone": o["drive_alone"],
               "n_triggers": t["n_triggers"], "n_triggers_own": o["n_triggers"],
               "velocity_snn": t["velocity_rms_error_snn"], "velocity_own": o["velocity_rms_error_snn"]}
        for m in COMPARED[:-1]:
            row[m] = t[m]
            row[f"velocity_{m}"] = t[f"velocity_rms_error_{m}"]
        rows.append(row)
    return rows


def _test(a, b):
    """Wilcoxon signed-rank of the pairs ``a`` − ``b`` (two-sided): statistic, p-value, median difference, n."""
    d = np.asarray(a) - np.asarray(b)
    out = {"n": int(d.size), "median_difference": float(np.median(d)) if d.size else None,
           "statistic": None, "p_value": None}
    if d.size and np.any(d != 0):
        r = wilcoxon(a, b)
        out["statistic"], out["p_value"] = float(r.statistic), float(r.pvalue)
    return out


def compare(rows):
    """Everything the suite reports over ``rows`` (one pair's, or a pool's): see the module docstring."""
    if not rows:
        return {"n_dofs": 0}
    col = {k: np.array([r[k] for r in rows], dtype=float) for k in ("snn", *COMPARED, "own_drive_alone")}
    snn = col["snn"]
    out = {"n_dofs": len(rows),
           "mean": {k: float(v.mean()) for k, v in col.items()},
           "median": {k: float(np.median(v)) for k, v in col.items()},
           "transfer_beats": {m: float(np.mean(snn < col[m])) for m in COMPARED},
           "wilcoxon": {m: _test(snn, col[m]) for m in COMPARED}}
    excess = snn - col["linear"]
    out["worst_vs_linear"] = [{"dof": rows[i]["dof"], **({"pair": rows[i]["pair"]} if "pair" in rows[i] else {}),
                               "snn": float(snn[i]), "linear": float(col["linear"][i]),
                               "excess": float(excess[i])} for i in np.argsort(-excess)[:N_WORST]]
    vel = {k: np.array([r[f"velocity_{k}"] for r in rows], dtype=float) for k in ("snn", *COMPARED)}
    ok = np.all([np.isfinite(v) for v in vel.values()], axis=0)
    out["velocity"] = {"n_dofs": int(ok.sum()),
                       "mean": {k: float(v[ok].mean()) for k, v in vel.items()} if ok.any() else {},
                       "median": {k: float(np.median(v[ok])) for k, v in vel.items()} if ok.any() else {},
                       "transfer_beats": {m: float(np.mean(vel["snn"][ok] < vel[m][ok])) for m in COMPARED}
                       if ok.any() else {},
                       "wilcoxon_linear": _test(vel["snn"][ok], vel["linear"][ok])}
    own = col["own"]
    out["own_fit"] = {"what": "training error: the target's own fit, scored on the take it was fitted on",
                      "beats": {"pchip": float(np.mean(own < col["pchip"])),
                                "linear": float(np.mean(own < col["linear"])),
                                "drive_alone": float(np.mean(own < col["own_drive_alone"]))},
                      "wilcoxon": {"pchip": _test(own, col["pchip"]), "linear": _test(own, col["linear"]),
                                   "drive_alone": _test(own, col["own_drive_alone"])}}
    return out


def holds(pool):
    """Each criterion on ``pool`` (a :func:`compare` result): ``{criterion: bool}``."""
    h = {f"transfer_beats_{m}": pool["transfer_beats"][m] >= v for m, v in TARGETS.items()}
    h.update({f"own_beats_{m}": pool["own_fit"]["beats"][m] >= v for m, v in OWN_TARGETS.items()})
    h["velocity_beats_linear"] = pool["velocity"]["transfer_beats"]["linear"] >= VELOCITY_TARGET
    return h


def figure(pools, per_pair):
    fig = plt.figure(figsize=(15, 9.5))
    grid = fig.add_gridspec(2, 2, width_ratios=(3, 1.3), height_ratios=(1, 1.15))
    ax = fig.add_subplot(grid[0, 0])
    names = list(pools)
    width = 0.8 / len(names)
    x = np.arange(len(COMPARED) + 1)
    for i, label in enumerate(names):
        p = pools[label]
        vals = [p["transfer_beats"][m] for m in COMPARED] + [p["velocity"]["transfer_beats"]["linear"]]
        ax.bar(x + (i - (len(names) - 1) / 2) * width, [100 * v for v in vals], width,
               label=f"{label} pool ({p['n_dofs']} DOFs)", color=("0.6" if label == "calibration" else "tab:red"))
    for j, m in enumerate(COMPARED):
        if m in TARGETS:
            ax.plot([j - 0.45, j + 0.45], [100 * TARGETS[m]] * 2, color="k", lw=1.2)
    ax.plot([len(COMPARED) - 0.45, len(COMPARED) + 0.45], [100 * VELOCITY_TARGET] * 2, color="k", lw=1.2,
            label="target (judged on the test pool)")
    ax.axhline(50, color="0.5", lw=0.6, ls=":")
    ax.set_xticks(x, [LABELS[m] for m in COMPARED] + ["linear, by\nvelocity error"], fontsize=8)
    ax.set_ylabel("% of DOFs where the transferred SNN is better")
    ax.set_ylim(0, 100)
    ax.set_title("the transferred SNN against each yardstick through the same keys", fontsize=9)
    ax.legend(fontsize=8, loc="upper right")
    ax = fig.add_subplot(grid[0, 1])
    own_keys = ("pchip", "linear", "drive_alone")
    for i, label in enumerate(names):
        p = pools[label]["own_fit"]["beats"]
        ax.bar(np.arange(3) + (i - (len(names) - 1) / 2) * width, [100 * p[m] for m in own_keys], width,
               color=("0.6" if label == "calibration" else "tab:red"))
    for j, m in enumerate(own_keys):
        ax.plot([j - 0.45, j + 0.45], [100 * OWN_TARGETS[m]] * 2, color="k", lw=1.2)
    ax.set_xticks(np.arange(3), ["PCHIP", "linear", "its drive\nalone"], fontsize=8)
    ax.set_ylim(0, 100)
    ax.set_title("the target's own fit (training error)", fontsize=9)
    ax = fig.add_subplot(grid[1, :])
    methods = ("snn", *COMPARED)
    pair_names = list(per_pair)
    x = np.arange(len(pair_names))
    width = 0.85 / len(methods)
    top = 1.15 * max(per_pair[n]["stats"]["mean"][m] for n in pair_names for m in methods if m != "cubic")
    for i, m in enumerate(methods):
        vals = np.array([per_pair[n]["stats"]["mean"][m] for n in pair_names])
        at = x + (i - (len(methods) - 1) / 2) * width
        ax.bar(at, np.minimum(vals, top), width, label=LABELS[m], color=f"C{i}")
        for a, v in zip(at, vals):
            if v > top:  # a cubic blow-up: the bar is cut, its value written on it
                ax.text(a, top, f"{v:.2f}", rotation=90, ha="center", va="top", fontsize=6, color="w")
    ax.set_ylim(0, top)
    ax.set_xticks(x, [f"{n}\n({per_pair[n]['set']}, {per_pair[n]['stats']['n_dofs']} DOFs)"
                      for n in pair_names], fontsize=6.5, rotation=18, ha="right", rotation_mode="anchor")
    ax.set_ylabel("mean per-sample ERR on the target take")
    ax.set_title("each pair: controllers fitted on the sources drive the target through its own triggers", fontsize=9)
    ax.legend(fontsize=7, ncol=len(methods), loc="upper center", bbox_to_anchor=(0.5, -0.2), frameon=False)
    fig.suptitle("Carry: controllers fitted on one take drive another (calibration: looked at while the model was "
                 "built; test: never used to choose anything)", fontsize=10)
    fig.tight_layout()
    return fig


def main(argv=None):
    args = P.parse_args(__doc__.splitlines()[0], argv)
    t_start = time.perf_counter()
    fits, own_reports, per_pair = {}, {}, {}

    def controllers(names):
        key = tuple(names)
        if key not in fits:
            fits[key] = fit(names, args)
        return fits[key][0]

    for pair in pairs(args.quick):
        target = load(pair["target"])
        if pair["target"] not in own_reports:
            own_reports[pair["target"]] = reconstruct(controllers([pair["target"]]), target)[1]
        own = own_reports[pair["target"]]
        transfer = reconstruct(controllers(pair["sources"]), target)[1]
        rows = pair_rows(transfer, own)
        # the in-betweeners go through the same triggers in both reports (the own fit stored the ones the
        # transfer finds anew); a difference would mean the comparison with the own fit is not like for like
        same = max((abs(own["dofs"][r["dof"]]["linear"] - r["linear"]) for r in rows), default=0.0)
        per_pair[pair["name"]] = {**pair, "stats": compare(rows), "rows": rows,
                                  "not_compared": {"uncontrolled": transfer["uncontrolled"],
                                                   "skipped": transfer["skipped"],
                                                   "not_in_own_fit": sorted(set(transfer["dofs"]) - set(own["dofs"]))},
                                  "max_linear_difference_own_vs_transfer": same}
        s = per_pair[pair["name"]]["stats"]
        print(f"  {pair['set']:11s} {pair['name']}: {s['n_dofs']} DOFs, SNN {s['mean']['snn']:.4f} beats "
              + ", ".join(f"{m} {s['transfer_beats'][m]:.0%}" for m in COMPARED)
              + f"; own fit beats PCHIP {s['own_fit']['beats']['pchip']:.0%}", flush=True)

    pools = {}
    for label in ("calibration", "test"):
        rows = [dict(r, pair=n) for n, v in per_pair.items() if v["set"] == label for r in v["rows"]]
        pools[label] = {"pairs": [n for n, v in per_pair.items() if v["set"] == label], **compare(rows)}
    verdict = {label: holds(p) for label, p in pools.items()}
    data = {"claim": "controllers fitted on one take of a motion, driving another take of the same kind through its "
                     "own triggers (no refit), beat every in-betweener through the same keys and their own drive",
            "protocol": {"calibration": "the walkers and everything of CMU 01_01: looked at while the model was "
                                        "built", "test": "CMU 01_03 and Boxing: never used to choose anything; the "
                                                         "criteria are judged on the test pool"},
            "sets": {label: pools[label]["pairs"] for label in pools},
            "compared": {m: LABELS[m] for m in ("snn", *COMPARED)},
            "targets": {"transfer_beats": TARGETS, "own_beats": OWN_TARGETS,
                        "velocity_beats_linear": VELOCITY_TARGET, "judged_on": "test"},
            "pools": pools, "pairs": per_pair, "holds": verdict["test"], "holds_calibration": verdict["calibration"],
            "fits": {"+".join(k): {**v[1], "n_dofs": len(v[0].entries), "workers": args.workers}
                     for k, v in fits.items()},
            "seconds": time.perf_counter() - t_start}
    P.save_results(args.out, NAME, figure(pools, per_pair), data, args)
    t = pools["test"]
    print(f"{NAME}: test pool {t['n_dofs']} DOFs: transferred SNN beats "
          + ", ".join(f"{m} {t['transfer_beats'][m]:.0%}" for m in COMPARED)
          + f"; velocity vs linear {t['velocity']['transfer_beats']['linear']:.0%}; own fit (training) beats PCHIP "
          f"{t['own_fit']['beats']['pchip']:.0%}, linear {t['own_fit']['beats']['linear']:.0%}, its drive "
          f"{t['own_fit']['beats']['drive_alone']:.0%}; holds {verdict['test']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
