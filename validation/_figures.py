"""Plotting helpers shared by the validation scripts: forward kinematics and stick figures."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

COLORS = {"reference": "k", "snn": "tab:red", "cubic": "tab:blue", "pchip": "tab:green",
          "linear": "tab:orange", "target": "goldenrod", "transfer": "tab:purple"}
METHODS = ("snn", "cubic", "pchip", "linear")


def forward_kinematics(motion, frame, *, root=True):
    """World positions ``{joint: (3,)}`` of every joint of ``motion`` at frame index ``frame``.

    Each joint's local rotation is ``Rotation.from_euler(order, angles)`` with its intrinsic BVH order; the
    offset of a joint is expressed in its parent's frame.
    """
    angles = motion.angles[frame]
    idx = {d: i for i, d in enumerate(motion.dof_names)}
    pos, rot = {}, {}
    for j in motion.skeleton.joints:
        order = j.rotation_order
        if order:
            vals = [angles[idx[f"{j.name}.{c.lower()}"]] for c in order]
            local = Rotation.from_euler(order, vals)
        else:
            local = Rotation.identity()
        if j.parent is None:
            base = motion.root_positions[frame] if root else np.zeros(3)
            pos[j.name] = np.asarray(base, float) + np.asarray(j.offset)
            rot[j.name] = local
        else:
            pos[j.name] = pos[j.parent] + rot[j.parent].apply(j.offset)
            rot[j.name] = rot[j.parent] * local
    return pos


def draw_stick(ax, motion, pos, *, axes=(0, 1), color="k", joints=None, lw=2.0, alpha=1.0, label=None):
    """Draw the bones (parent → child) of ``pos`` projected on ``axes`` (default x, y: a side view)."""
    a, b = axes
    first = True
    for j in motion.skeleton.joints:
        if j.parent is None or (joints is not None and (j.name not in joints or j.parent not in joints)):
            continue
        p, q = pos[j.parent], pos[j.name]
        ax.plot([p[a], q[a]], [p[b], q[b]], "-", color=color, lw=lw, alpha=alpha,
                label=label if first else None, solid_capstyle="round")
        first = False


def frame_at(motion, t):
    """Index of the frame of ``motion`` nearest to time ``t`` (seconds from the clip's start)."""
    return int(np.argmin(np.abs(motion.times - motion.times[0] - t)))


def pose_strip(axes_row, ref, rec, times, *, center=None, axes=(0, 1), title=""):
    """One row of panels: reference (black) and reconstruction (red) overlaid at each time of ``times``."""
    for ax, t in zip(axes_row, times):
        k = frame_at(ref, t)
        pr, pc = forward_kinematics(ref, k), forward_kinematics(rec, k)
        c = pr[center] if center else np.zeros(3)
        pr = {n: v - c for n, v in pr.items()}
        pc = {n: v - c for n, v in pc.items()}
        draw_stick(ax, ref, pr, axes=axes, color="k", label="reference")
        draw_stick(ax, rec, pc, axes=axes, color=COLORS["snn"], alpha=0.75, label="SNN")
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"{title} t = {ref.times[k] - ref.times[0]:.2f} s", fontsize=8)


def plot_track(ax, track, methods=("snn",), *, label="", deg=True):
    """Reference, target staircase, triggers and the chosen reconstructions of one DOF."""
    s = 180 / np.pi if deg else 1.0
    t = track["t"]
    ax.plot(t, track["reference"] * s, color=COLORS["reference"], lw=1.6, label="reference")
    ax.plot(t, track["target"] * s, color=COLORS["target"], lw=0.8, label="target")
    for m in methods:
        ax.plot(t, track[m] * s, color=COLORS[m], lw=1.2, label="SNN" if m == "snn" else m)
    tr = track["triggers"]
    ax.plot(tr.times, np.asarray(tr.values) * s, "o", color="red", ms=3, label="triggers")
    ax.set_title(label, fontsize=9)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("angle (deg)" if deg else "angle (rad)")


__all__ = ["plt", "COLORS", "METHODS", "forward_kinematics", "draw_stick", "frame_at", "pose_strip",
           "plot_track"]
