"""
Fit one DOF and compare with cubic interpolation
================================================

Algorithm 2 searches the genome whose controller best follows the DOF between its triggers; cubic, PCHIP and
linear interpolation through the same triggers are the baselines (Fig. 6).
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from snnctl.motion import cubic, linear, load_bundled, pchip
from snnctl.motion.error import err_mean
from snnctl.search import fit_dof, make_task, with_drive

task = make_task(load_bundled("walk"), "RightKnee.z")
result = fit_dof(task)  # eps 0.08, at most 270 genomes
print(f"best genome {result.genome}: ERR {result.error:.3f} after {result.n_evaluated} genomes ({result.stopped})")
for name, fn in (("cubic", cubic), ("pchip", pchip), ("linear", linear)):
    print(f"{name:6s} ERR {float(err_mean(task.reference, fn(task.triggers, task.t))):.3f}")
print(result.word)

# %%
# The fitted controller's θ next to the cubic spline through the same trigger points.
spline = cubic(task.triggers, task.t)
fig, ax = plt.subplots(figsize=(8, 3.5))
ax.plot(task.t, task.reference, "k", lw=2, label="reference")
drive = with_drive(task, result.drive, result.lead).target  # the lead the search chose for this DOF
ax.plot(task.t, drive, color="goldenrod", lw=1, label=f"drive θd ({result.drive}, {1e3 * result.lead:.0f} ms ahead)")
ax.plot(task.t, spline, "b--", label=f"cubic, ERR {float(err_mean(task.reference, spline)):.3f}")
ax.plot(task.t, result.theta, color="tab:red", label=f"SNN {list(result.genome)}, ERR {result.error:.3f}")
ax.plot(task.triggers.times, task.triggers.values, "o", color="red", ms=4, label="trigger points")
ax.set_xlabel("time (s)")
ax.set_ylabel("angle (rad)")
ax.set_title("RightKnee.z of the walk: Algorithm 2 against cubic interpolation")
ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, frameon=False)
fig.tight_layout()
