"""Bad motion files given to ``snnctl fit`` and ``snnctl reconstruct``: a clean error before any work, and no
controller file written. (The readers' own catalogue is tests/motion/test_motion_bad_input.py.)"""

import json

import pytest
from bad_input_cases import case, case_timeout, check, fitted_fixture, word_file_fixture  # noqa: F401 - fixtures
from motion_inputs import doc_with, key_times

BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Knee
  {
    OFFSET 0 -1 0
    CHANNELS 2 Xrotation Zrotation
    End Site
    {
      OFFSET 0 -1 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.1
0 1 0 10 20 30 5 6
0 1 0 11 21 31 6 7
0 1 0 12 22 32 7 8
"""


def _flat(n):
    joints = "".join(f"  JOINT J{i}\n  {{\n    OFFSET 0 1 0\n    CHANNELS 1 Zrotation\n    End Site\n    {{\n"
                     f"      OFFSET 0 1 0\n    }}\n  }}\n" for i in range(n))
    return (f"HIERARCHY\nROOT Hips\n{{\n  OFFSET 0 0 0\n  CHANNELS 3 Zrotation Yrotation Xrotation\n{joints}}}\n"
            f"MOTION\nFrames: 2\nFrame Time: 0.1\n" + (" ".join(["1"] * (n + 3)) + "\n") * 2)


DM = json.dumps({"Loop": "wrap", "Frames": [[0.1] + [0.0] * 3 + [1, 0, 0, 0] + [0.0] * 36] * 2})
FIT = ["fit", "{tmp}/m", "--no-progress", "--workers", "1", "-o", "{tmp}/c.json"]


def _fit(id, name, content, *words, marks=(), strict=False, units=False):
    argv = ([a.replace("{tmp}/m", "{tmp}/" + name) for a in FIT] + (["--strict"] if strict else [])
            + (["--units", "deg"] if units else []))
    c = case(id, argv, name, *words, files={name: content})
    return pytest.param(*c.values, id=c.id, marks=marks)


CASES = [
    _fit("bvh-truncated", "t.bvh", BVH[:BVH.index("MOTION")], "MOTION"),
    _fit("bvh-empty", "t.bvh", "", "empty"),
    _fit("bvh-zero-frames", "t.bvh", BVH.replace("Frames: 3", "Frames: 0"), "0 frames"),
    _fit("bvh-frames-missing-strict", "t.bvh", BVH.replace("Frames: 3", "Frames: 5"), "frames", strict=True),
    _fit("bvh-frame-time-negative", "t.bvh", BVH.replace("Frame Time: 0.1", "Frame Time: -1"), "Frame Time"),
    _fit("bvh-frame-time-zero", "t.bvh", BVH.replace("Frame Time: 0.1", "Frame Time: 0"), "Frame Time"),
    _fit("bvh-frame-time-nan", "t.bvh", BVH.replace("Frame Time: 0.1", "Frame Time: nan"), "Frame Time"),
    _fit("bvh-frame-time-1e8", "t.bvh", BVH.replace("Frame Time: 0.1", "Frame Time: 1e8"), "Frame Time"),
    _fit("bvh-frame-time-1e-300", "t.bvh", BVH.replace("Frame Time: 0.1", "Frame Time: 1e-300"), "Frame Time"),
    _fit("bvh-frame-count-huge", "t.bvh", BVH.replace("Frames: 3", "Frames: " + "9" * 400), "frames"),
    _fit("bvh-value-401-digits", "t.bvh", BVH.replace("0 1 0 11 21", "0 1 0 " + "1" * 401 + " 21"), "frame"),
    _fit("bvh-value-text", "t.bvh", BVH.replace("0 1 0 11 21", "0 1 0 eleven 21"), "expected a number"),
    _fit("bvh-value-inf", "t.bvh", BVH.replace("0 1 0 11 21", "0 1 0 inf 21"), "finite"),
    _fit("bvh-short-row", "t.bvh", BVH.replace("0 1 0 11 21 31 6 7", "0 1 0 11 21 31 6"), "values"),
    _fit("bvh-channels", "t.bvh", BVH.replace("CHANNELS 2", "CHANNELS 3"), "channels"),
    _fit("bvh-offset-inf", "t.bvh", BVH.replace("OFFSET 0 -1 0\n    CHANNELS", "OFFSET 0 inf 0\n    CHANNELS"),
         "finite"),
    _fit("bvh-binary", "t.bvh", b"\xff\xfeHIER", "UTF-8"),
    _fit("bvh-is-json", "t.bvh", DM, "JSON"),
    _fit("bvh-too-many-joints", "t.bvh", _flat(15_000), "joints of the hierarchy",
         "more than 30,000 is over the limit"),
    _fit("bvh-frames-5000-digits", "t.bvh", BVH.replace("Frames: 3", "Frames: " + "9" * 5000), "5,000 digits"),
    _fit("bvh-long", "t.bvh", BVH.replace("Frames: 3", "Frames: 1000000").replace("Frame Time: 0.1", "Frame Time: 10"),
         "duration of the motion", "over the limit of 240 s"),
    _fit("deepmimic-not-json", "t.txt", BVH, "JSON"),
    _fit("deepmimic-no-frames", "t.txt", '{"Loop": "wrap"}', "Frames"),
    _fit("deepmimic-zero-frames", "t.txt", '{"Frames": []}', "zero frames"),
    _fit("deepmimic-short-frame", "t.txt", '{"Frames": [[0.1, 1, 2]]}', "frame 0"),
    _fit("deepmimic-nan", "t.txt", '{"Frames": [[NaN' + ", 1" * 43 + "]]}", "finite"),
    _fit("deepmimic-401-digits", "t.txt", DM.replace("[0.1, 0.0", "[0.1, " + "1" * 401, 1), "frame"),
    _fit("deepmimic-frame-time-1e8", "t.txt", DM.replace("[0.1,", "[1e8,"), "frame"),
    _fit("deepmimic-frames-text", "t.txt", '{"Frames": "many"}', "Frames"),
    _fit("deepmimic-quaternion", "t.txt", '{"Frames": [[0.1' + ", 0" * 43 + "]]}", "quaternion"),
    _fit("csv-no-units", "t.csv", "time,Wrist.x\n0,1\n0.1,2\n", "units"),
    _fit("csv-empty", "t.csv", "", "t.csv"),
    _fit("csv-no-time", "t.csv", "t,Wrist.x\n0,1\n", "time"),
    # the long table that made fit ask for 74 GiB, and its glTF twin
    _fit("csv-long", "t.csv", "time,Wrist.x\n0,0\n1e6,1\n", "duration of the motion: 1,000,000 s", units=True),
    _fit("csv-inf-long", "t.csv", "time,Wrist.x\n-1.7e308,0\n1.7e308,1\n", "duration of the motion: inf s",
         units=True),
    _fit("gltf-long", "t.glb", key_times([i / 30 for i in range(38)] + [1e6]), "duration of the motion: 1,000,000 s"),
    _fit("gltf-node-cycle", "t.glb", doc_with(lambda d: d["nodes"][1].setdefault("children", []).append(0)),
         "cycle through node 0"),
    _fit("deepmimic-5000-digit-integer", "t.txt", DM.replace("[0.1, 0.0", "[0.1, " + "9" * 5000, 1), "frame 0, value 1",
         "5,000 digits"),
    _fit("deepmimic-key-twice", "t.txt", DM.replace('"Loop": "wrap"', '"Frames": [], "Loop": "wrap"'),
         "'Frames' appears twice"),
    _fit("unknown-extension", "t.xyz", "x", "unknown motion file extension"),
    case("reconstruct-bad-motion", ["reconstruct", "{ctl}", "{tmp}/t.bvh", "-o", "{tmp}/r.bvh"], "t.bvh",
         files={"t.bvh": BVH.replace("Frames: 3", "Frames: 0")}),
    case("reconstruct-missing-motion", ["reconstruct", "{ctl}", "{tmp}/none.bvh", "-o", "{tmp}/r.bvh"],
         "no such file"),
]


@pytest.mark.parametrize("c", CASES)
def test_bad_motion(c, tmp_path, capsys, fitted):
    check(c, tmp_path, capsys, ctl=fitted)
