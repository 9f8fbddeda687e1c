"""
Transfer controllers to another motion
======================================

Controllers fitted on walking drive a turning walk (§4.3): the triggers are recomputed on the new motion and the
same networks follow them.
"""

from snnctl.motion import load_bundled
from snnctl.search import fit_character, reconstruct

dofs = ["RightKnee.z", "LeftKnee.z"]
cs = fit_character(load_bundled("walk"), dofs=dofs, workers=1, progress=False)
for name in ("walk", "turn_left0"):
    _, report = reconstruct(cs, load_bundled(name))
    for d, row in report["dofs"].items():
        print(f"{name:10s} {d:12s} SNN ERR {row['snn']:.3f}  cubic {row['cubic']:.3f}  "
              f"lag {1e3 * row['lag_snn']:+.0f} ms")
