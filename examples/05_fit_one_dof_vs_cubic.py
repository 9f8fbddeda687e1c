"""
Fit one DOF and compare with cubic interpolation
================================================

Algorithm 2 searches the genome whose controller best follows the DOF between its triggers; cubic, PCHIP and
linear interpolation through the same triggers are the baselines (Fig. 6).
"""

from snnctl.motion import cubic, linear, pchip
from snnctl.motion import load_bundled
from snnctl.search import fit_dof, make_task, track_error

task = make_task(load_bundled("walk"), "RightKnee.z")
result = fit_dof(task)  # eps 0.08, at most 270 genomes
print(f"best genome {result.genome}: ERR {result.error:.3f} after {result.n_evaluated} genomes ({result.stopped})")
for name, fn in (("cubic", cubic), ("pchip", pchip), ("linear", linear)):
    print(f"{name:6s} ERR {float(track_error(task.reference, fn(task.triggers, task.t))):.3f}")
print(result.word)
