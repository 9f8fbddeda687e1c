"""Every BVH snnctl writes opens in the real importers: bvhio (default suite) and Blender's own (slow).

Blender's test runs ``bpy.ops.import_anim.bvh`` in the Python named by ``SNNCTL_BPY_PYTHON`` (an interpreter
with the ``bpy`` package; ``.ci/run`` makes one in ``.venv-bpy``), compares every bone's head at several frames
with snnctl's forward kinematics (after the best-fitting rotation: Blender turns y-up files to z-up), and the
frame count with the file's.
"""

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from snnctl.cli import main
from snnctl.motion import format_bvh, load_bundled, read_bvh, write_bvh
from snnctl.motion.kinematics import forward_kinematics, local_rotations

CLIPS = ["walk", "run", "turn_left0", "turn_right0", "cmu_01_01"]  # turn_right0: a YXZ root


def _written(tmp_path):
    """The BVH files snnctl writes: write_bvh (as reconstruct, demo and the studio export do) and the CLI."""
    files = {}
    for name in CLIPS:
        m = load_bundled(name)
        if name == "walk":  # a reconstruction: same skeleton, changed angles
            m = m.with_angles(m.angles * 0.9)
        path = tmp_path / f"{name}.bvh"
        write_bvh(m, path)
        files[str(path)] = m
    for name in ("walk", "run"):
        path = tmp_path / f"convert_{name}.bvh"
        assert main(["motion", "convert", name, str(path)]) == 0
        files[str(path)] = load_bundled(name)
    return files


def test_every_joint_has_three_rotation_channels(tmp_path):
    for path in _written(tmp_path):
        for line in open(path):
            if "CHANNELS" in line:
                chans = line.split()[2:]
                assert sum(c.endswith("rotation") for c in chans) == 3, (path, line)


@pytest.mark.parametrize("name", CLIPS)
def test_round_trip_keeps_every_dof_and_the_file(name, tmp_path):
    m = load_bundled(name)
    path = tmp_path / "a.bvh"
    write_bvh(m, path)
    back = read_bvh(path)
    # the reader keeps every channel; the padded ones are exactly zero, the others are ours
    padded = [d for d in back.dof_names if d not in m.dof_names]
    assert all(np.all(back.dof(d) == 0.0) for d in padded)
    assert (name == "cmu_01_01") == (not padded)  # CMU has three rotation channels everywhere already
    np.testing.assert_allclose(back.select(m.dof_names).angles, m.angles, atol=np.deg2rad(1e-7))
    assert format_bvh(back) == path.read_text()  # writing what was read gives the same file


def test_bvhio_reads_what_we_write(tmp_path):
    bvhio = pytest.importorskip("bvhio")
    for path, m in _written(tmp_path).items():
        c = bvhio.readAsBvh(path)
        assert c.FrameCount == m.n_frames
        assert c.FrameTime == pytest.approx(float(np.median(np.diff(m.times))), rel=1e-9)
        joints = {j.Name: j for j, _, _ in c.Root.layout()}
        ours = local_rotations(m)
        assert set(joints) == set(ours)
        for name, rot in ours.items():
            q = np.array([[k.Rotation.x, k.Rotation.y, k.Rotation.z, k.Rotation.w] for k in joints[name].Keyframes])
            dot = np.abs(np.sum(q * rot.as_quat(), axis=1))
            assert np.all(dot > 1 - 1e-6), (path, name)  # pyglm keeps float32


BLENDER_SCRIPT = r"""
import json, sys
import bpy
out = {}
for path in sys.argv[1:]:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_anim.bvh(filepath=path, update_scene_fps=True, update_scene_duration=True)
    arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    scene = bpy.context.scene
    start, end = (int(round(f)) for f in arm.animation_data.action.frame_range)
    frames = list(range(start, end + 1))
    sample = sorted(set(frames[:: max(1, len(frames) // 5)] + [frames[-1]]))
    heads = {}
    for f in sample:
        scene.frame_set(f)
        heads[f - start] = {b.name: list(arm.matrix_world @ b.head) for b in arm.pose.bones}
    out[path] = {"n_frames": len(frames), "bones": [b.name for b in arm.data.bones], "heads": heads}
print("RESULT" + json.dumps(out))
"""


@pytest.mark.slow
def test_blender_imports_what_we_write(tmp_path, bpy_python):
    python = bpy_python
    files = _written(tmp_path)
    script = tmp_path / "import_all.py"
    script.write_text(BLENDER_SCRIPT)
    run = subprocess.run([python, str(script), *files], capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-3000:]
    line = next(x for x in run.stdout.splitlines() if x.startswith("RESULT"))
    result = json.loads(line[len("RESULT"):])
    for path, m in files.items():
        r = result[path]
        joints = [j.name for j in m.skeleton.joints if not j.end_site]
        assert sorted(r["bones"]) == sorted(joints), path
        assert r["n_frames"] == m.n_frames, path
        fk = forward_kinematics(m)
        idx = {j.name: i for i, j in enumerate(m.skeleton.joints)}
        ours = np.concatenate([fk[int(f), [idx[b] for b in heads]] for f, heads in r["heads"].items()])
        theirs = np.concatenate([np.array(list(heads.values())) for heads in r["heads"].values()])
        rot, rssd = Rotation.align_vectors(theirs, ours)
        scale = np.ptp(ours, axis=0).max()
        assert np.abs(rot.apply(ours) - theirs).max() < 1e-4 * scale, (path, rssd)


def test_blender_script_is_python():
    compile(BLENDER_SCRIPT, "import_all.py", "exec")
    assert sys.version_info >= (3, 11)


THREE_SCRIPT = """
import fs from 'fs';
import {BVHLoader} from 'three/examples/jsm/loaders/BVHLoader.js';
const out = {};
for (const path of process.argv.slice(2)) {
  const r = new BVHLoader().parse(fs.readFileSync(path, 'utf8'));
  const q = {};
  for (const t of r.clip.tracks) if (t.name.endsWith('.quaternion')) q[t.name.slice(0, -11)] = Array.from(t.values);
  out[path] = {bones: r.skeleton.bones.map(b => b.name), n_frames: r.clip.tracks[0].times.length, quaternions: q};
}
console.log(JSON.stringify(out));
"""


def test_threejs_bvhloader_reads_what_we_write(tmp_path):
    import shutil
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    node = shutil.which("node")
    if node is None or not (root / "node_modules" / "three").is_dir():
        pytest.skip("node and three.js (npm ci) are needed")
    files = _written(tmp_path)
    script = root / "node_modules" / ".snnctl_bvh_check.mjs"
    script.write_text(THREE_SCRIPT)
    try:
        run = subprocess.run([node, str(script), *files], capture_output=True, text=True, timeout=120, cwd=root)
    finally:
        script.unlink()
    assert run.returncode == 0, run.stderr[-2000:]
    result = json.loads(run.stdout)
    for path, m in files.items():
        r = result[path]
        assert r["n_frames"] == m.n_frames
        ours = local_rotations(m)
        assert set(ours) <= set(r["bones"])
        for name, rot in ours.items():
            q = np.array(r["quaternions"][name]).reshape(-1, 4)  # x, y, z, w like scipy
            assert np.all(np.abs(np.sum(q * rot.as_quat(), axis=1)) > 1 - 1e-6), (path, name)


GLTF_FBX_SCRIPT = r"""
import json, sys
import bpy
glb, fbx_in, fbx_cmd = sys.argv[1:4]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=glb)
arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
start, end = (int(round(f)) for f in arm.animation_data.action.frame_range)
scene = bpy.context.scene
out = {"bones": [b.name for b in arm.data.bones], "seconds": (end - start) * scene.render.fps_base / scene.render.fps,
       "frame_s": scene.render.fps_base / scene.render.fps}
# an FBX for the documented conversion command: Blender's own export of a BVH we wrote
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_anim.bvh(filepath=fbx_in)
bpy.ops.export_scene.fbx(filepath=fbx_in[:-4] + ".fbx", bake_anim=True)
exec(fbx_cmd)
print("RESULT" + json.dumps(out))
"""


@pytest.mark.slow
def test_blender_imports_our_glb_and_the_fbx_command_works(tmp_path, bpy_python):
    from snnctl.motion import load_motion
    from snnctl.motion.gltf import write_gltf
    from snnctl.motion.load import FBX_HINT

    python = bpy_python
    m = load_bundled("walk")
    write_gltf(m, tmp_path / "walk.glb")
    write_bvh(m, tmp_path / "clip.bvh")
    # the Python of the documented one-line command, with its file names filled in
    expr = FBX_HINT.split('--python-expr "', 1)[1].rstrip('"')
    expr = expr.replace("IN.fbx", str(tmp_path / "clip.fbx")).replace("OUT.glb", str(tmp_path / "from_fbx.glb"))
    script = tmp_path / "check.py"
    script.write_text(GLTF_FBX_SCRIPT)
    run = subprocess.run([python, str(script), str(tmp_path / "walk.glb"), str(tmp_path / "clip.bvh"), expr],
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-3000:]
    result = json.loads(next(x for x in run.stdout.splitlines() if x.startswith("RESULT"))[len("RESULT"):])
    assert set(result["bones"]) >= {j.name for j in m.skeleton.joints if not j.end_site}
    # Blender keys glTF animations at its scene rate (24 fps): the clip's duration to within one of its frames
    assert abs(result["seconds"] - m.duration) <= result["frame_s"]
    converted = load_motion(tmp_path / "from_fbx.glb")
    assert {j.name for j in m.skeleton.joints if not j.end_site} <= set(converted.skeleton.names)
    assert converted.n_frames == m.n_frames
