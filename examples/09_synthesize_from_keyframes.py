"""
Synthesize a motion from six keyframes
======================================

What an animator does first: pose a few joints at a few times and let the controllers make the in-betweens.
Each keyed DOF's keyframes are its trigger points; its fitted controller follows its own drive through them
(by default the eased interpolant with the controller's own two tangents, read a few tens of milliseconds ahead;
for a controller fitted with Algorithm 1's staircase, between two keyframes the value of the next one), with its
own scale, gain and speed. DOFs
without keyframes keep the rest pose. The same runs on the command line as
``snnctl synthesize walk.json keys.csv -o keys.bvh --report report/``.
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import snnctl
from _out import out_dir
from snnctl.motion import load_bundled
from snnctl.motion.load import save_motion
from snnctl.search import SEARCH_PRESETS, ControllerSet, save_controllers
from snnctl.search.synthesize import read_keyframes, synthesize

out = out_dir()
walk = load_bundled("walk")

# %%
# Four controllers, fitted quickly on the bundled walk (a short search: ``limit=40`` genomes each).
quick = SEARCH_PRESETS["refine"].replace(limit=40)
ctls = {d: snnctl.Controller.fit(walk, d, quick) for d in ("RightKnee.z", "LeftKnee.z", "RightHip.z", "LeftHip.z")}
for ctl in ctls.values():
    print(ctl, f"ERR {ctl.error:.3f}")
cs = ControllerSet({d: c.to_entry() for d, c in ctls.items()}, motion="walk", duration=walk.duration)
save_controllers(out / "walk_legs.json", cs)

# %%
# Six keyframes (degrees): the right leg steps, the left knee bends once.
keys_csv = out / "keys.csv"
keys_csv.write_text("time,dof,value\n"
                    "0.3,RightHip.z,30\n0.3,RightKnee.z,-60\n0.7,RightKnee.z,-5\n0.9,RightHip.z,0\n"
                    "0.5,LeftKnee.z,-35\n1.0,LeftKnee.z,0\n")
keys = read_keyframes(keys_csv, units="deg")
motion, report = synthesize(cs, keys, walk)
save_motion(motion, out / "keys.bvh")
for dof, row in report["dofs"].items():
    print(f"{dof:12s} {row['n_keyframes']} keyframes, mean |θ - key| {row['keyframe_error_deg']:.1f}°")
print(f"wrote {out / 'keys.bvh'}: {motion.n_frames} frames, {len(report['rest'])} DOFs at rest")

# %%
# The in-betweens: each keyed DOF's drive, the controller's θ and the keyframes.
fig, axes = plt.subplots(len(keys), 1, figsize=(8, 6), sharex=True)
for ax, (dof, tr) in zip(axes, sorted(report["tracks"].items())):
    ax.plot(tr["t"], np.degrees(tr["target"]), color="0.6", label="drive θd")
    ax.plot(tr["t"], np.degrees(tr["snn"]), color="tab:red", lw=1.5, label="SNN controller")
    ax.plot(tr["key_times"], np.degrees(tr["key_values"]), "o", color="k", ms=5, label="keyframes")
    ax.set_ylabel(f"{dof}\n(°)", fontsize=9)
axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
axes[-1].set_xlabel("time (s)")
axes[0].set_title("A motion from six keyframes: the controllers make the in-betweens")
fig.tight_layout()
fig.savefig(out / "keyframes.png", dpi=100)
