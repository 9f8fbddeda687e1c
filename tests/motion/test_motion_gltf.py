"""glTF 2.0 in and out: round trips, the command line, clean errors, FBX's hint, and the figure that three.js's
GLTFLoader (headless Chromium) and Blender's glTF importer (bpy) build from our files, in metres."""

import functools
import http.server
import json
import shutil
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

from snnctl.cli import main
from snnctl.errors import MotionFormatError
from snnctl.motion import load_bundled, load_motion
from snnctl.motion.figure import figure_mesh
from snnctl.motion.gltf import read_gltf, write_gltf
from snnctl.motion.kinematics import forward_kinematics, position_error, rotation_error_deg
from snnctl.motion.units import to_metres

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name", ["walk", "run", "cmu_01_01"])
@pytest.mark.parametrize("ext", [".glb", ".gltf"])
def test_round_trip(tmp_path, name, ext):
    m = to_metres(load_bundled(name))  # glTF is metres: CMU's lengths are converted, DeepMimic's kept
    path = tmp_path / f"{name}{ext}"
    write_gltf(m, path)
    back = load_motion(path)
    assert back.skeleton.names == m.skeleton.names and back.dof_names == m.dof_names
    assert back.n_frames == m.n_frames
    np.testing.assert_allclose(back.times, m.times - m.times[0], atol=1e-5)
    assert max(rotation_error_deg(m, back).values()) < 1e-3  # float32 quaternions
    scale = np.ptp(forward_kinematics(m), axis=(0, 1)).max()
    assert position_error(m, back) < 1e-5 * scale
    np.testing.assert_allclose(back.root_positions, m.root_positions, atol=1e-5 * scale)


def test_cli_convert_and_bvh_to_gltf_to_bvh(tmp_path, capsys):
    glb = tmp_path / "walk.glb"
    assert main(["motion", "convert", "walk", str(glb)]) == 0
    bvh = tmp_path / "walk.bvh"
    assert main(["motion", "convert", str(glb), str(bvh)]) == 0
    assert main(["motion", "info", str(glb), "--json"]) == 0
    info = json.loads(capsys.readouterr().out.split("\n", 2)[-1])
    assert info["frames"] == 39 and "RightKnee" in info["joints"]
    assert main(["motion", "convert", "walk", str(tmp_path / "walk.fbx")]) == 2
    assert "can only write .bvh, .glb, .gltf" in capsys.readouterr().err


def test_fbx_names_the_blender_command(tmp_path, capsys):
    fbx = tmp_path / "clip.fbx"
    fbx.write_bytes(b"Kaydara FBX Binary  \x00")
    with pytest.raises(MotionFormatError, match="Autodesk FBX SDK.*bpy.ops.import_scene.fbx"):
        load_motion(fbx)
    assert main(["motion", "info", str(fbx)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("snnctl motion: error: ") and "blender -b --python-expr" in err


@pytest.mark.parametrize("content, fragment", [
    (b"not gltf at all", "not valid JSON"),
    (json.dumps({"asset": {"version": "2.0"}, "nodes": [{"name": "a"}]}).encode(), "no skin"),
])
def test_bad_gltf_is_refused(tmp_path, content, fragment):
    path = tmp_path / "bad.gltf"
    path.write_bytes(content)
    with pytest.raises(MotionFormatError, match=fragment) as exc:
        read_gltf(path)
    assert str(path) in str(exc.value)


def test_gltf_without_animation_is_refused(tmp_path):
    m = load_bundled("walk")
    path = tmp_path / "a.gltf"
    write_gltf(m, path)
    doc = json.loads(path.read_text())
    doc["animations"] = []
    path.write_text(json.dumps(doc))
    with pytest.raises(MotionFormatError, match="no animation"):
        read_gltf(path)


PAGE = """<!doctype html><html><body><script type="importmap">
{"imports": {"three": "/three/build/three.module.js", "three/addons/": "/three/examples/jsm/"}}
</script><script type="module">
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";
new GLTFLoader().load("/clip.glb", (gltf) => {
  const skinned = [];
  gltf.scene.traverse((o) => { if (o.isSkinnedMesh) skinned.push(o); });
  const bones = skinned.length ? skinned[0].skeleton.bones : [];
  const positions = () => {
    gltf.scene.updateMatrixWorld(true);
    const out = {};
    for (const b of bones) { const v = new THREE.Vector3(); b.getWorldPosition(v); out[b.name] = v.toArray(); }
    return out;
  };
  const figure = () => {  // the skinned figure's vertices as three.js draws them: its extent (min, max)
    gltf.scene.updateMatrixWorld(true);
    const box = new THREE.Box3(), v = new THREE.Vector3();
    for (const m of skinned) {
      m.skeleton.update();
      for (let i = 0; i < m.geometry.attributes.position.count; i++) {
        m.getVertexPosition(i, v);
        box.expandByPoint(v.applyMatrix4(m.matrixWorld));
      }
    }
    return [box.min.toArray(), box.max.toArray()];
  };
  const rest = positions();  // the bind pose, before the animation moves anything
  const restFigure = figure();
  const clip = gltf.animations[0];
  const mixer = new THREE.AnimationMixer(gltf.scene);
  mixer.clipAction(clip).play();
  mixer.setTime(0.5);
  window.result = {skinned: skinned.length, bones: bones.map((b) => b.name), tracks: clip.tracks.length,
                   duration: clip.duration, rest, world: positions(), rest_figure: restFigure,
                   figure: figure(), vertices: skinned.length ? skinned[0].geometry.attributes.position.count : 0,
                   normals: skinned.length ? "normal" in skinned[0].geometry.attributes : false};
}, undefined, (e) => { window.result = {error: String(e)}; });
</script></body></html>
"""


def _threejs_load(tmp_path, motion):
    """What three.js's GLTFLoader makes of ``write_gltf(motion)`` in headless Chromium: its skinned meshes, bones,
    tracks, the bones' world positions in the bind pose (``rest``) and at t = 0.5 s (``world``)."""
    chromium = Path("/usr/bin/chromium")
    if not chromium.exists():
        pytest.skip("!!! BROWSER TEST SKIPPED: /usr/bin/chromium is missing (apt-get install chromium) !!!")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright (python) is not installed")
    three = ROOT / "node_modules" / "three"
    if not three.is_dir():
        pytest.skip("three.js is not installed (npm ci)")
    site = tmp_path / "site"
    site.mkdir()
    (site / "index.html").write_text(PAGE)
    shutil.copytree(three / "build", site / "three" / "build")
    shutil.copytree(three / "examples" / "jsm", site / "three" / "examples" / "jsm")
    write_gltf(motion, site / "clip.glb")

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args):
            pass

    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Quiet, directory=str(site)))
    th = threading.Thread(target=httpd.serve_forever, daemon=True)
    th.start()
    try:
        with sync_api.sync_playwright() as p:
            browser = p.chromium.launch(executable_path=str(chromium), args=["--no-sandbox", "--disable-gpu"])
            page = browser.new_page()
            page.goto(f"http://127.0.0.1:{httpd.server_address[1]}/index.html")
            page.wait_for_function("() => window.result !== undefined", timeout=30000)
            result = page.evaluate("() => window.result")
            browser.close()
    finally:
        httpd.shutdown()
    assert "error" not in result, result
    return result


def test_threejs_gltfloader_opens_our_glb(tmp_path):
    m = load_bundled("walk")
    result = _threejs_load(tmp_path, m)
    assert result["skinned"] == 1
    assert sorted(result["bones"]) == sorted(m.skeleton.names)
    assert result["duration"] == pytest.approx(m.duration, abs=1e-4)
    # three.js poses the skeleton at t = 0.5 s as snnctl's forward kinematics does (frame 15 of the 30 fps walk)
    k = int(np.argmin(np.abs(m.times - m.times[0] - 0.5)))
    assert abs(m.times[k] - m.times[0] - 0.5) < 1e-3
    fk = forward_kinematics(m)[k]
    for i, j in enumerate(m.skeleton.joints):
        np.testing.assert_allclose(result["world"][j.name], fk[i], atol=1e-4)


def _height(points):
    """The vertical extent of a set of points: y in glTF and three.js."""
    points = np.array(list(points))
    return float(np.ptp(points[:, 1]))


def test_threejs_shows_cmu_at_human_height(tmp_path):
    """CMU's BVH is in CMU's ASF unit (1/0.45 inch); three.js must get metres, the figure a person's size."""
    m = load_bundled("cmu_01_01")
    result = _threejs_load(tmp_path, m)
    metres = to_metres(m)
    rest = _height(result["rest"].values())
    # its joints, toe joint to head end site, span 1.448 m standing in the bind pose: a person of about 1.6 m
    # (the head above its end site and the sole below the toe joint are not joints); in CMU's raw unit 25.6
    assert rest == pytest.approx(float(np.ptp(metres.skeleton.rest_pose()[:, 1])), abs=1e-4)
    assert 1.4 < rest < 2.0, rest
    k = int(np.argmin(np.abs(m.times - m.times[0] - 0.5)))
    fk = forward_kinematics(metres)[k]
    for i, j in enumerate(m.skeleton.joints):
        np.testing.assert_allclose(result["world"][j.name], fk[i], atol=1e-4)
    assert 1.2 < _height(result["world"].values()) < 2.0
    # the figure three.js draws (the studio's: head, trunk, limbs, skinned to the bones) stands a person's height:
    # the joints' span, the head above the topmost joint and the feet below the lowest
    fig = figure_mesh(metres.skeleton)
    assert result["vertices"] == len(fig.positions) and result["normals"]
    (lo, hi) = result["rest_figure"]
    assert hi[1] - lo[1] == pytest.approx(float(np.ptp(fig.positions[:, 1])), abs=1e-4)
    assert 1.5 < hi[1] - lo[1] < 2.0, (lo, hi)
    (lo, hi) = result["figure"]  # and moving: 0.5 s into the walk
    assert 1.4 < hi[1] - lo[1] < 2.0, (lo, hi)


BLENDER_GLTF = r"""
import json, sys
import bpy
out = {}
for path in sys.argv[1:]:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=path)
    arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    scene = bpy.context.scene
    start, end = (int(round(f)) for f in arm.animation_data.action.frame_range)

    def extent():
        depsgraph = bpy.context.evaluated_depsgraph_get()
        ev = arm.evaluated_get(depsgraph)
        heads = [list(ev.matrix_world @ b.head) for b in ev.pose.bones]
        tails = [list(ev.matrix_world @ b.tail) for b in ev.pose.bones]
        body = next(o for o in bpy.data.objects if o.type == "MESH").evaluated_get(depsgraph)
        me = body.to_mesh()
        zs = [(body.matrix_world @ v.co).z for v in me.vertices]
        body.to_mesh_clear()
        return {"heads": heads, "tails": tails, "figure_z": [min(zs), max(zs)]}

    frames = {}
    for f in range(start, end + 1, max(1, (end - start) // 8)):
        scene.frame_set(f)
        frames[f] = extent()
    arm.data.pose_position = "REST"
    out[path] = {"rest": extent(), "frames": frames}
print("RESULT" + json.dumps(out))
"""


@pytest.mark.slow
def test_blender_imports_cmu_at_human_height(tmp_path, bpy_python):
    """Blender's glTF importer (bpy) shows the CMU clip as a figure of a person's height (z up in Blender)."""
    m = load_bundled("cmu_01_01")
    path = tmp_path / "cmu.glb"
    assert main(["motion", "convert", "cmu_01_01", str(path)]) == 0
    script = tmp_path / "measure.py"
    script.write_text(BLENDER_GLTF)
    run = subprocess.run([bpy_python, str(script), str(path)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    line = next(x for x in run.stdout.splitlines() if x.startswith("RESULT"))
    r = json.loads(line[len("RESULT"):])[str(path)]

    def z_extent(points):
        return float(np.ptp(np.array(points)[:, 2]))

    # the bones' heads are the joints: 1.448 m from the toe joint to the head end site, as snnctl's own
    # kinematics in metres; the armature as drawn (heads and tails: Blender gives each end bone a tail, the head's
    # reaching above its end site) stands 1.92 m in Blender 4.5
    joints = float(np.ptp(to_metres(m).skeleton.rest_pose()[:, 1]))
    assert z_extent(r["rest"]["heads"]) == pytest.approx(joints, abs=1e-3)
    assert 1.5 < z_extent(r["rest"]["heads"] + r["rest"]["tails"]) < 2.0
    drawn = [z_extent(f["heads"] + f["tails"]) for f in r["frames"].values()]
    assert len(drawn) >= 8 and 1.5 < float(np.median(drawn)) < 2.0, drawn
    assert all(1.2 < z_extent(f["heads"]) < 2.0 for f in r["frames"].values())
    # the figure (the studio's, skinned to the bones) as Blender deforms it: a person's height, standing and moving
    lo, hi = r["rest"]["figure_z"]
    assert hi - lo == pytest.approx(float(np.ptp(figure_mesh(to_metres(m).skeleton).positions[:, 1])), abs=1e-3)
    assert 1.5 < hi - lo < 2.0
    moving = [f["figure_z"][1] - f["figure_z"][0] for f in r["frames"].values()]
    assert 1.4 < float(np.median(moving)) < 2.0, moving


def test_blender_gltf_script_is_python():
    compile(BLENDER_GLTF, "measure.py", "exec")
