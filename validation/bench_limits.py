"""Peak memory and time of the worst inputs: each refused at once, and each file just under a limit read well under
1 GB, by every reader.

Each case runs ``python -m snnctl ...`` in a fresh process; its peak resident set size comes from ``os.wait4``
(the kernel's ``ru_maxrss`` of that child alone), its wall time from the clock. The cases are

* the largest jobs ``docs/limits.md`` refuses (a 0.7 MB word with 40,000 ff paths and MN[1000], ``simulate
  --duration 1e9``, a 600 s run of a large word, ``--workers 1000``, a 5000-digit number, ``synthesize
  --duration 1e9`` and ``--fps 1e9``, a keyframe at 1e7 s, a glTF node cycle, a CSV lasting 1e6 s);
* for every motion reader (BVH, CSV table, DeepMimic JSON, glTF JSON and GLB) a file just under each of its limits
  (frames, duration, values, DOF-seconds, joints, file size, JSON size), read by ``snnctl motion info``;
* keyframe tables, ``snnctl synthesize`` and standard input just under theirs;
* the largest simulation the limits accept (a word of 2 x MN[1000] for as many steps as the recording limit allows)
  and, without ``--quick``, fits at the motion limits: one DOF of a clip of the longest duration, and as many DOFs
  of it as the DOF-seconds limit allows (``--workers 1``, so the tasks and the search share one process).

Target: peak < 1 GB in every case; refused cases exit 2, accepted ones 0.

Run: ``python validation/bench_limits.py [--out DIR] [--quick]``
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

import params as P
import snnctl.limits as L
from snnctl.limits import MAX_RECORD_BYTES, record_bytes
from snnctl.motion import Motion, load_bundled
from snnctl.motion.gltf import gltf_bytes
from snnctl.search import ControllerEntry, ControllerSet, save_controllers

NAME = "bench_limits"
TARGET_PEAK_MB = 1024
SEED = 0


def _net(plus, minus):
    return "net theta_d -> theta { bus + { " + plus + " } bus - { " + minus + " } }\n"


# Runs one command and reports its rusage. It runs in a small process of its own: a child's ru_maxrss counts the
# memory of the process that forked it (Linux folds the parent's high-water mark in at exec), so a command started
# by this script, after it has written files of hundreds of MB, would report this script's peak instead of its own.
_LAUNCHER = """
import json, os, subprocess, sys, tempfile, time
spec = json.loads(sys.argv[1])
with tempfile.TemporaryFile() as err, open(spec["stdin"] or os.devnull, "rb") as stdin:
    t0 = time.perf_counter()
    p = subprocess.Popen(spec["argv"], stdout=subprocess.DEVNULL, stderr=err, stdin=stdin)
    while True:
        pid, status, usage = os.wait4(p.pid, os.WNOHANG)
        if pid:
            break
        if time.perf_counter() > t0 + spec["timeout"]:
            p.kill()
            pid, status, usage = os.wait4(p.pid, 0)
            break
        time.sleep(0.01)
    seconds = time.perf_counter() - t0
    err.seek(0)
    text = err.read().decode(errors="replace")
print(json.dumps({"exit": os.waitstatus_to_exitcode(status), "seconds": seconds,
                  "peak_mb": usage.ru_maxrss / 1024, "stderr": text[-20000:]}))
"""


def _run(argv, timeout=1800, stdin=None):
    spec = {"argv": [sys.executable, "-m", "snnctl", *argv], "timeout": timeout,
            "stdin": None if stdin is None else str(stdin)}
    done = subprocess.run([sys.executable, "-S", "-c", _LAUNCHER, json.dumps(spec)], capture_output=True,
                          text=True, check=True, env={**os.environ, "PYTHONPATH": str(P.HERE.parent)})
    r = json.loads(done.stdout)
    err = r.pop("stderr").strip().splitlines()
    errors = [ln for ln in err if ": error: " in ln]
    r["message"] = (errors or err or [""])[-1][:240]
    return r


def _write_bvh(path, n_frames, n_joints, frame_time, rng, digits=4):
    """A root (6 channels) and a chain of ``n_joints - 1`` three-channel joints; random angles with ``digits``."""
    lines = ["HIERARCHY", "ROOT J0", "{", "OFFSET 0 0 0", "CHANNELS 6 Xposition Yposition Zposition Zrotation "
             "Yrotation Xrotation"]
    for j in range(1, n_joints):
        lines += [f"JOINT J{j}", "{", "OFFSET 0 1 0", "CHANNELS 3 Zrotation Yrotation Xrotation"]
    lines += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * n_joints
    lines += ["MOTION", f"Frames: {n_frames}", f"Frame Time: {frame_time!r}"]
    n_ch = 6 + 3 * (n_joints - 1)
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
        for a in range(0, n_frames, 2000):
            block = rng.uniform(-179, 179, (min(2000, n_frames - a), n_ch))
            fh.write("\n".join(" ".join(f"{v:.{digits}f}" for v in row) for row in block) + "\n")
    return {"frames": n_frames, "channels": n_ch, "values": n_frames * n_ch, "frame_time_s": frame_time,
            "duration_s": (n_frames - 1) * frame_time, "bytes": path.stat().st_size}


def _flat_bvh(path, n):
    body = "".join(f"JOINT J{i}\n{{\nOFFSET 0 1 0\nCHANNELS 1 Zrotation\nEnd Site\n{{\nOFFSET 0 1 0\n}}\n}}\n"
                   for i in range(n))
    path.write_text("HIERARCHY\nROOT R\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n" + body + "}\nMOTION\nFrames: 2\n"
                    "Frame Time: 0.1\n" + (" ".join(["0"] * (n + 1)) + "\n") * 2)
    return {"joints": 2 * n + 1, "channels": n + 1, "bytes": path.stat().st_size}


def _write_csv(path, n_rows, n_dofs, frame_time, rng, names=None):
    names = names or [f"J{i}.z" for i in range(n_dofs)]
    with open(path, "w") as fh:
        fh.write("time," + ",".join(names) + "\n")
        for a in range(0, n_rows, 5000):
            m = min(5000, n_rows - a)
            block = rng.uniform(-90, 90, (m, len(names)))
            fh.write("\n".join(f"{(a + i) * frame_time:.6f}," + ",".join(f"{v:.3f}" for v in row)
                               for i, row in enumerate(block)) + "\n")
    return {"frames": n_rows, "dofs": len(names), "values": n_rows * (len(names) + 1),
            "duration_s": (n_rows - 1) * frame_time, "bytes": path.stat().st_size}


def _write_sine_csv(path, n_rows, n_dofs, rng):
    """A 30-fps table of sines (what a fit can follow), one frequency per DOF."""
    t = np.arange(n_rows) / 30
    freq = 0.5 + 2.5 * rng.random(n_dofs)
    with open(path, "w") as fh:
        fh.write("time," + ",".join(f"J{i}.z" for i in range(n_dofs)) + "\n")
        for a in range(0, n_rows, 5000):
            block = 30 * np.sin(t[a:a + 5000, None] * freq)
            fh.write("\n".join(f"{t[a + i]:.6f}," + ",".join(f"{v:.3f}" for v in row)
                               for i, row in enumerate(block)) + "\n")
    return {"frames": n_rows, "dofs": n_dofs, "duration_s": float(t[-1]), "bytes": path.stat().st_size}


def _write_deepmimic(path, limit_bytes, frame_time, rng):
    """A DeepMimic clip of random (unit quaternion) frames written with 17 digits, just under ``limit_bytes``."""
    def frame():
        f = [frame_time] + list(rng.uniform(-1, 1, 3))
        for size in (4, 4, 4, 4, 1, 4, 4, 1, 4, 1, 4, 4, 1):
            if size == 4:
                q = rng.normal(size=4)
                f += list(q / np.linalg.norm(q))
            else:
                f.append(float(rng.uniform(-1, 1)))
        return "[" + ", ".join(repr(float(v)) for v in f) + "]"
    sample = frame()
    n = int((limit_bytes - 40) / (len(sample) + 3) * 0.97)
    path.write_text('{"Loop": "wrap", "Frames": [\n' + ",\n".join(frame() for _ in range(n)) + "\n]}")
    return {"frames": n, "values": 44 * n, "duration_s": (n - 1) * frame_time, "bytes": path.stat().st_size}


def _long_motion(n_frames, duration, rng):
    """The walk's skeleton over ``n_frames`` frames of random angles lasting ``duration`` s."""
    walk = load_bundled("walk")
    angles = rng.uniform(-1, 1, (n_frames, walk.n_dofs))
    return Motion("long", walk.skeleton, walk.dof_names, angles, np.linspace(0.0, duration, n_frames),
                  (n_frames - 1) / duration)


def _glb(doc, blob):
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    blob += bytes(-len(blob) % 4)
    body = len(text).to_bytes(4, "little") + b"JSON" + text + len(blob).to_bytes(4, "little") + b"BIN\0" + blob
    return b"glTF" + (2).to_bytes(4, "little") + (12 + len(body)).to_bytes(4, "little") + body


def _glb_parts(data):
    size = int.from_bytes(data[12:16], "little")
    return json.loads(data[20:20 + size]), data[28 + size:]


def _gltf_files(t, rng):
    """A GLB just under the values limit; a GLB with an unused buffer just under the file limit; a .gltf with
    JSON numbers just under the JSON limit (the worst case of Python's parser)."""
    info = {}
    walk = load_bundled("walk")
    joints = [j for j in walk.skeleton.joints if not j.end_site]
    per_frame = sum(1 + 4 for _ in joints) + 4  # key time and quaternion of each joint, the root's translation
    n = int(L.MAX_VALUES / per_frame * 0.98)
    duration = 0.98 * min(L.MAX_DURATION, L.MAX_DOF_SECONDS / (3 * len(joints)))
    (t / "values.glb").write_bytes(gltf_bytes(_long_motion(n, duration, rng)))
    info["values.glb"] = {"frames": n, "duration_s": duration, "bytes": (t / "values.glb").stat().st_size}
    doc, blob = _glb_parts(gltf_bytes(walk))
    blob += bytes(L.MAX_MOTION_BYTES - 2 * 2**20 - len(blob))  # an unused tail of the buffer
    doc["buffers"][0]["byteLength"] = len(blob)
    (t / "big.glb").write_bytes(_glb(doc, blob))
    info["big.glb"] = {"bytes": (t / "big.glb").stat().st_size}
    doc = json.loads(gltf_bytes(walk, binary=False))
    doc["extras"] = {"pad": [0.5] * ((L.MAX_JSON_BYTES - len(json.dumps(doc)) - 1000) // 4)}
    (t / "json.gltf").write_text(json.dumps(doc, separators=(",", ":")))
    info["json.gltf"] = {"bytes": (t / "json.gltf").stat().st_size}
    return info


def _cycle_glb(path):
    doc, blob = _glb_parts(gltf_bytes(load_bundled("walk")))
    doc["nodes"][1].setdefault("children", []).append(0)
    path.write_bytes(_glb(doc, blob))


def _controllers(t):
    """A controller file of the walk's two knees (the B1 word), for synthesize."""
    walk = load_bundled("walk")
    word = "net theta_d -> theta { bus + { ff eN => syn MN[20] } bus - { ff eN => syn MN[20] } }"
    entries = {d: ControllerEntry(d, word, None, None, (0.0, 1.0), (0.0, 0.0), scale=1.0)
               for d in ("RightKnee.z", "LeftKnee.z")}
    path = t / "walk_knees.json"
    save_controllers(path, ControllerSet(entries, motion="walk", duration=walk.duration))
    return path


def main(argv=None):
    args = P.parse_args(__doc__.splitlines()[0], argv)
    rng = np.random.default_rng(SEED)
    n_big = 2004  # neurons of the accepted worst case: 2 x MN[1000], 2 eN, 2 dN
    steps = MAX_RECORD_BYTES // record_bytes(1, 1, n_big)
    accepted_s = (steps - 1) / 1000
    inputs: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        (t / "huge.snn").write_text(_net("ff eN => syn " * 20_000 + "MN[1000]", "ff eN => syn " * 20_000 + "MN[1000]"))
        (t / "wide.snn").write_text(_net("ff eN => syn " * 50 + "MN[1000]", "ff eN => syn MN[1000]"))
        (t / "big.snn").write_text(_net("ff eN => syn fb dN => syn MN[1000]", "ff eN => syn fb dN => syn MN[1000]"))
        (t / "small.snn").write_text(_net("ff eN => syn fac MN[15]", "ff eN => syn MN[15]"))
        ctl = _controllers(t)
        (t / "keys.csv").write_text("time,dof,value\n0,RightKnee.z,0\n0.5,RightKnee.z,-40\n")
        (t / "far.csv").write_text("time,dof,value\n0,RightKnee.z,0\n1e7,RightKnee.z,-40\n")
        (t / "long.csv").write_text("time,Wrist.x\n0,0\n1e6,1\n")
        _cycle_glb(t / "cycle.glb")
        out = str(t / "o.bvh")
        cases = {
            "parse a 0.7 MB word (40,000 ff paths, MN[1000])": ["parse", str(t / "huge.snn")],
            "draw the 0.7 MB word": ["draw", str(t / "huge.snn"), "-o", str(t / "x.png")],
            "simulate --duration 1e9": ["simulate", str(t / "small.snn"), "--duration", "1e9"],
            "simulate 600 s of a 51-path MN[1000] word": ["simulate", str(t / "wide.snn"), "--duration", "600"],
            "fit --workers 1000": ["fit", "walk", "--workers", "1000", "-o", str(t / "c.json")],
            "fit --limit of 5000 digits": ["fit", "walk", "--limit", "9" * 5000, "-o", str(t / "c.json")],
            "synthesize --duration 1e9": ["synthesize", str(ctl), str(t / "keys.csv"), "-o", out, "--duration", "1e9"],
            "synthesize --fps 1e9": ["synthesize", str(ctl), str(t / "keys.csv"), "-o", out, "--fps", "1e9"],
            "synthesize a keyframe at 1e7 s": ["synthesize", str(ctl), str(t / "far.csv"), "-o", out],
            "fit a CSV lasting 1e6 s": ["fit", str(t / "long.csv"), "--units", "deg", "-o", str(t / "c.json")],
            "motion info of a glTF node cycle": ["motion", "info", str(t / "cycle.glb")],
        }
        # every reader just under each of its limits
        d = 0.999 * L.MAX_DURATION
        inputs["frames.bvh"] = _write_bvh(t / "frames.bvh", L.MAX_FRAMES - 1, 2, d / (L.MAX_FRAMES - 2), rng)
        n = int(L.MAX_VALUES / 96) - 10  # the 31-joint CMU skeleton's 96 channels (93 DOFs)
        inputs["values.bvh"] = _write_bvh(t / "values.bvh", n, 31, 0.99 * L.MAX_DOF_SECONDS / 93 / n, rng)
        inputs["bytes.bvh"] = _write_bvh(t / "bytes.bvh", n, 31, 0.99 * L.MAX_DOF_SECONDS / 93 / n, rng, digits=7)
        n = int(0.99 * L.MAX_DOF_SECONDS / 33 * 120)  # 33 DOFs at 120 fps
        inputs["dofseconds.bvh"] = _write_bvh(t / "dofseconds.bvh", n, 11, 1 / 120, rng)
        inputs["joints.bvh"] = _flat_bvh(t / "joints.bvh", (L.MAX_JOINTS - 1) // 2)
        inputs["frames.csv"] = _write_csv(t / "frames.csv", L.MAX_FRAMES - 1, 1, d / (L.MAX_FRAMES - 2), rng)
        n = int(L.MAX_VALUES / 41) - 10
        inputs["values.csv"] = _write_csv(t / "values.csv", n, 40, 0.99 * L.MAX_DOF_SECONDS / 40 / n, rng)
        inputs["joints.csv"] = _write_csv(t / "joints.csv", 2, 0, 0.06, rng,
                                          names=[f"J{j}.{a}" for j in range(L.MAX_JOINTS - 1) for a in "xyz"])
        inputs["bytes.txt"] = _write_deepmimic(t / "bytes.txt", L.MAX_JSON_BYTES, 0.005, rng)
        inputs.update(_gltf_files(t, rng))
        step = 0.99 * L.MAX_DOF_SECONDS / 31 / L.MAX_KEYFRAMES  # the walk's 31 DOFs over the motion
        keys = ["time,dof,value"] + [f"{k * step:.5f},{'RightKnee.z' if k % 2 else 'LeftKnee.z'},"
                                     f"{rng.uniform(-60, 0):.3f}" for k in range(L.MAX_KEYFRAMES - 1)]
        (t / "many.csv").write_text("\n".join(keys) + "\n")
        inputs["many.csv"] = {"keyframes": L.MAX_KEYFRAMES - 1, "last_s": (L.MAX_KEYFRAMES - 2) * step,
                              "bytes": (t / "many.csv").stat().st_size}
        (t / "word.snn").write_text(_net("ff eN => syn fac MN[15]", "ff eN => syn MN[15]")
                                    + "#" * (L.MAX_TEXT_BYTES - 200) + "\n")
        inputs["word.snn"] = {"bytes": (t / "word.snn").stat().st_size}
        for name, f in [("BVH at the frames, duration limits", "frames.bvh"),
                        ("BVH at the values limit", "values.bvh"), ("BVH near the file-size limit", "bytes.bvh"),
                        ("BVH at the DOF-seconds limit", "dofseconds.bvh"), ("BVH at the joints limit", "joints.bvh"),
                        ("DeepMimic at the JSON-size limit", "bytes.txt"), ("GLB at the values limit", "values.glb"),
                        ("GLB at the file-size limit", "big.glb"), ("glTF at the JSON-size limit", "json.gltf")]:
            cases[f"accepted: motion info, {name} ({f})"] = ["motion", "info", str(t / f)]
        for name, f in [("CSV at the frames, duration limits", "frames.csv"), ("CSV at the values limit",
                                                                               "values.csv"),
                        ("CSV at the joints limit", "joints.csv")]:
            cases[f"accepted: motion info, {name} ({f})"] = ["motion", "info", str(t / f), "--units", "deg"]
        cases[f"accepted: synthesize {L.MAX_KEYFRAMES - 1:,} keyframes over {inputs['many.csv']['last_s']:.0f} s"] = [
            "synthesize", str(ctl), str(t / "many.csv"), "-o", out]
        syn_s = 0.99 * L.MAX_DOF_SECONDS / 31
        syn_fps = int(0.99 * L.MAX_VALUES / 31 / syn_s)
        cases[f"accepted: synthesize at the values limit ({syn_s:.0f} s at {syn_fps:,} fps)"] = [
            "synthesize", str(ctl), str(t / "keys.csv"), "-o", out, "--duration", f"{syn_s:.2f}", "--fps", str(syn_fps)]
        stdin_cases = {"standard input just under its limit (then refused by the word parser's character limit)":
                       (["parse", "-"], t / "word.snn")}
        if not args.quick:  # the largest runs the limits accept
            cases[f"accepted: simulate {accepted_s:.0f} s of 2 x MN[1000] (at the recording limit)"] = [
                "simulate", str(t / "big.snn"), "--duration", f"{accepted_s:g}", "--input", "sine:0.5:1"]
            rows = int(0.999 * L.MAX_DURATION * 30) + 1
            inputs["fit1.csv"] = _write_sine_csv(t / "fit1.csv", rows, 1, rng)
            dofs = int(L.MAX_DOF_SECONDS // L.MAX_DURATION)
            inputs["fitn.csv"] = _write_sine_csv(t / "fitn.csv", rows, dofs, rng)
            cases["accepted: fit 1 DOF of a clip at the duration limit (--workers 1)"] = [
                "fit", str(t / "fit1.csv"), "--units", "deg", "--workers", "1", "--no-progress", "-o",
                str(t / "f1.json")]
            cases[f"accepted: fit {dofs} DOFs at the duration and DOF-seconds limits (--workers 1 --limit 30)"] = [
                "fit", str(t / "fitn.csv"), "--units", "deg", "--workers", "1", "--limit", "30", "--no-progress",
                "-o", str(t / "fn.json")]
        results = {}
        for name, argv in cases.items():
            results[name] = r = _run(argv)
            print(f"{name}: exit {r['exit']}, {r['seconds']:.2f} s, peak {r['peak_mb']:.0f} MB  {r['message'][:110]}",
                  flush=True)
        for name, (argv, stdin) in stdin_cases.items():
            results[name] = r = _run(argv, stdin=stdin)
            print(f"{name}: exit {r['exit']}, {r['seconds']:.2f} s, peak {r['peak_mb']:.0f} MB  {r['message'][:110]}",
                  flush=True)
    worst = max(r["peak_mb"] for r in results.values())
    expected = all(r["exit"] == (0 if k.startswith("accepted") else 2) for k, r in results.items())
    table = "\n".join(["| case | exit | time (s) | peak memory (MB) |", "|---|---|---|---|",
                       *[f"| {k} | {r['exit']} | {r['seconds']:.2f} | {r['peak_mb']:.0f} |"
                         for k, r in results.items()]])
    print(table)
    print(f"worst peak {worst:.0f} MB (target < {TARGET_PEAK_MB} MB); exit statuses as expected: {expected}")
    limits = {n: getattr(L, n) for n in L.__all__ if n.startswith(("MAX_", "MIN_"))}
    P.save_results(args.out, NAME, None, {"cases": results, "inputs": inputs, "limits": limits, "worst_peak_mb": worst,
                                          "target_peak_mb": TARGET_PEAK_MB, "met": worst < TARGET_PEAK_MB and expected,
                                          "table": table}, args)


if __name__ == "__main__":
    main()
