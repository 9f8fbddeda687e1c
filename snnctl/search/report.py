"""Writing a reconstruction report: JSON numbers, a Markdown table, plots of the best and worst DOFs.

The summary compares the SNN with every baseline (:data:`snnctl.motion.baselines.BASELINES`) on every measure
of :data:`snnctl.search.reconstruct.REPORT_MEASURES`: ERR (position) and the realism measures of
:mod:`snnctl.motion.realism` (velocity error, peak-velocity timing error, SPARC distance from the reference) —
each with its mean, its median (one cubic blow-up can dominate a mean) and on how many DOFs the SNN is better.
A second table and summary put the SNN next to every yardstick through the same trigger points
(:data:`snnctl.search.reconstruct.YARDSTICKS`): the drive it follows alone (lead 0), the baselines, the
auto-clamped Bezier and minimum jerk, by ERR and by the velocity error of
:func:`snnctl.search.reconstruct.velocity_rms_error`, and say in words how often linear interpolation would have
been better and how often the network beats its own drive.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from snnctl._docs import guide_reference
from snnctl._io import atomic_write_bytes, atomic_write_text, figure_bytes
from snnctl._types import StrPath
from snnctl.motion.baselines import BASELINES
from snnctl.motion.realism import velocity
from snnctl.search.reconstruct import METHODS, REPORT_MEASURES, YARDSTICKS

__all__ = ["write_report", "format_table", "summary_line", "summary_table", "yardstick_table", "yardstick_summary",
           "MEASURE_LABELS"]

MEASURE_LABELS = {"err": "ERR (position)", "velocity_error": "velocity error",
                  "peak_timing_error": "peak-speed timing", "sparc_error": "SPARC distance"}
"""How each summarised measure is named in the report."""

_NAMES = {"snn": "SNN", "cubic": "cubic", "pchip": "PCHIP", "linear": "linear", "drive_alone": "drive alone",
          "bezier": "Bezier", "min_jerk": "min jerk"}
_COLORS = {"reference": "#1f77b4", "target": "#e5ae38", "snn": "#2ca02c", "cubic": "0.45", "pchip": "#9467bd",
           "linear": "#ff7f0e", "triggers": "#d62728"}
_STYLES = {"cubic": "--", "pchip": "-.", "linear": ":"}


def format_table(report: dict[str, Any]) -> str:
    """The per-DOF table as text: ERR (relative to each DOF's range) and velocity error per method, lags, the
    joint's geodesic rotation error and the trigger detector used."""
    joints = report.get("joints", {})
    head = f"{'DOF':<24}" + "".join(f"{_NAMES[m]:>7}" for m in METHODS) + " |" + \
        "".join(f"{'v ' + _NAMES[m]:>9}" for m in METHODS) + f" {'lag SNN':>8} {'lag cubic':>9}" + \
        f" {'joint rot':>9} {'triggers':>8}"
    lines = [f"{'':<24}{'ERR':^{7 * len(METHODS)}} |{'velocity error':^{9 * len(METHODS)}}", head]
    for dof, r in sorted(report["dofs"].items(), key=lambda kv: kv[1]["snn"]):
        rot = joints.get(dof.rsplit(".", 1)[0], {}).get("rotation_error_deg")
        rot = f"{rot:8.2f}°" if rot is not None else f"{'':9}"
        lines.append(f"{dof:<24}" + "".join(f"{r[m]:7.4f}" for m in METHODS) + " |"
                     + "".join(f"{r.get(f'velocity_error_{m}', np.nan):9.3f}" for m in METHODS)
                     + f" {r['lag_snn'] * 1e3:6.0f}ms {r['lag_cubic'] * 1e3:7.0f}ms {rot} {r.get('triggers', ''):>8}")
    for dof, why in report.get("skipped", {}).items():
        lines.append(f"{dof:<24} skipped: {why}")
    if report.get("uncontrolled"):
        lines.append(f"no controller (kept as in the motion): {', '.join(report['uncontrolled'])}")
    more = yardstick_table(report)
    return "\n".join(lines) + ("\n\n" + more if more else "")


def _has_yardsticks(report):
    return bool(report["dofs"]) and all(m in r for r in report["dofs"].values() for m in YARDSTICKS)


def yardstick_table(report: dict[str, Any]) -> str:
    """Per DOF: the SNN's ERR next to every yardstick's (``*``: better than the SNN there), then the velocity
    error (RMS over the reference velocity's range) of the SNN and of linear interpolation; ``""`` for a report
    without the yardsticks."""
    if not _has_yardsticks(report):
        return ""
    cols = ("snn", *YARDSTICKS)
    lines = [f"{'':<24}{'ERR (* better than the SNN)':^{12 * len(cols)}}|{'velocity RMS / range':^22}",
             f"{'DOF':<24}" + "".join(f"{_NAMES[m]:>11} " for m in cols) + f"|{'SNN':>10}{'linear':>12}"]
    for dof, r in sorted(report["dofs"].items(), key=lambda kv: kv[1]["snn"]):
        cells = [f"{r['snn']:11.4f} "] + [f"{r[m]:11.4f}{'*' if r[m] < r['snn'] else ' '}" for m in YARDSTICKS]
        lines.append(f"{dof:<24}" + "".join(cells) + f"|{r.get('velocity_rms_error_snn', np.nan):10.3f}"
                     f"{r.get('velocity_rms_error_linear', np.nan):12.3f}")
    return "\n".join(lines)


def yardstick_summary(report: dict[str, Any]) -> str:
    """The SNN against every yardstick, pooled over the report's DOFs: two sentences (linear, the drive), then
    per yardstick the win counts, means, medians and median paired difference of ERR and the velocity win counts;
    ``""`` for a report without the yardsticks."""
    y = report["summary"].get("yardsticks")
    if not y:
        return ""
    e, v = y["err"], y["velocity_rms_error"]
    n = e["n"]
    lines = [f"linear through the same keys would have been better on {e['others_beat']['linear']} of {n} DOFs",
             f"the network beats the drive it follows (alone, lead 0) on {e['snn_beats']['drive_alone']} of {n} DOFs"
             + (f": on this motion it does not earn its place (the drive alone, the eased interpolant through the "
                f"same keys, is closer to the reference on {e['others_beat']['drive_alone']} of {n})"
                if 2 * e["snn_beats"]["drive_alone"] < n else ""),
             f"  {'SNN against':<14}{'SNN better':>14}{'it better':>14}{'mean ERR':>10}{'median':>9}"
             f"{'median SNN − it':>17}   velocity RMS: SNN better",
             f"  {'(the SNN)':<14}{'':>28}{_num4(e['mean']['snn']):>10}{_num4(e['median']['snn']):>9}"]
    for m in YARDSTICKS:
        d = e["median_difference"][m]
        lines.append(f"  {_NAMES[m]:<14}{e['snn_beats'][m]:>7} of {n:<4}{e['others_beat'][m]:>7} of {n:<4}"
                     f"{_num4(e['mean'][m]):>10}{_num4(e['median'][m]):>9}"
                     f"{'n/a' if d is None else f'{d:+.4f}':>17}   {v['snn_beats'][m]} of {v['n']}")
    return "\n".join(lines)


def _num(x):
    return "  n/a" if x is None else f"{x:.3f}"


def _num4(x):
    return "n/a" if x is None else f"{x:.4f}"


def summary_table(report: dict[str, Any]) -> str:
    """Per measure: mean / median of each method and the SNN's win counts against each baseline."""
    s = report["summary"]
    lines = [f"  {'measure':<18}" + "".join(f"{_NAMES[m] + ' mean/median':>20}" for m in METHODS)
             + "   SNN better than " + " / ".join(_NAMES[b] for b in BASELINES)]
    for measure in REPORT_MEASURES:
        e = s["measures"][measure]
        wins = " / ".join(f"{e['snn_beats'][b]}" for b in BASELINES)
        lines.append(f"  {MEASURE_LABELS[measure]:<18}"
                     + "".join(f"{_num(e['mean'][m]) + '/' + _num(e['median'][m]):>20}" for m in METHODS)
                     + f"   {wins} of {e['n']} DOFs")
    return "\n".join(lines)


def summary_line(report: dict[str, Any]) -> str:
    """The summary printed by ``snnctl reconstruct`` and ``snnctl demo``: a headline, then one line per measure."""
    s = report["summary"]
    n = s["n_dofs"]
    wins = ", ".join(f"{_NAMES[b]} on {s[f'snn_beats_{b}']}/{n}" for b in BASELINES if b != "cubic")
    how = report.get("fitted_with") or {}
    made = (f" (search {how.get('search')}, ease {how.get('ease')})" if how.get("search") else "")
    head = (f"{report['motion']} with controllers fitted on {report['fitted_on']}{made}: {n} DOFs, mean ERR SNN "
            f"{s['mean_snn']:.4f} (median {s['median_snn']:.4f}) vs "
            + ", ".join(f"{_NAMES[b]} {s[f'mean_{b}']:.4f} ({s[f'median_{b}']:.4f})" for b in BASELINES)
            + f"; SNN beats cubic on {s['snn_beats_cubic']}/{n} DOFs, {wins}"
            + (f"; mean joint rotation error {s['mean_rotation_error_deg']:.2f}°, joint position error "
               + (f"{s['mean_position_error_cm']:.2f} cm" if "mean_position_error_cm" in s
                  else f"{s['mean_position_error']:.4g} (file units)") if "mean_rotation_error_deg" in s else "")
            + (f"; {s['n_skipped']} DOFs skipped" if s.get("n_skipped") else "")
            + (f", {s['n_uncontrolled']} without a controller" if s.get("n_uncontrolled") else ""))
    more = yardstick_summary(report)
    return head + "\n" + summary_table(report) + ("\n" + more if more else "")


def _figure(report, dofs, title):
    """The best/worst figure: per DOF, angles (left) and velocities (right) of the reference and every method."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 2.3 * len(dofs) + 0.8))
    axes = fig.subplots(len(dofs), 2, squeeze=False, gridspec_kw={"width_ratios": (3, 2)})
    smoothing = report.get("smoothing_s", 0.01)
    for (ax, axv), dof in zip(axes, dofs):
        tr = report["tracks"][dof]
        t = tr["t"]
        dt = float(t[1] - t[0])
        ax.plot(t, np.degrees(tr["reference"]), color=_COLORS["reference"], lw=2.2, label="reference")
        ax.step(t, np.degrees(tr["target"]), where="post", color=_COLORS["target"], lw=1, label="target")
        for b in BASELINES:
            ax.plot(t, np.degrees(tr[b]), color=_COLORS[b], lw=1, ls=_STYLES.get(b, "--"), label=_NAMES[b])
        ax.plot(t, np.degrees(tr["snn"]), color=_COLORS["snn"], lw=1.5, label="SNN")
        trg = tr["triggers"]
        ax.plot(trg.times, np.degrees(trg.values), "o", color=_COLORS["triggers"], ms=4, label="triggers")
        r = report["dofs"][dof]
        ax.set_title(f"{dof}: ERR " + ", ".join(f"{_NAMES[m]} {r[m]:.3f}" for m in METHODS), fontsize=9)
        ax.set_ylabel("deg")
        for m in ("reference", *BASELINES, "snn"):
            axv.plot(t, np.degrees(velocity(tr[m], dt, smoothing=smoothing)), color=_COLORS[m],
                     lw=2.2 if m == "reference" else 1.5 if m == "snn" else 1, ls=_STYLES.get(m, "-"))
        axv.set_title("velocity error " + ", ".join(f"{_NAMES[m]} {r.get(f'velocity_error_{m}', np.nan):.2f}"
                                                  for m in METHODS), fontsize=9)
        axv.set_ylabel("deg/s")
    axes[-1, 0].set_xlabel("time (s)")
    axes[-1, 1].set_xlabel(f"time (s); velocity smoothed with a Gaussian of σ = {1e3 * smoothing:.1f} ms")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    # the legend sits in its own strip above the plots, so it never covers a track
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 1.0 - 0.35 / fig.get_figheight()))
    fig.suptitle(title, fontsize=10, y=1.0 - 0.05 / fig.get_figheight())
    fig.tight_layout(rect=(0, 0, 1, 1.0 - 0.7 / fig.get_figheight()))
    return fig


def _plot(report, dofs, title):
    return figure_bytes(_figure(report, dofs, title), dpi=100)


def write_report(report: dict[str, Any], directory: StrPath, *, n_plot: int = 3) -> Path:
    """Write ``report.json``, ``report.md``, ``best.png`` and ``worst.png`` into ``directory``."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    numbers = {k: v for k, v in report.items() if k != "tracks"}
    atomic_write_text(d / "report.json", json.dumps(numbers, indent=1) + "\n")
    sigma = report.get("smoothing_s")
    note = ("Lower is better for every measure. ERR is the per-sample mean of Eq. 5 (relative to each DOF's "
            "range); velocity error is mean|v − v_ref| / mean|v_ref|; peak-speed timing is the mean distance, as a "
            "fraction of each trigger segment, between where the speed peaks in the reference and in the "
            "reconstruction; SPARC distance is the mean |SPARC − SPARC_ref| of the segments' speed profiles "
            "(spectral arc length, Balasubramanian et al. 2015)"
            + (f"; velocities are smoothed with a Gaussian of σ = {1e3 * sigma:.1f} ms" if sigma else "")
            + f". See {guide_reference('motion')}, section Realism"
            + ". The second table puts the SNN next to everything else through the same "
            "trigger points: its drive alone (the signal it follows, with its own ease, read without its lead), "
            "natural cubic, PCHIP, linear, the auto-clamped Bezier (Blender's Auto Clamped F-curve handles) and "
            "minimum jerk; velocity RMS / range is the RMS of v − v_ref over the range of v_ref.")
    atomic_write_text(d / "report.md", f"# Reconstruction of {report['motion']}\n\n```\n{summary_line(report)}\n```\n\n"
                      f"{note}\n\n```\n" + format_table(report) + "\n```\n")
    order = sorted(report["dofs"], key=lambda k: report["dofs"][k]["snn"])
    n = min(n_plot, len(order))
    atomic_write_bytes(d / "best.png", _plot(report, order[:n], f"{report['motion']}: best DOFs"))
    atomic_write_bytes(d / "worst.png", _plot(report, order[::-1][:n], f"{report['motion']}: worst DOFs"))
    return d
