"""
Transfer controllers to another motion
======================================

Controllers fitted on walking drive a turning walk (§4.3): the triggers are recomputed on the new motion and the
same networks follow them.
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from snnctl.motion import load_bundled
from snnctl.search import Execution, fit_character, reconstruct

dofs = ["RightKnee.z", "LeftKnee.z"]
cs = fit_character(load_bundled("walk"), dofs=dofs, execution=Execution(workers=1, progress=False))
reports = {}
for name in ("walk", "turn_left0"):
    _, reports[name] = reconstruct(cs, load_bundled(name))
    for d, row in reports[name]["dofs"].items():
        print(f"{name:10s} {d:12s} SNN ERR {row['snn']:.3f}  cubic {row['cubic']:.3f}  "
              f"lag {1e3 * row['lag_snn']:+.0f} ms")

# %%
# The walk's knee controllers on the turning walk: the reference of the new motion and the SNN driven by its
# triggers.
fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
for ax, dof in zip(axes, dofs):
    tr, row = reports["turn_left0"]["tracks"][dof], reports["turn_left0"]["dofs"][dof]
    ax.plot(tr["t"], tr["reference"], "k", lw=2, label="turn_left0 (reference)")
    ax.plot(tr["t"], tr["snn"], color="tab:red", label=f"walk's controller, ERR {row['snn']:.3f}")
    ax.plot(tr["triggers"].times, tr["triggers"].values, "o", color="red", ms=3, label="trigger points")
    ax.set_ylabel(f"{dof}\n(rad)")
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, frameon=False)
axes[-1].set_xlabel("time (s)")
axes[0].set_title("transfer: controllers fitted on the walk drive a turning walk")
fig.tight_layout()
