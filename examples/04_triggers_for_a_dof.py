"""
Trigger points of one DOF
=========================

Algorithm 1: a trigger wherever the angle's derivative changes sign; between two triggers the controller's
target is the angle at the next one (a staircase).
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from snnctl.motion import find_triggers, load_bundled
from snnctl.search import make_task

from _out import out_dir

walk = load_bundled("walk")
tr = find_triggers(walk.times, walk.dof("RightKnee.z"))
print(f"{len(tr)} triggers at", [round(float(t), 3) for t in tr.times])

task = make_task(walk, "RightKnee.z")  # the same triggers and the target staircase on a 1 ms grid
fig, ax = plt.subplots(figsize=(7, 3))
ax.plot(task.t, task.reference, "k", label="RightKnee.z")
ax.plot(task.t, task.target, color="goldenrod", label="target")
ax.plot(task.triggers.times, task.triggers.values, "o", color="red", label="triggers")
ax.legend()
path = out_dir() / "triggers.png"
fig.savefig(path)
print("wrote", path)
