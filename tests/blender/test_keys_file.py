"""The key file reconstruct writes beside its motion: the trigger points, the controller file, a keyframe table."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from snnctl.motion import load_bundled
from snnctl.search import ControllerEntry, ControllerSet, save_controllers
from snnctl.search.synthesize import read_keyframes

ROOT = Path(__file__).resolve().parents[2]
WORD = "net theta_d -> theta { bus + { ff eN => syn MN[20] } bus - { ff eN => syn MN[20] } }"


def test_reconstruct_writes_the_trigger_points_beside_the_motion(tmp_path):
    walk = load_bundled("walk")
    times, values = [0.0, 0.4, walk.duration], [0.1, -0.5, 0.2]
    e = ControllerEntry("RightKnee.z", WORD, None, None, tuple(times), tuple(values), scale=1.0)
    (tmp_path / "ctl").mkdir()
    save_controllers(tmp_path / "ctl" / "walk.json", ControllerSet({"RightKnee.z": e}, motion="walk",
                                                                    duration=walk.duration))
    proc = subprocess.run([sys.executable, "-m", "snnctl", "reconstruct", "ctl/walk.json", "walk", "-o",
                           "out/rec.bvh"], cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert proc.returncode == 0, proc.stderr
    data = json.loads((tmp_path / "out" / "rec.keys.json").read_text())
    assert data["format"] == "snnctl-keys" and data["motion"] == "rec.bvh"
    assert (tmp_path / "out" / data["controllers"]).resolve() == (tmp_path / "ctl" / "walk.json").resolve()
    assert data["fps"] == walk.fps and data["units"] == "rad"
    keys = read_keyframes(tmp_path / "out" / "rec.keys.json", units="rad")
    np.testing.assert_allclose(keys["RightKnee.z"][0], times, atol=1e-9)
    np.testing.assert_allclose(keys["RightKnee.z"][1], values, atol=1e-9)
