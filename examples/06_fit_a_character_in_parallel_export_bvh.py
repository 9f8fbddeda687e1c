"""
Fit a character in parallel and export BVH
==========================================

``fit_character`` fits one controller per DOF in worker processes and writes the controller file after each DOF
(an interrupted fit resumes from it); ``reconstruct`` drives the controllers and gives a motion to save as BVH.
"""

from snnctl.motion import load_bundled, write_bvh
from snnctl.search import fit_character, format_table, reconstruct

from _out import out_dir

if __name__ == "__main__":  # worker processes are spawned: keep the work under the main guard
    out = out_dir()
    walk = load_bundled("walk")
    cs = fit_character(walk, dofs=["RightHip.z", "RightKnee.z", "LeftKnee.z"], workers=2,
                       out=out / "walk_controllers.json", progress=False)
    motion, report = reconstruct(cs, walk)
    write_bvh(motion, out / "walk_reconstructed.bvh")
    print(format_table(report))
    print("wrote", out / "walk_controllers.json", "and", out / "walk_reconstructed.bvh")
