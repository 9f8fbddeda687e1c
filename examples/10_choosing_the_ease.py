"""
Choosing the ease: each DOF's, a pair per direction, or one for the character
=============================================================================

The default drive is an interpolant through the trigger points whose tangents (how fast a DOF leaves a key and
reaches the next, the ``ease``) are fitted on each DOF's motion. ``fit_character(..., ease=...)`` (``snnctl fit
--ease``) chooses them otherwise: ``"directional"`` fits a pair for the rising segments and one for the falling
ones (a joint need not bend the way it straightens), ``"shared"`` one pair for the whole character, and numbers
set them. Below, three leg DOFs of the walk fitted each way: the SNN's ERR next to its drive's alone (the same
interpolant, no network). With a pair per direction the ERR is lowest, but the drive alone does about as well
as the network, which is why it is not the default (docs/model.md, "The drive").
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from snnctl.motion import drive_signal, load_bundled
from snnctl.motion.error import SEARCH_ERROR
from snnctl.search import Execution, SearchSettings, fit_character, make_task

walk = load_bundled("walk")
dofs = ["RightKnee.z", "RightHip.z", "RightAnkle.z"]
fits = {choice: fit_character(walk, SearchSettings.preset("refine", limit=60, ease=choice), dofs=dofs,
                              execution=Execution(workers=1, progress=False))
        for choice in ("own", "directional", "shared")}
for choice, cs in fits.items():
    snn, alone = [], []
    for dof, e in cs.entries.items():
        task = make_task(walk, dof)
        snn.append(e.error)
        alone.append(float(SEARCH_ERROR(task.reference, drive_signal(task.triggers, task.t, "ease", 0.0,
                                                                     e.ease)[None, :])[0]))
    print(f"ease {choice:11s}: SNN mean ERR {np.mean(snn):.4f}, its drive alone {np.mean(alone):.4f}; the knee's "
          f"ease {[round(m, 2) for m in cs.entries['RightKnee.z'].ease]}")

# %%
# The knee's drive with its own pair and with a pair per direction, against the reference.
task = make_task(walk, "RightKnee.z")
fig, ax = plt.subplots(figsize=(8, 3.5))
ax.plot(task.t, task.reference, "k", label="RightKnee.z (reference)")
for choice, color in (("own", "tab:purple"), ("directional", "tab:orange")):
    ease = fits[choice].entries["RightKnee.z"].ease
    ax.plot(task.t, drive_signal(task.triggers, task.t, "ease", 0.0, ease), color=color,
            label=f"drive, ease {choice} {[round(m, 2) for m in ease]}")
ax.plot(task.triggers.times, task.triggers.values, "o", color="red", label="trigger points")
ax.set_xlabel("time (s)")
ax.set_ylabel("angle (rad)")
ax.legend(fontsize=7, loc="best")
fig.tight_layout()
