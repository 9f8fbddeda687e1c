"""The limits of snnctl.limits, for every reader and command: each refused with ResourceLimitError naming the file,
the quantity, its value and the limit, before the arrays it would cost are built.

The inputs are small: a header that declares too many frames, a key time far out, a sparse file that only claims
its size. Where a limit can only be counted (the rows of a table), the reader's limit is lowered for the test."""

import json
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from bad_input_cases import case, case_timeout, check, fitted_fixture  # noqa: F401 - fixtures
from motion_inputs import BVH, FRAME, all_counts, glb, key_times

import snnctl.limits as L
from snnctl.cli import main
from snnctl.errors import ResourceLimitError
from snnctl.motion import load_motion, parse_bvh
from snnctl.search import load_controllers

ROOT = Path(__file__).resolve().parents[2]


def _bvh_flat(n, frames, frame_time):
    """A BVH of a root and ``n`` one-channel joints (each with an end site) declaring ``frames`` frames."""
    joints = "".join(f"JOINT J{i}\n{{\nOFFSET 0 1 0\nCHANNELS 1 Zrotation\nEnd Site\n{{\nOFFSET 0 1 0\n}}\n}}\n"
                     for i in range(n))
    return (f"HIERARCHY\nROOT R\n{{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n{joints}}}\nMOTION\n"
            f"Frames: {frames}\nFrame Time: {frame_time}\n" + " ".join(["1"] * (n + 3)) + "\n")


def _nested_bvh(depth):
    open_ = "".join(f"JOINT J{i}\n{{\nOFFSET 0 1 0\nCHANNELS 1 Zrotation\n" for i in range(depth))
    return ("HIERARCHY\nROOT R\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n" + open_ + "}\n" * (depth + 1)
            + "MOTION\nFrames: 1\nFrame Time: 0.1\n" + " ".join(["0"] * (depth + 1)) + "\n")


def _csv_times(times, n_dofs=1):
    head = "time," + ",".join(f"J{i}.x" for i in range(n_dofs))
    return head + "\n" + "".join(f"{t}," + ",".join(["1"] * n_dofs) + "\n" for t in times)


def _csv_take(n_dofs, duration, dt=0.1):
    """A table of ``n_dofs`` moving DOFs over ``duration`` seconds (a real take's shape, small in bytes)."""
    t = np.arange(int(round(duration / dt)) + 1) * dt
    rows = [f"{x:g}," + ",".join(f"{10 * np.sin(x + j):.2f}" for j in range(n_dofs)) for x in t]
    return "time," + ",".join(f"J{i}.x" for i in range(n_dofs)) + "\n" + "\n".join(rows) + "\n"


def _dm(durations):
    return json.dumps({"Frames": [[d] + FRAME[1:] for d in durations]})


def _many_joints(n):
    doc = {"asset": {"version": "2.0"}, "nodes": [{"name": f"j{i}"} for i in range(n)],
           "skins": [{"joints": list(range(n))}]}
    return json.dumps(doc)


def _flat_skin(n):
    nodes = [{"name": "Bone", "children": list(range(1, n))}] + [{"name": "Bone"}] * (n - 1)
    return json.dumps({"asset": {"version": "2.0"}, "nodes": nodes, "skins": [{"joints": list(range(n))}]})


def _gltf_chain(depth):
    nodes = [{"name": f"j{i}", "children": [i + 1]} for i in range(depth)] + [{"name": f"j{depth}"}]
    return json.dumps({"asset": {"version": "2.0"}, "nodes": nodes, "skins": [{"joints": list(range(depth + 1))}]})


def _info(id, name, content, *words, units=None):
    argv = ["motion", "info", "{tmp}/" + name] + (["--units", units] if units else [])
    return case(id, argv, name, "over the limit" if not words else words[0], *words[1:], files={name: content})


def _fit(id, name, content, *words, units=None):
    argv = ["fit", "{tmp}/" + name, "-o", "{tmp}/c.json", "--no-progress"] + (["--units", units] if units else [])
    return case(id, argv, *words, files={name: content})


WALK_KEYS = "time,dof,value\n0,RightKnee.z,0\n0.5,RightKnee.z,-40\n"
SYN = ["synthesize", "{ctl}", "{tmp}/k.csv", "-o", "{tmp}/out.bvh"]


def _syn(id, keys, *words, extra=(), name="k.csv"):
    argv = [a.replace("k.csv", name) for a in SYN] + list(extra)
    return case(id, argv, *words, files={name: keys})


CASES = [
    # BVH: every limit from the header, before a frame line is read
    _info("bvh-frames", "a.bvh", BVH.replace("Frames: 2", "Frames: 1000001"), "frames of the motion",
          "1,000,001 is over the limit of 1,000,000"),
    _info("bvh-duration", "a.bvh", BVH.replace("Frames: 2", "Frames: 100").replace("Frame Time: 0.1", "Frame Time: 10"),
          "duration of the motion: 990 s is over the limit of 240 s", "cut"),
    _info("bvh-frame-time-under", "a.bvh", BVH.replace("Frame Time: 0.1", "Frame Time: 1e-9"), ":18:",
          "Frame Time: 1e-09 s is under the limit of 0.0001 s", "10,000 frames per second"),
    _info("bvh-frame-time-over", "a.bvh", BVH.replace("Frame Time: 0.1", "Frame Time: 60"), ":18:",
          "Frame Time: 60 s is over the limit of 10 s"),
    _info("bvh-values", "a.bvh", _bvh_flat(20, 999_999, 0.0001), "values of the motion",
          "22,999,977 is over the limit of 10,000,000"),
    _fit("bvh-one-frame", "a.bvh", _bvh_flat(200, 2000, 0.1), "one frame", "a fit needs"),
    _info("bvh-joints", "a.bvh", _bvh_flat(15_000, 1, 0.1), "joints of the hierarchy",
          "more than 30,000 is over the limit"),
    _info("bvh-nesting", "a.bvh", _nested_bvh(201), "nesting of the hierarchy", "more than 200 levels"),
    _info("bvh-line", "a.bvh", BVH.replace("0 1 0 11 21 31 6 7", "0 " * 2_200_000), "characters of line 20",
          "4,400,000 is over the limit of 4,194,304"),
    _info("bvh-extra-frame-lines", "a.bvh", BVH.replace("Frames: 2", "Frames: 1") + "0 1 0 1 1 1 1 1\n" * 1_000_001,
          "frame lines: more than 1,000,000 is over the limit"),
    # CSV tables
    _info("csv-columns", "a.csv", "time," + ",".join(f"J{i}.x" for i in range(90_001)) + "\n0," + "0," * 90_000 + "0\n",
          "columns of the table: 90,002 is over the limit of 90,001", units="deg"),
    _info("csv-duration", "a.csv", _csv_times([0, 0.1, 1e6]), "duration of the motion: 1,000,000 s", units="deg"),
    _info("csv-duration-inf", "a.csv", _csv_times([-1.7e308, 1.7e308]), "duration of the motion: inf s", units="deg"),
    _info("csv-frame-time", "a.csv", _csv_times([0, 1e-6, 2e-6]), "frame time (the median step of the time column)",
          "under the limit of 0.0001 s", units="deg"),
    _fit("csv-dof-seconds", "a.csv", _csv_take(40, 200.0), "DOF-seconds of the fit",
         "8,000 is over the limit of 6,000", "--dofs", units="deg"),
    _info("csv-line", "a.csv", "time,J.x\n0," + "1 " * 2_200_000 + "\n", "characters of line 2", units="deg"),
    # DeepMimic clips
    _info("dm-duration", "a.txt", _dm([9.0] * 40), "duration of the motion: 351 s is over the limit of 240 s"),
    _info("dm-frame-duration-over", "a.txt", _dm([1e8] * 3), "frame 0, value 0",
          "100,000,000 s is over the limit of 10 s"),
    _info("dm-frame-duration-under", "a.txt", _dm([1e-9] * 3), "frame 0, value 0", "under the limit of 0.0001 s"),
    _info("dm-nesting", "a.txt", "[" * 65 + "]" * 65, "nesting depth of the JSON document: 65 is over the limit of 64"),
    # glTF: from the accessors' counts, before a value is read
    _info("gltf-frames", "a.glb", all_counts(1_000_001), "frames of the motion", "1,000,001 is over the limit"),
    _info("gltf-values", "a.glb", all_counts(200_000), "values of the motion's animation channels",
          "over the limit of 10,000,000"),
    _info("gltf-duration", "a.glb", key_times([i / 30 for i in range(38)] + [1e6]),
          "duration of the motion: 1,000,000 s"),
    _info("gltf-frame-time", "a.glb", key_times([i * 1e-6 for i in range(39)]), "median step",
          "under the limit of 0.0001 s"),
    _fit("gltf-dof-seconds", "a.glb", key_times([i / 30 for i in range(38)] + [200.0]), "DOF-seconds of the fit"),
    _info("gltf-joints", "a.gltf", _many_joints(30_001), "joints of the skin: 30,001 is over the limit of 30,000"),
    _info("gltf-nesting", "a.gltf", _gltf_chain(201), "nested more than 200 levels"),
    _info("gltf-29999-joints-of-one-name", "a.gltf", _flat_skin(29_999), "no animation"),  # named in linear time
    # keyframe tables and snnctl synthesize
    _syn("keys-time", WALK_KEYS.replace("0.5,", "1e7,"), "k.csv:3", "keyframe time: 10,000,000 s is over the limit"),
    _syn("keys-angle", WALK_KEYS.replace("-40", "1e300"), "k.csv:3", "keyframe angle", "over the limit of 100,000"),
    _syn("keys-count", "time,dof,value\n" + "".join(f"{i / 1000},RightKnee.z,0\n" for i in range(100_001)),
         "k.csv:100002", "more than 100,000"),
    _syn("keys-json-nesting", "[" * 100_000 + "]" * 100_000, "k.json", "nesting depth", "100,000",
         name="k.json"),
    _syn("keys-json-nesting-2000", "[" * 2000 + "]" * 2000, "nesting depth", name="k.json"),
    _syn("synthesize-duration-1e9", WALK_KEYS, "--duration: 1,000,000,000 s is over the limit of 240 s",
         extra=["--duration", "1e9"]),
    _syn("synthesize-fps-1e9", WALK_KEYS, "--fps: 1,000,000,000 fps is over the limit of 10,000 fps",
         extra=["--fps", "1e9"]),
    _syn("synthesize-fps-1e-9", WALK_KEYS, "--fps", "under the limit of 0.1", extra=["--fps", "1e-9"]),
    _syn("synthesize-frames", WALK_KEYS, "the synthesized motion: frames of the motion: 2,389,762",
         extra=["--duration", "239", "--fps", "9999"]),
    _syn("synthesize-values", WALK_KEYS, "the synthesized motion: values of the motion",
         extra=["--duration", "239", "--fps", "2000"]),
    # a word: its file
    case("word-file", ["parse", "{tmp}/w.snn"], "w.snn", "size of the text file: 2,000,000 bytes is over the limit",
         files={"w.snn": "# " * 1_000_000}),
]


@pytest.mark.parametrize("c", CASES)
def test_limit(c, tmp_path, capsys, fitted):
    check(c, tmp_path, capsys, ctl=fitted)


@pytest.mark.parametrize("name, limit", [("a.bvh", L.MAX_MOTION_BYTES), ("a.csv", L.MAX_MOTION_BYTES),
                                         ("a.glb", L.MAX_MOTION_BYTES), ("a.txt", L.MAX_JSON_BYTES)])
def test_file_size_is_refused_before_reading(tmp_path, name, limit):
    path = tmp_path / name
    with open(path, "wb") as fh:
        fh.truncate(limit + 1)  # a sparse file: its size is claimed, not written
    tracemalloc.start()
    with pytest.raises(ResourceLimitError, match=rf"{name}: size of the .* file: {limit + 1:,} bytes is over the "
                                                 rf"limit of {limit:,} bytes"):
        load_motion(path, units="deg" if name.endswith(".csv") else None)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 1 << 20


def test_file_size_cli_and_keyframes(tmp_path, capsys, fitted):
    big = tmp_path / "big.bvh"
    with open(big, "wb") as fh:
        fh.truncate(L.MAX_MOTION_BYTES + 1)
    from snnctl.cli import main

    assert main(["motion", "info", str(big)]) == 2
    err = capsys.readouterr().err
    assert err.count("error:") == 1 and "size of the BVH file" in err and "Traceback" not in err
    keys = tmp_path / "k.csv"
    with open(keys, "wb") as fh:
        fh.truncate(L.MAX_KEYFRAME_BYTES + 1)
    assert main(["synthesize", str(fitted), str(keys), "-o", str(tmp_path / "o.bvh")]) == 2
    assert "size of the keyframe table" in capsys.readouterr().err and not (tmp_path / "o.bvh").exists()


@pytest.mark.parametrize("module, name, text, units", [
    ("snnctl.motion.table", "MAX_FRAMES", _csv_times([0, 0.1, 0.2, 0.3]), "deg"),
    ("snnctl.motion.table", "MAX_VALUES", _csv_times([0, 0.1, 0.2, 0.3]), "deg"),
    ("snnctl.motion.deepmimic", "MAX_FRAMES", _dm([0.1] * 4), None),
])
def test_counted_limits(tmp_path, monkeypatch, module, name, text, units):
    """Limits that a file does not declare are counted as it is read; lowered here so a small file is over them."""
    import importlib

    monkeypatch.setattr(importlib.import_module(module), name, 3 if name == "MAX_FRAMES" else 5)
    path = tmp_path / ("a.csv" if units else "a.txt")
    path.write_text(text)
    with pytest.raises(ResourceLimitError, match="over the limit|more than"):
        load_motion(path, units=units)


def test_header_limits_are_checked_before_the_frames_are_allocated():
    """A header that declares a million frames of 20 channels (160 MB as float64) is refused from the header."""
    text = _bvh_flat(20, 999_999, 0.0001)
    tracemalloc.start()
    with pytest.raises(ResourceLimitError, match="values of the motion"):
        parse_bvh(text)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 1 << 20


def test_gltf_counts_are_checked_before_reading(tmp_path):
    path = tmp_path / "a.glb"
    path.write_bytes(all_counts(10**9))
    tracemalloc.start()
    with pytest.raises(Exception, match="1,000,000,000"):
        load_motion(path)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 4 << 20  # the file itself and its JSON, nothing of a billion keys


@pytest.mark.parametrize("data, depth", [(b'{"a": [1, [2, "[[["]]}', 3), (b'"\\"[["', 0), (b'["\\\\"]', 1),
                                         (b'["\\\\\\"]"]', 1), (b"[" + b"\\" * 5_000_001 + b'"]', 1),
                                         (b"[]" * 3_000_000, 1), (b"", 0)])
def test_json_depth(data, depth):
    """Brackets inside strings (with escaped quotes and backslashes, across the 4 MB chunks) do not count."""
    assert L.json_depth(data) == depth


def test_json_limits():
    with pytest.raises(ResourceLimitError, match="size of the JSON document"):
        L.load_json(" " * (L.MAX_JSON_BYTES + 1), source="a.json", what="x")
    assert L.load_json('{"n": 1' + "0" * 400 + "}", source="a.json", what="x")["n"] == float("inf")
    assert repr(L.load_json("[" + "9" * 5000 + "]", source="a.json", what="x")[0]) == "a number of 5,000 digits"
    assert L.load_json("\ufeff[1]", source="a.json", what="x") == [1]


def test_standard_input_is_bounded(tmp_path, capsys, monkeypatch):
    import io

    from snnctl.cli import main

    monkeypatch.setattr("sys.stdin", io.TextIOWrapper(io.BytesIO(b"net " * 600_000)))
    assert main(["parse", "-"]) == 2
    err = capsys.readouterr().err
    assert err.count("error:") == 1 and "<stdin>: size of the standard input: more than the limit of 1,048,576" in err
    monkeypatch.setattr("sys.stdin", io.StringIO("x" * (L.MAX_TEXT_BYTES + 1)))
    assert main(["parse", "-"]) == 2
    assert "size of the standard input" in capsys.readouterr().err
    monkeypatch.setattr("sys.stdin", io.TextIOWrapper(io.BytesIO(b"\xff\xfe\x00")))
    assert main(["parse", "-"]) == 2
    assert "<stdin>: not a UTF-8 text file" in capsys.readouterr().err
    word = "net theta_d -> theta { bus + { ff eN => syn MN[1] } bus - { ff eN => syn MN[1] } }\n"
    monkeypatch.setattr("sys.stdin", io.TextIOWrapper(io.BytesIO(("\ufeff" + word).encode())))
    assert main(["parse", "-"]) == 0  # a byte order mark is skipped


def test_every_limit_is_documented():
    text = (ROOT / "docs" / "limits.md").read_text()
    names = [n for n in L.__all__ if n.startswith(("MAX_", "MIN_"))]
    assert len(names) > 15
    assert [n for n in names if f"`{n}`" not in text] == []


def _aliased_channels(n_joints, n_keys):
    """A GLB of a root and ``n_joints - 1`` children whose rotation channels all read the same two accessors of
    ``n_keys`` keys: the values it makes are counted per channel, so aliasing does not hide them."""
    times = np.arange(n_keys, dtype="<f4") / 30
    quats = np.tile(np.array([0, 0, 0, 1], dtype="<f4"), (n_keys, 1))
    blob = times.tobytes() + quats.tobytes()
    nodes = [{"name": "j0", "children": list(range(1, n_joints))}] + [{"name": f"j{i}"} for i in range(1, n_joints)]
    doc = {"asset": {"version": "2.0"}, "nodes": nodes, "skins": [{"joints": list(range(n_joints))}],
           "buffers": [{"byteLength": len(blob)}],
           "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": times.nbytes},
                           {"buffer": 0, "byteOffset": times.nbytes, "byteLength": quats.nbytes}],
           "accessors": [{"bufferView": 0, "componentType": 5126, "count": n_keys, "type": "SCALAR"},
                         {"bufferView": 1, "componentType": 5126, "count": n_keys, "type": "VEC4"}],
           "animations": [{"samplers": [{"input": 0, "output": 1}],
                           "channels": [{"sampler": 0, "target": {"node": i, "path": "rotation"}}
                                        for i in range(n_joints)]}]}
    return glb(doc, blob)


def test_aliased_glb_channels_are_counted_before_reading(tmp_path):
    path = tmp_path / "alias.glb"
    path.write_bytes(_aliased_channels(1000, 100_000))  # 2 MB that would make 500 million values
    tracemalloc.start()
    with pytest.raises(ResourceLimitError, match="values of the motion's animation channels: 500,000,000 is over"):
        load_motion(path)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 16 << 20
    path.write_bytes(_aliased_channels(3, 30))
    assert load_motion(path).n_dofs == 9  # the same file, small, reads


@pytest.mark.parametrize("name, content, units", [
    ("a.csv", _csv_take(40, 200.0), "deg")])
def test_a_take_over_the_fit_limit_still_reads(tmp_path, capsys, name, content, units):
    """The DOF-seconds limit bounds a fit's 1 ms grid, not reading: such a take is read, described, and fitted a
    few DOFs at a time."""
    (tmp_path / name).write_text(content)
    units_arg = ["--units", units] if units else []
    assert main(["motion", "info", str(tmp_path / name)] + units_arg) == 0
    assert "error" not in capsys.readouterr().err
    assert main(["fit", str(tmp_path / name), "--dofs", "J0.x", "--limit", "3", "--no-progress", "--workers", "1",
                 "-o", str(tmp_path / "c.json")] + units_arg) == 0
    assert "J0.x" in load_controllers(tmp_path / "c.json").entries
