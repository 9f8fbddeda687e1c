"""Writing a reconstruction report: JSON numbers, a Markdown table, plots of the best and worst DOFs."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np

from snnctl._io import atomic_write_bytes, atomic_write_text

__all__ = ["write_report", "format_table"]


def format_table(report):
    """The per-DOF table as text (degrees-free: ERR is relative to each DOF's range)."""
    joints = report.get("joints", {})
    lines = [f"{'DOF':<24} {'SNN':>7} {'cubic':>7} {'pchip':>7} {'linear':>7} {'lag SNN':>8} {'lag cubic':>9} "
             f"{'joint rot':>9} {'triggers':>8}"]
    for dof, r in sorted(report["dofs"].items(), key=lambda kv: kv[1]["snn"]):
        rot = joints.get(dof.rsplit(".", 1)[0], {}).get("rotation_error_deg")
        rot = f"{rot:8.2f}°" if rot is not None else f"{'':9}"
        lines.append(f"{dof:<24} {r['snn']:7.4f} {r['cubic']:7.4f} {r['pchip']:7.4f} {r['linear']:7.4f} "
                     f"{r['lag_snn'] * 1e3:6.0f}ms {r['lag_cubic'] * 1e3:7.0f}ms {rot} {r.get('triggers', ''):>8}")
    for dof, why in report.get("skipped", {}).items():
        lines.append(f"{dof:<24} skipped: {why}")
    if report.get("uncontrolled"):
        lines.append(f"no controller (kept as in the motion): {', '.join(report['uncontrolled'])}")
    return "\n".join(lines)


def summary_line(report):
    s = report["summary"]
    return (f"{report['motion']} with controllers fitted on {report['fitted_on']}: {s['n_dofs']} DOFs, mean ERR "
            f"SNN {s['mean_snn']:.4f} vs cubic {s['mean_cubic']:.4f}, pchip {s['mean_pchip']:.4f}, linear "
            f"{s['mean_linear']:.4f}; SNN beats cubic on {s['snn_beats_cubic']}/{s['n_dofs']} DOFs"
            + (f"; mean joint rotation error {s['mean_rotation_error_deg']:.2f}°, joint position error "
               + (f"{s['mean_position_error_cm']:.2f} cm" if "mean_position_error_cm" in s
                  else f"{s['mean_position_error']:.4g} (file units)") if "mean_rotation_error_deg" in s else "")
            + (f"; {s['n_skipped']} DOFs skipped" if s.get("n_skipped") else "")
            + (f", {s['n_uncontrolled']} without a controller" if s.get("n_uncontrolled") else ""))


def _plot(report, dofs, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(dofs), 1, figsize=(8, 2.2 * len(dofs)), squeeze=False)
    for ax, dof in zip(axes[:, 0], dofs):
        tr = report["tracks"][dof]
        t = tr["t"]
        ax.plot(t, np.degrees(tr["reference"]), color="#1f77b4", lw=2, label="reference")
        ax.step(t, np.degrees(tr["target"]), where="post", color="#e5ae38", lw=1, label="target")
        ax.plot(t, np.degrees(tr["cubic"]), color="0.5", lw=1, ls="--", label="cubic")
        ax.plot(t, np.degrees(tr["snn"]), color="#2ca02c", lw=1.5, label="SNN")
        trg = tr["triggers"]
        ax.plot(trg.times, np.degrees(trg.values), "o", color="#d62728", ms=4, label="triggers")
        r = report["dofs"][dof]
        rot = report.get("joints", {}).get(dof.rsplit(".", 1)[0], {}).get("rotation_error_deg")
        ax.set_title(f"{dof}: ERR SNN {r['snn']:.3f}, cubic {r['cubic']:.3f}"
                     + (f"; joint rotation error {rot:.2f}°" if rot is not None else ""), fontsize=9)
        ax.set_ylabel("deg")
    axes[0, 0].legend(fontsize=7, ncol=5, loc="upper right")
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()


def write_report(report, directory, *, n_plot=3):
    """Write ``report.json``, ``report.md``, ``best.png`` and ``worst.png`` into ``directory``."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    numbers = {k: v for k, v in report.items() if k != "tracks"}
    atomic_write_text(d / "report.json", json.dumps(numbers, indent=1) + "\n")
    atomic_write_text(d / "report.md", f"# Reconstruction of {report['motion']}\n\n{summary_line(report)}\n\n"
                      "```\n" + format_table(report) + "\n```\n")
    order = sorted(report["dofs"], key=lambda k: report["dofs"][k]["snn"])
    n = min(n_plot, len(order))
    atomic_write_bytes(d / "best.png", _plot(report, order[:n], f"{report['motion']}: best DOFs"))
    atomic_write_bytes(d / "worst.png", _plot(report, order[::-1][:n], f"{report['motion']}: worst DOFs"))
    return d
