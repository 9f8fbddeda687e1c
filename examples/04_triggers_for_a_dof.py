"""
Trigger points of one DOF
=========================

Algorithm 1: a trigger wherever the angle's derivative changes sign; between two triggers the controller's
target is the angle at the next one (a staircase). snnctl's default drive is an interpolant through the same
triggers whose two tangents (how fast the DOF leaves a key and reaches the next) are fitted on the DOF's own
motion, read 30 ms ahead (snnctl.motion.drive), which also tells the controller *when* to arrive.
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from _out import out_dir
from snnctl.motion import find_triggers, load_bundled
from snnctl.search import make_task, with_drive

walk = load_bundled("walk")
tr = find_triggers(walk.times, walk.dof("RightKnee.z"))
print(f"{len(tr)} triggers at", [round(float(t), 3) for t in tr.times])

task = make_task(walk, "RightKnee.z")  # the same triggers and the drive on a 1 ms grid
staircase = with_drive(task, "staircase", 0.0)
print("the knee's ease (leaving, reaching a key, in units of the segment's mean speed):",
      [round(m, 2) for m in task.ease])
fig, ax = plt.subplots(figsize=(8, 3.5))
ax.plot(task.t, task.reference, "k", label="RightKnee.z (reference)")
ax.plot(task.t, staircase.target, color="goldenrod", label="target staircase (Algorithm 1)")
ax.plot(task.t, task.target, color="tab:purple", label="drive (eased, 30 ms ahead)")
ax.plot(task.triggers.times, task.triggers.values, "o", color="red", label="trigger points")
ax.set_xlabel("time (s)")
ax.set_ylabel("angle (rad)")
ax.set_title("Algorithm 1 on the walk's right knee")
ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, frameon=False)
fig.tight_layout()
path = out_dir() / "triggers.png"
fig.savefig(path, dpi=100)
print("wrote", path)
