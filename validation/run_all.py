"""Run every validation script and write ``OUT/RESULTS.md``: claim | paper's statement | our measurement | holds?

Each script runs in its own subprocess, so one failure is reported and the others still run; the exit status is
non-zero if any script failed. ``--quick`` passes fewer DOFs / cases to every script (for the tests).

    python validation/run_all.py [--out DIR (default validation/scratch)] [--quick] [--only fig6_interpolation,timings]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import params as P  # noqa: E402

#: (script, extra arguments for a full run, for a quick run, takes --quick/--workers?)
SCRIPTS = (
    ("fig3_step_responses", [], ["--no-knee"], False),
    ("fig6_interpolation", [], [], True),
    ("fig7_reconstruction", [], [], True),
    ("fig8_transfer_similar", [], [], True),
    ("fig9_transfer_different", [], [], True),
    ("fig12_mocap_hand", [], [], True),
    ("realism", [], [], True),
    ("parity", [], ["--words", "3"], False),
    ("timings", [], [], True),
    ("generalisation", [], [], True),
    ("transfer_bound", [], [], True),
    ("carry", [], [], True),
    ("carry_probes", [], [], True),
    ("library", [], [], True),
)
TIMEOUT_S = 1200


def run_script(name, extra, out, quick, ours, workers, log):
    path = HERE / f"{name}.py"
    if not path.exists():
        return {"status": "missing", "seconds": 0.0, "rc": None}
    cmd = [sys.executable, str(path), "--out", str(out), *extra]
    if ours:
        cmd += ["--workers", str(workers)] + (["--quick"] if quick else [])
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(HERE), str(HERE.parent),
                                                        os.environ.get("PYTHONPATH", "")]))
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, cwd=HERE.parent, env=env, capture_output=True, text=True, timeout=TIMEOUT_S)
        rc, stdout, stderr = p.returncode, p.stdout, p.stderr
    except subprocess.TimeoutExpired as exc:
        rc, stdout, stderr = "timeout", exc.stdout or "", f"timed out after {TIMEOUT_S} s"
        stdout = stdout.decode() if isinstance(stdout, bytes) else stdout
    seconds = time.perf_counter() - t0
    (out / "logs").mkdir(exist_ok=True)
    (out / "logs" / f"{name}.log").write_text(f"$ {' '.join(cmd)}\n--- stdout\n{stdout}\n--- stderr\n{stderr}\n")
    status = "ok" if rc == 0 else "FAILED"
    tail = [ln for ln in stdout.strip().splitlines() if ln.strip()][-1:] or [""]
    log(f"[{status:6s}] {name} ({seconds:.1f} s) {tail[0][:300]}")
    if rc != 0:
        err = [ln for ln in (stderr or "").strip().splitlines() if ln.strip()][-3:]
        for ln in err:
            log(f"         {ln}")
    return {"status": status, "seconds": seconds, "rc": rc}


# -- the table ---------------------------------------------------------------------------------------------

def _load(out, name):
    p = out / f"{name}.json"
    return json.loads(p.read_text()) if p.exists() else None


def _yes(b):
    return "yes" if b else "**no**"


def _ms(s):
    return f"{1e3 * s:+.1f} ms"


def rows_fig3(d):
    a = d["a_fig3"]
    errs = [r["err"] for r in a]
    best = min(range(len(errs)), key=errs.__getitem__)
    return [("Fig. 3 step responses", "the longest word (B3) looks closest to the step",
             "ERR vs step B1 / B2 / B3: " + " / ".join(f"{e:.3f}" for e in errs), _yes(best == len(errs) - 1))]


def rows_fig6(d):
    a, h = d["all"], d["holds"]
    clips = ", ".join(f"{c} {v['summary']['n_dofs']}" for c, v in d["per_clip"].items())
    return [
        ("Fig. 6 / §4.1 SNN vs cubic", "SNN better than cubic interpolation through the same keyframes",
         f"{a['n_dofs']} DOFs ({clips}): mean ERR SNN {a['mean_err_snn']:.3f} vs cubic {a['mean_err_cubic']:.3f}; "
         f"SNN better on {a['snn_beats_cubic']:.0%} of DOFs", _yes(h["err_vs_cubic"])),
        ("Fig. 6 / §4.1 lag", "cubic lags behind the movement; the SNN avoids the lag",
         f"mean lag cubic {_ms(a['mean_lag_cubic_s'])}, SNN {_ms(a['mean_lag_snn_s'])} "
         f"(mean abs. {1e3 * a['mean_abs_lag_cubic_s']:.1f} vs {1e3 * a['mean_abs_lag_snn_s']:.1f} ms); "
         f"cubic behind on {a.get('frac_cubic_behind', float('nan')):.0%} of DOFs, "
         f"SNN ahead on {a.get('frac_snn_ahead', float('nan')):.0%}",
         _yes(h["lag"])),
        *[(f"§4.1 on {c}", "SNN lower ERR than cubic on most DOFs of walk and run",
           f"SNN better on {v['summary']['snn_beats_cubic']:.0%} of {v['summary']['n_dofs']} DOFs; mean ERR "
           f"{v['summary']['mean_err_snn']:.3f} vs {v['summary']['mean_err_cubic']:.3f}",
           _yes(v["summary"]["snn_beats_cubic"] > 0.5)) for c, v in d["per_clip"].items() if c in ("walk", "run")],
        ("§4.1 extra baselines", "(not in the paper) PCHIP and linear interpolation",
         f"mean ERR PCHIP {a['mean_err_pchip']:.3f}, linear {a['mean_err_linear']:.3f}; SNN better on "
         f"{a['snn_beats_pchip']:.0%} / {a['snn_beats_linear']:.0%} of DOFs; lag PCHIP {_ms(a['mean_lag_pchip_s'])}, "
         f"linear {_ms(a['mean_lag_linear_s'])}", "—"),
    ]


def rows_fig7(d):
    err, pose = [], []
    for c, v in d["clips"].items():
        s = v["summary"]
        a = s.get("above_eps") or {}
        ex = (f"; of the {a['n']} above ε, {a['n_reachable']} reach it with all 1,568 genomes (mean "
              f"{a['mean_search_err']:.3f} → {a['mean_exhaustive_err']:.3f})") if a.get("n") else ""
        err.append(f"{c}: mean ERR {s['mean_err_snn']:.3f} (cubic {s['mean_err_cubic']:.3f}), {s['reached_eps']:.0%} "
                   f"of {s['n_dofs']} DOFs <= ε, worst {s['worst_dof']} {s['max_err_snn']:.3f}{ex}")
        pose.append(f"{c}: {100 * s['joint_position_error_m']:.1f} cm = {100 * s['joint_position_error_rel']:.1f}% "
                    f"of height")
    return [("Fig. 7 / §4.2 joint motions", "controllers fitted on walk and run recreate the joint motions",
             "; ".join(err) + f" (criterion: {d['criterion']['err_le_eps']})", _yes(d["holds"]["err_le_eps"])),
            ("Fig. 7 / §4.2 poses", "not identical, but the character closely resembles the reference",
             "mean joint-position error " + "; ".join(pose) + f" (criterion: {d['criterion']['poses_close']})",
             _yes(d["holds"]["poses_close"]))]


def rows_fig8(d):
    parts = [f"{n}: {v['mean_err_transfer']:.3f} vs own fit {v['mean_err_own']:.3f} (×{v['ratio_transfer_own']:.2f}; "
             f"cubic {v['mean_err_cubic']:.3f})" for n, v in d["variants"].items()]
    return [("Fig. 8 / §4.3 transfer to similar", "walk controllers accurately drive walking variants",
             "mean ERR transfer vs own: " + "; ".join(parts) + f" (criterion: {d['criterion']})", _yes(d["holds"]))]


def rows_fig9(d):
    wr, rw, h = d["pairs"]["walk->run"], d["pairs"]["run->walk"], d["holds"]
    return [
        ("Fig. 9 / §4.4 walk → run lag", "walk controllers lag behind on run",
         f"mean lag {_ms(wr['mean_lag_s'])} ({wr['frac_lagging']:.0%} of {wr['n_dofs']} DOFs lag; run's own fit "
         f"{_ms(wr['own_mean_lag_s'])})", _yes(h["walk->run lags"])),
        ("Fig. 9 / §4.4 walk → run range", "walk controllers cover less range on run",
         f"range ratio {wr['mean_range_ratio']:.2f} (own fit {wr['own_mean_range_ratio']:.2f}; "
         f"{wr['frac_range_below_1']:.0%} of DOFs < 1)", _yes(h["walk->run covers less range"])),
        ("Fig. 9 / §4.4 run → walk lead", "run controllers lead on (sad) walk",
         f"mean lag {_ms(rw['mean_lag_s'])} ({rw['frac_leading']:.0%} of {rw['n_dofs']} DOFs lead; walk's own fit "
         f"{_ms(rw['own_mean_lag_s'])})", _yes(h["run->walk leads"])),
    ]


def rows_fig12(d):
    g = ", ".join(f"{k} {v['mean_err_snn']:.3f}" for k, v in d["groups"].items())
    return [("Fig. 12 / §4.6 motion capture hand", "controllers capture real human hand joint dynamics (glove data)",
             f"CMU 01_01, {d['n_dofs']} hand/arm DOFs: mean ERR {d['mean_err_snn']:.3f} "
             f"(cubic {d['mean_err_cubic']:.3f}), "
             f"{d['reached_eps']:.0%} <= ε; by group {g}", _yes(d["holds"]))]


def rows_realism(d):
    def part(g, measure):
        p = d["pooled"][g][measure]
        return (f"mean SNN {p['mean']['snn']:.2f} / cubic {p['mean']['cubic']:.2f} / PCHIP {p['mean']['pchip']:.2f} / "
                f"linear {p['mean']['linear']:.2f}, SNN better on " + " / ".join(
                    f"{p['snn_beats'][b]:.0%}" for b in ("cubic", "pchip", "linear")))
    groups = [(g, f"{g.replace('_', ' ')} ({d['pooled'][g]['n_dofs']} DOFs)") for g in ("calibration", "held_out")]
    rows = [("Realism: velocity profile",
             "(ours) visually realistic motion: velocity error mean|v − v_ref| / mean|v_ref|",
             "; ".join(f"{name}: {part(g, 'velocity_error')}" for g, name in groups)
             + f" (criterion: {d['criterion']})", _yes(d["holds"]["velocity_vs_pchip_held_out"])),
            ("Realism: smoothness", "(ours) distance of each segment's SPARC from the reference's",
             "; ".join(f"{name}: {part(g, 'sparc_error')}" for g, name in groups),
             _yes(d["holds"]["smoothness_vs_pchip_held_out"])),
            ("Realism: peak-speed timing", "(ours) where in a trigger segment the speed peaks",
             "; ".join(f"{name}: {part(g, 'peak_timing_error')}" for g, name in groups), "—")]
    w = []
    for clip, runs in d["velocity_weight"].items():
        w.append(f"{clip}: " + ", ".join(
            f"{k} ERR {e['own']['err']['mean']['snn']:.3f} / v {e['own']['velocity_error']['mean']['snn']:.2f}"
            for k, e in runs.items()))
    rows.append(("Search objective ERR + w·velocity error", "(ours) `snnctl fit --velocity-weight W`, own fit",
                 "; ".join(w), "—"))
    return rows


def rows_generalisation(d):
    h, c = d["pooled"]["held_out"], d["pooled"]["calibration"]
    t = d["targets"]["snn_beats"]

    def wins(p):
        return (f"SNN beats cubic on {p['snn_beats_cubic']:.0%}, PCHIP {p['snn_beats_pchip']:.0%}, linear "
                f"{p['snn_beats_linear']:.0%} (mean ERR SNN {p['mean_snn']:.3f} / cubic {p['mean_cubic']:.3f} / PCHIP "
                f"{p['mean_pchip']:.3f} / linear {p['mean_linear']:.3f}; medians {p['median_snn']:.3f} / "
                f"{p['median_cubic']:.3f} / {p['median_pchip']:.3f} / {p['median_linear']:.3f})")
    rows = [("Default search on held-out clips", "(ours) beats the best in-betweener through the same triggers "
             f"on motion never used for calibration (targets: PCHIP ≥ {t['pchip']:.0%}, linear ≥ {t['linear']:.0%}, "
             f"cubic ≥ {t['cubic']:.0%})",
             f"{h['n_dofs']} DOFs of {', '.join(d['held_out_clips'])}: {wins(h)}; calibration clips "
             f"({c['n_dofs']} DOFs): {wins(c)}"
             + (f". The SNN beats its own drive alone (the eased interpolant, lead 0) on {h['snn_beats_ease']:.0%} "
                f"of the held-out DOFs (mean ERR of the drive {h['mean_ease']:.3f})" if "snn_beats_ease" in h else ""),
             " / ".join(f"{b} {_yes(d['holds'][f'beats_{b}'])}" for b in ("pchip", "linear", "cubic"))),
            ("Default search: lag", "(ours) lag within ±5 ms of PCHIP's",
             f"held out: SNN {1e3 * h['mean_lag_snn_s']:+.1f} ms, PCHIP {1e3 * h['mean_lag_pchip_s']:+.1f} ms"
             + (f" (medians {1e3 * h['median_lag_snn_s']:+.1f} / {1e3 * h['median_lag_pchip_s']:+.1f} ms; "
                f"{h['n_lag_at_bound_snn']} SNN and {h['n_lag_at_bound_pchip']} PCHIP DOFs at the ±0.3 s edge of "
                "the lag search, where no lag is defined)" if "median_lag_snn_s" in h else "")
             + (f"; mean |lag| {1e3 * h['mean_abs_lag_snn_s']:.1f} vs {1e3 * h['mean_abs_lag_pchip_s']:.1f} ms; lag "
                f"of the velocities SNN {1e3 * h['mean_velocity_lag_snn_s']:+.1f} ms, PCHIP "
                f"{1e3 * h['mean_velocity_lag_pchip_s']:+.1f} ms (within ±5 ms: "
                f"{'yes' if d['holds'].get('velocity_lag') else 'no'})" if "mean_velocity_lag_snn_s" in h else ""),
             _yes(d["holds"]["lag"]))]
    tr = d["transfer"]
    rows.append(("Transfer to similar unseen motion", "(ours) held-out member of a family fit (walker clips, "
                 "leave one out) and a second CMU excerpt: ≤ 1.25× own fit and beats PCHIP on ≥ 50 %",
                 "; ".join(f"{k}: ×{v['ratio']:.2f}, beats PCHIP {v['transfer_beats_pchip']:.0%}"
                           for k, v in tr.items())
                 + ("" if not all("segment_shape" in v for v in tr.values()) else
                    ". Yardstick, not an SNN: the learned segment shape (least squares on the same clips) "
                    "transfers at " + ", ".join(f"×{v['segment_shape']['ratio']:.2f}" for v in tr.values())
                    + " of its own fit")
                 + ("" if not all("ease_alone" in v for v in tr.values()) else
                    "; the SNN's drive alone (its ease fitted on the same clips) at "
                    + ", ".join(f"×{v['ease_alone']['ratio']:.2f}" for v in tr.values())
                    + "; the SNN's own fit is " + ", ".join(
                        f"{1 - v['mean_own'] / v['ease_alone']['mean_own']:.0%}" for v in tr.values())
                    + " below its drive's own, its transfer " + ", ".join(
                        f"{v['mean_transfer'] / v['ease_alone']['mean_transfer'] - 1:+.0%}" for v in tr.values())
                    + " against the drive's"),
                 _yes(d["holds"]["transfer_ratio"] and d["holds"]["transfer_beats_pchip"])))
    return rows


def rows_transfer_bound(d):
    sh, ln = d["ease_sharing"], d["fitting_length"]
    names = {"own": "each DOF's own ease", "directional": "a pair per direction", "shared": "one per character",
             "calibration": "the calibration clips' one"}
    return [("Transfer: the drive's gene freer or shared across DOFs",
             "(ours, a diagnosis of the transfer ratio) the own fit and the transfer with each DOF's ease, a pair "
             "per direction, one ease per character, one for everything",
             "; ".join(f"{k}: " + ", ".join(f"{names[p]} {v[p]['mean_own']:.4f} → {v[p]['mean_transfer']:.4f} "
                                            f"(×{v[p]['ratio']:.2f}, beats PCHIP {v[p]['transfer_beats_pchip']:.0%})"
                                            for p in names) for k, v in sh.items()), "—"),
            ("Transfer: more fitting data", "(ours, a diagnosis) CMU 01_01 fitted on 4 s or 8 s of the same trial, "
             "driving the held-out 8 s",
             "; ".join(f"{k}: {v['mean_transfer']:.4f} against its own fit {v['mean_own']:.4f} (×{v['ratio']:.2f})"
                       for k, v in ln.items()), "—")]


def _p(x):
    return "n/a" if x is None else f"{x:.2g}"


def rows_carry_probes(d):
    pooled = d["drive"]["pooled"]
    best = max(pooled, key=pooled.get)
    rows = [("a drive carries (calibration pairs)", "(project diagnosis) the source take's ease, shrunk toward "
             "linear, driving the target's keys alone", f"beats linear on {pooled[best]:.0%} of "
             f"{d['drive']['n_dofs']} DOFs ({best}); the default search's co-articulated ease: "
             f"{pooled.get('coarticulated', float('nan')):.0%}; one pair as fitted (the default before it): "
             f"{pooled.get('one pair, alpha 1.0', float('nan')):.0%}", "—")]
    for r in d["tracking"]:
        near = r["spliced_beats"].get("0.02", {})
        rows.append((f"the network keeps it: {r['pair']}", "(project diagnosis) the best tracker of that drive, "
                     "transferred", f"tracking error {r['tracking_error_mean']:.4f} of the range; beats its drive on "
                     f"{r['snn_beats']['drive_alone']:.0%}, linear on {r['snn_beats']['linear']:.0%} (its drive: "
                     f"{r['drive_beats_linear']:.0%}; the drive within ±20 ms of the keys: "
                     f"{near.get('linear', float('nan')):.0%})", "no" if r["snn_beats"]["linear"] < 0.6 else "yes"))
    return rows


def rows_carry(d):
    pools, tg, names = d["pools"], d["targets"], d["compared"]
    transfer, own = tg["transfer_beats"], tg["own_beats"]

    def pool(label):
        p = pools[label]
        return f"{label} pool ({p['n_dofs']} DOFs of {len(p['pairs'])} pairs)"

    def wins(p):
        w = p["wilcoxon"]
        return (", ".join(f"{names[m]} {p['transfer_beats'][m]:.0%}" for m in p["transfer_beats"])
                + f" (mean ERR SNN {p['mean']['snn']:.4f}, " + ", ".join(
                    f"{names[m]} {p['mean'][m]:.4f}" for m in p["transfer_beats"])
                + f"; Wilcoxon vs linear p = {_p(w['linear']['p_value'])}, median SNN − linear "
                  f"{w['linear']['median_difference']:+.4f}; vs its drive p = {_p(w['drive_alone']['p_value'])}, "
                  f"{w['drive_alone']['median_difference']:+.4f})")

    def own_wins(p):
        o = p["own_fit"]["beats"]
        return ", ".join(f"{names[m]} {o[m]:.0%}" for m in own)

    def velocity(p):
        v = p["velocity"]
        return (f"SNN better than linear on {v['transfer_beats']['linear']:.0%} (RMS/range mean SNN "
                f"{v['mean']['snn']:.3f}, linear {v['mean']['linear']:.3f}, its drive {v['mean']['drive_alone']:.3f})")

    h, hc = d["holds"], d["holds_calibration"]
    worst = "; ".join(f"{w['dof']} ({w['pair']}) {w['excess']:+.3f}" for w in pools["test"]["worst_vs_linear"])
    return [
        ("Carry: transferred SNN against every in-betweener",
         "(ours) controllers fitted on one take drive another take of the same motion through its own triggers, "
         "no refit; on the test pool (never used to choose anything) the SNN beats "
         + ", ".join(f"{names[m]} on ≥ {v:.0%}" for m, v in transfer.items()) + " of DOFs",
         f"{pool('test')}: beats {wins(pools['test'])}; worst over linear: {worst}. {pool('calibration')}: beats "
         f"{wins(pools['calibration'])}",
         " / ".join(f"{names[m]} {_yes(h[f'transfer_beats_{m}'])}" for m in transfer)
         + " (calibration: " + " / ".join(_yes(hc[f"transfer_beats_{m}"]) for m in transfer) + ")"),
        ("Carry: the target's own fit (a training error)",
         "(ours) the default search on the target take itself, scored on it, beats "
         + ", ".join(f"{names[m]} on ≥ {v:.0%}" for m, v in own.items()) + " of DOFs",
         f"{pool('test')}: beats {own_wins(pools['test'])}; {pool('calibration')}: {own_wins(pools['calibration'])}",
         " / ".join(f"{names[m]} {_yes(h[f'own_beats_{m}'])}" for m in own)),
        ("Carry: velocity", "(ours) the transferred SNN's velocity error (RMS of v − v_ref over the range of v_ref) "
         f"below linear's on ≥ {tg['velocity_beats_linear']:.0%} of the test pool's DOFs",
         f"{pool('test')}: {velocity(pools['test'])}; {pool('calibration')}: {velocity(pools['calibration'])}",
         _yes(h["velocity_beats_linear"])),
    ]


def rows_library(d):
    rows = []
    for g, v in d["groups"].items():
        st = v["stats"]
        new = g.startswith("new skeleton")
        rows.append((f"Library: {g}", ("(ours) the shipped controller library's in-betweens from the keys alone, "
                                       "nothing fitted, beat linear on ≥ 55 % of a new skeleton's DOFs") if new else
                     "(ours) the shipped controller library on new motion of a skeleton it was fitted on",
                     f"{st['n_dofs']} DOFs of {', '.join(v['clips'])}: SNN beats linear "
                     f"{st['snn_beats']['linear']:.0%}, "
                     f"PCHIP {st['snn_beats']['pchip']:.0%}, auto-clamped Bezier {st['snn_beats']['bezier']:.0%}, its "
                     f"drive alone {st['snn_beats']['drive_alone']:.0%} (mean ERR SNN {st['mean']['snn']:.4f}, linear "
                     f"{st['mean']['linear']:.4f}, drive {st['mean']['drive_alone']:.4f}); its drive alone beats "
                     f"linear {st['drive_beats_linear']:.0%}",
                     (_yes(d["holds"]) + f" (its drive alone: {_yes(d['drive_alone_holds'])})") if new else "—"))
    return rows


def rows_parity(d):
    parts, ok = [], True
    for target, v in d["targets"].items():
        parts.append(f"{target}: {v['identical']}/{v['cases']} identical, max abs(Δθ) {v['max_theta_diff']:.2g}")
        ok = ok and v["identical"] == v["cases"]
    return [("Parity Brian2 = reference", "(ours) identical spikes and θ on both backends",
             f"{d['cases']} cases × {d['steps']} steps; " + "; ".join(parts), _yes(ok))]


def rows_timings(d):
    tr, inf, tg = d["training"], d["inference"], d["targets"]
    n = d["clip"]["n_dofs"]
    rr = tr["reference_batched"]
    rows = [
        ("§4.7 training per joint", "40.12 s ± 32.24 s per joint, 1 s of motion (8-core i5, sequential)",
         f"reference batched: median {rr['median']:.3f} s (IQR {rr['iqr']:.3f}, mean {rr['mean']:.3f} ± "
         f"{rr['std']:.3f} s, {rr['n']} DOFs); Brian2 batched {tr['brian2_batched']['median']:.1f} s; one Brian2 run "
         f"per candidate {tr['brian2_sequential_extrapolated']['median']:.0f} s (extrapolated)", "—"),
        ("§4.7 inference 1 s", "273.26 ms ± 16.62 ms per second of motion",
         f"all {n} DOFs at once: reference {1e3 * inf['reference_batched']['median']:.1f} ms, Brian2 batched "
         f"{1e3 * inf['brian2_batched']['median']:.0f} ms, Brian2 one run per DOF "
         f"{1e3 * inf['brian2_sequential_all_dofs']['median']:.0f} ms", "—"),
        ("target: search < 0.1 s", "(project target) one DOF's search < 0.1 s median, one core, reference",
         f"{tg['search_median_below_0.1s']['value_s']:.3f} s", _yes(tg["search_median_below_0.1s"]["reached"])),
        *([("target: default search ≤ 0.25 s", "(project target) the default search of one DOF, 1 s of motion, "
            "one core, median", f"{tg['default_search_median_below_0.25s']['value_s']:.3f} s (paper's search "
            f"{rr['median']:.3f} s, one Brian2 run per candidate "
            f"{tr['brian2_sequential_extrapolated']['median']:.0f} s, same run)",
            _yes(tg["default_search_median_below_0.25s"]["reached"]))]
          if "default_search_median_below_0.25s" in tg else []),
        ("target: inference < 50 ms", "(project target) all DOFs of a character, 1 s, < 50 ms",
         f"{1e3 * tg['inference_all_dofs_below_50ms']['value_s']:.1f} ms ({n} DOFs)",
         _yes(tg["inference_all_dofs_below_50ms"]["reached"])),
        ("target: ≥ 100× sequential Brian2", "(project target) vs one Brian2 run per candidate",
         f"training ×{tg['training_100x_sequential_brian2']['value']:.0f}, inference "
         f"×{tg['inference_100x_sequential_brian2']['value']:.0f}",
         _yes(tg["training_100x_sequential_brian2"]["reached"]) + " (training), "
         + _yes(tg["inference_100x_sequential_brian2"]["reached"]) + " (inference)"),
        ("whole walk, 1 vs 2 workers", "(project benchmark) fit every DOF of the bundled walk",
         f"1 worker {d['whole_walk']['workers']['1']['seconds']:.1f} s, 2 workers "
         f"{d['whole_walk']['workers']['2']['seconds']:.1f} s (×{d['whole_walk']['speedup_2_vs_1']:.2f}), "
         f"{d['whole_walk']['workers']['1']['n_dofs']} DOFs; starting 2 worker processes alone: "
         f"{d['whole_walk'].get('pool_startup_2_workers_s', float('nan')):.1f} s", "—"),
    ]
    return rows


ROWS = {"fig3_step_responses": rows_fig3, "fig6_interpolation": rows_fig6, "fig7_reconstruction": rows_fig7,
        "fig8_transfer_similar": rows_fig8, "fig9_transfer_different": rows_fig9, "fig12_mocap_hand": rows_fig12,
        "realism": rows_realism, "generalisation": rows_generalisation, "transfer_bound": rows_transfer_bound,
        "carry": rows_carry, "carry_probes": rows_carry_probes, "library": rows_library,
        "parity": rows_parity, "timings": rows_timings}


def results_table(out, runs):
    lines = ["| claim | paper's statement | our measurement | holds? |", "|---|---|---|---|"]
    for name, _, _, _ in SCRIPTS:
        run = runs.get(name)
        if run is None:  # not run this time (--only): use the JSON of an earlier run, if any
            run = {"status": "ok" if (out / f"{name}.json").exists() else "not run"}
        d = _load(out, name) if run["status"] == "ok" else None
        link = f"[{name}]({name}.png)" if (out / f"{name}.png").exists() else name
        if d is None:
            lines.append(f"| {link} | | script {run['status']} (see logs/{name}.log) | **not measured** |")
            continue
        try:
            for claim, paper, ours, holds in ROWS[name](d):
                lines.append(f"| {claim} ({link}) | {paper} | {ours} | {holds} |")
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            lines.append(f"| {link} | | JSON not understood ({type(exc).__name__}: {exc}); see {name}.json | ? |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=P.DEFAULT_OUT,
                    help="output folder (default validation/scratch; `make validate` writes validation/out)")
    ap.add_argument("--quick", action="store_true", help="fewer DOFs / cases (for tests)")
    ap.add_argument("--workers", type=int, default=None,
                    help=f"worker processes for fits (default {P.WORKERS}; 1 with --quick, where spawning costs more)")
    ap.add_argument("--only", default=None, help="comma-separated script names to run (default: all)")
    args = ap.parse_args(argv)
    if args.workers is None:
        args.workers = 1 if args.quick else P.WORKERS
    out = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    only = None if args.only is None else set(args.only.split(","))
    runs = {}
    t0 = time.perf_counter()
    for name, full, quick, ours in SCRIPTS:
        if only is not None and name not in only:
            continue
        runs[name] = run_script(name, quick if args.quick else full, out, args.quick, ours, args.workers, print)
    total = time.perf_counter() - t0
    m = P.machine_info()
    failed = [n for n, r in runs.items() if r["status"] == "FAILED"]
    header = [f"# Validation results ({'quick' if args.quick else 'full'} run)", "",
              f"{m['date']} · {m['cpu']} · {m['cores']} cores · {m['platform']} · "
              f"numpy {m['versions']['numpy']} · "
              f"brian2 {m['versions']['brian2']} · snnctl {m['versions']['snnctl']} (code {P.code_version()}) · "
              f"total {total:.0f} s", "",
              "| script | status | seconds |", "|---|---|---|"]
    header += [f"| {n} | {r['status']} | {r['seconds']:.1f} |" for n, r in runs.items()]
    header += [f"| {n} | earlier run | |" for n, *_ in SCRIPTS if n not in runs and (out / f"{n}.json").exists()]
    codes = {}
    for n, *_ in SCRIPTS:
        d = _load(out, n)
        code = ((d or {}).get("settings") or {}).get("code")
        if code:
            codes.setdefault(code, []).append(n)
    if len(codes) > 1:
        header += ["", "**Note:** the scripts ran on different versions of the model/search code (it changed during "
                   "the run): " + "; ".join(f"`{c}`: {', '.join(ns)}" for c, ns in codes.items())]
    text = "\n".join(header) + "\n\n" + results_table(out, runs) + "\n"
    P.atomic_write_text(out / "RESULTS.md", text)
    print(f"run_all: {len(runs) - len(failed)} of {len(runs)} scripts ok in {total:.0f} s; wrote {out / 'RESULTS.md'}")
    if failed:
        print(f"run_all: FAILED: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
