"""The Blender add-on in Blender itself (bpy 4.5, headless): install the zip `make blender-addon` builds, import a
reconstruction with its trigger points as keys, move a key, regenerate the in-betweens with snnctl's engine.

The script ``addon_session.py`` runs in the Python named by ``SNNCTL_BPY_PYTHON`` (``.ci/run`` makes it); snnctl
reaches Blender's Python the documented way, through the add-on's "snnctl path" preference naming this venv's
site-packages (and ``PYTHONPATH`` naming this checkout, so the snnctl under test is this one). The figure of
the F-curves read back from Blender is written to ``$SNNCTL_DOCS_IMAGES`` when set (docs/blender.md's figure).
"""

import json
import math
import os
import shutil
import site
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = Path(__file__).with_name("addon_session.py")
DOF = "RightKnee.z"
KEY_INDEX, FRAME_SHIFT, VALUE_SHIFT = 2, 2.0, math.radians(20.0)

pytestmark = pytest.mark.slow


def _snnctl(*args, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    subprocess.run([sys.executable, "-m", "snnctl", *args], cwd=cwd, env=env, check=True, capture_output=True,
                   text=True, timeout=600)


def _blender(bpy_python, tmp_path, *args, snnctl_path, library=False):
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "blender-user"))
    env.pop("PYTHONPATH", None)
    if snnctl_path:
        env["PYTHONPATH"] = str(ROOT)
    proc = subprocess.run([bpy_python, str(SCRIPT), *map(str, args), snnctl_path, *(["library"] if library else [])],
                          env=env, capture_output=True,
                          text=True, timeout=600, cwd=tmp_path)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT")]
    assert proc.returncode == 0 and lines, proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads(lines[-1][len("RESULT"):])


@pytest.fixture(scope="module")
def addon_zip(tmp_path_factory):
    out = tmp_path_factory.mktemp("dist")
    subprocess.run(["make", "-s", "blender-addon", f"PYTHON={sys.executable}"], cwd=ROOT, check=True,
                   capture_output=True, timeout=120)
    zips = sorted((ROOT / "dist").glob("snnctl_blender-*.zip"))
    assert len(zips) == 1, zips
    return Path(shutil.copy(zips[0], out))


@pytest.fixture(scope="module")
def reconstruction(tmp_path_factory):
    """A fitted walk (two DOFs, a short search) and its reconstruction with the key file beside it."""
    d = tmp_path_factory.mktemp("walk")
    _snnctl("fit", "walk", "--dofs", f"{DOF},LeftKnee.z", "--limit", "20", "--workers", "1", "--no-progress",
            "-o", "walk.json", cwd=d)
    _snnctl("reconstruct", "walk.json", "walk", "-o", "walk_rec.bvh", cwd=d)
    return d


def test_addon_imports_keys_and_regenerates_through_a_moved_key(bpy_python, tmp_path, addon_zip, reconstruction):
    from snnctl.motion import load_motion
    from snnctl.search import load_controllers
    from snnctl.search.synthesize import synthesize

    motion_path = reconstruction / "walk_rec.bvh"
    cs = load_controllers(reconstruction / "walk.json")
    motion = load_motion(motion_path)
    site_packages = site.getsitepackages()[0]
    r = _blender(bpy_python, tmp_path, addon_zip, motion_path, DOF, KEY_INDEX, FRAME_SHIFT, VALUE_SHIFT,
                 snnctl_path=site_packages)

    assert r["install"] == ["FINISHED"] and r["enabled"] and r["import"] == ["FINISHED"]
    # sparse keys = the trigger points of the controller file (the fitted motion's own), at their frames
    fps = motion.fps
    assert set(r["keys"]) == set(cs.entries)
    for dof, entry in cs.entries.items():
        keys = np.array(r["keys"][dof])
        np.testing.assert_allclose(keys[:, 0], 1 + np.array(entry.trigger_times) * fps, atol=1e-3)
        np.testing.assert_allclose(keys[:, 1], entry.trigger_values, atol=1e-6)
    # the bake Blender shows is the reconstruction snnctl wrote
    before, after = np.array(r["before"]), np.array(r["after"])
    np.testing.assert_allclose(before, motion.dof(DOF), atol=1e-5)

    assert r["regenerate"] == ["FINISHED"]
    moved_frame, moved_value = r["moved_key"]
    i = r["frames"].index(int(moved_frame))
    # the new curve passes through the moved key: within the SNN's own error at its keys as snnctl reports it,
    # and far closer than the 20° the key moved
    moved_keys = {d: ((np.array(k)[:, 0] - 1) / fps, np.array(k)[:, 1]) for d, k in r["keys"].items()}
    moved_keys[DOF] = ((np.array(r["keys_moved"])[:, 0] - 1) / fps, np.array(r["keys_moved"])[:, 1])
    expected, report = synthesize(cs, moved_keys, motion, duration=motion.duration, fps=fps)
    bound = math.radians(report["dofs"][DOF]["max_keyframe_error_deg"]) + 1e-4
    assert abs(after[i] - moved_value) <= bound
    assert abs(after[i] - moved_value) < math.radians(2.5)
    assert abs(before[i] - moved_value) > math.radians(15.0)
    # ... and it is snnctl's curve through the moved keys on every frame: the add-on handed snnctl the keys
    # Blender holds, and Blender's importer turned snnctl's angles into the bone's rotation
    np.testing.assert_allclose(after, expected.dof(DOF), atol=1e-5)
    assert np.abs(after - before).max() > math.radians(15.0)

    # a normal action: the same one, used once, nothing of the temporary import left
    normal = r["action_is_normal"]
    assert normal["users"] == 1 and normal["objects_left"] == ["walk_rec"]
    assert normal["actions_left"] == [normal["name"]]
    # undo: the operator is one undo step; headless bpy has no window to undo in (ed.undo's poll fails)
    assert r["bl_options"] == ["REGISTER", "UNDO"]
    assert r["undo_poll"] is False

    _figure(r, fps, tmp_path / "blender_regenerate.png")


def test_addon_regenerates_with_the_shipped_library(bpy_python, tmp_path, addon_zip, reconstruction):
    """No controller file: the library's controller of each keyed DOF's kind makes its curve through the keys."""
    from snnctl.motion import load_motion
    from snnctl.search.library import library_controllers
    from snnctl.search.synthesize import synthesize

    motion_path = reconstruction / "walk_rec.bvh"
    motion = load_motion(motion_path)
    r = _blender(bpy_python, tmp_path, addon_zip, motion_path, DOF, KEY_INDEX, FRAME_SHIFT, VALUE_SHIFT,
                 snnctl_path=site.getsitepackages()[0], library=True)
    assert r["regenerate"] == ["FINISHED"]
    fps = motion.fps
    moved_keys = {d: ((np.array(k)[:, 0] - 1) / fps, np.array(k)[:, 1]) for d, k in r["keys"].items()}
    moved_keys[DOF] = ((np.array(r["keys_moved"])[:, 0] - 1) / fps, np.array(r["keys_moved"])[:, 1])
    expected, report = synthesize(library_controllers(moved_keys), moved_keys, motion, duration=motion.duration,
                                  fps=fps)
    after, before = np.array(r["after"]), np.array(r["before"])
    np.testing.assert_allclose(after, expected.dof(DOF), atol=1e-5)
    i = r["frames"].index(int(r["moved_key"][0]))
    assert abs(after[i] - r["moved_key"][1]) <= math.radians(report["dofs"][DOF]["max_keyframe_error_deg"]) + 1e-4
    assert np.abs(after - before).max() > math.radians(15.0)


def test_addon_says_what_to_install_without_snnctl(bpy_python, tmp_path, addon_zip, reconstruction):
    r = _blender(bpy_python, tmp_path, addon_zip, reconstruction / "walk_rec.bvh", DOF, KEY_INDEX, FRAME_SHIFT,
                 VALUE_SHIFT, snnctl_path="")
    assert r["import"] == ["FINISHED"]  # importing needs only the key file
    assert "snnctl is not importable in Blender's Python" in r["regenerate_error"]
    assert "-m pip install snnctl" in r["regenerate_error"]


def _figure(r, fps, path):
    import matplotlib.pyplot as plt

    from snnctl._io import save_figure

    t = (np.array(r["frames"]) - 1) / fps
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot(t, np.degrees(r["before"]), color="0.6", lw=1.5, label="bake on import")
    ax.plot(t, np.degrees(r["after"]), color="C0", lw=2, label="regenerated")
    old, new = np.array(r["keys"][DOF]), np.array(r["keys_moved"])
    ax.plot((old[:, 0] - 1) / fps, np.degrees(old[:, 1]), "o", mfc="none", color="0.4", label="keys on import")
    ax.plot((new[:, 0] - 1) / fps, np.degrees(new[:, 1]), "o", color="C3", label="keys (one moved)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"{DOF} (°)")
    ax.set_title(f"{DOF} read back from Blender 4.5 (bpy) before and after Regenerate In-betweens", fontsize=9)
    ax.legend(fontsize="small", frameon=False, loc="best")
    save_figure(fig, path, tight=True)
    plt.close(fig)
    assert path.stat().st_size > 10_000
    if os.environ.get("SNNCTL_DOCS_IMAGES"):
        shutil.copy(path, Path(os.environ["SNNCTL_DOCS_IMAGES"]) / path.name)
