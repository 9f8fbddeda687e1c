"""
Fit a character in parallel and export BVH
==========================================

``fit_character`` fits one controller per DOF in worker processes and writes the controller file after each DOF
(an interrupted fit resumes from it); ``reconstruct`` drives the controllers and gives a motion to save as BVH.
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from _out import out_dir
from snnctl.motion import load_bundled, write_bvh
from snnctl.search import Execution, fit_character, format_table, reconstruct

if __name__ == "__main__":  # worker processes are spawned: keep the work under the main guard
    out = out_dir()
    walk = load_bundled("walk")
    cs = fit_character(walk, dofs=["RightHip.z", "RightKnee.z", "LeftKnee.z"], out=out / "walk_controllers.json",
                       execution=Execution(workers=2, progress=False))
    motion, report = reconstruct(cs, walk)
    write_bvh(motion, out / "walk_reconstructed.bvh")
    print(format_table(report))
    print("wrote", out / "walk_controllers.json", "and", out / "walk_reconstructed.bvh")

    # the three reconstructed DOFs against the reference and the cubic spline
    fig, axes = plt.subplots(3, 1, figsize=(8, 6.5), sharex=True)
    for ax, (dof, tr) in zip(axes, report["tracks"].items()):
        row = report["dofs"][dof]
        ax.plot(tr["t"], tr["reference"], "k", lw=2, label="reference")
        ax.plot(tr["t"], tr["cubic"], "b--", lw=1, label=f"cubic, ERR {row['cubic']:.3f}")
        ax.plot(tr["t"], tr["snn"], color="tab:red", label=f"SNN, ERR {row['snn']:.3f}")
        ax.set_ylabel(f"{dof}\n(rad)")
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, frameon=False)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title("walk reconstructed by controllers fitted in two worker processes")
    fig.tight_layout()
