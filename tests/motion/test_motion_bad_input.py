"""A catalogue of bad motion files, each with the message it must produce; a fuzz test over mutated files."""

import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from snnctl.cli import main
from snnctl.errors import InputFileNotFoundError, MotionError, MotionFormatError, ResourceLimitError, SnnctlError
from snnctl.motion import bundled_path, load_motion

GOOD_BVH = """HIERARCHY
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
Frames: 2
Frame Time: 0.1
0 1 0 10 20 30 5 6
0 1 0 11 21 31 6 7
"""

GOOD_CSV = "time,Wrist.x,Wrist.z\n0,1,2\n0.1,2,3\n0.2,3,4\n"

# (file name, content, expected fragment of the message, extra load_motion kwargs)
CATALOGUE = [
    ("trunc.bvh", GOOD_BVH[:GOOD_BVH.index("MOTION")], "expected 'MOTION'", {}),
    ("trunc2.bvh", GOOD_BVH.rsplit("\n", 2)[0] + "\n", ":19: expected 2 frames", {"strict": True}),
    ("noframe.bvh", GOOD_BVH.rsplit("\n", 3)[0] + "\n", "expected 2 frames (line 17), found none", {}),
    ("trunc3.bvh", GOOD_BVH[:60], "file truncated", {}),
    ("chan.bvh", GOOD_BVH.replace("CHANNELS 2", "CHANNELS 3"), "declares 3 channels", {}),
    ("chan2.bvh", GOOD_BVH.replace("CHANNELS 2", "CHANNELS 1"), "more channel names follow", {}),
    ("cols.bvh", GOOD_BVH.replace("0 1 0 11 21 31 6 7", "0 1 0 11 21 31 6"), ":20: frame 1 has 7 values", {}),
    ("num.bvh", GOOD_BVH.replace("0 1 0 11 21 31 6 7", "0 1 0 11 abc 31 6 7"),
     ":20: frame 1, value 5: expected a number", {}),
    ("nan.bvh", GOOD_BVH.replace("0 1 0 11 21 31 6 7", "0 1 0 11 nan 31 6 7"),
     ":20: frame 1, value 5: expected a finite", {}),
    ("inf.bvh", GOOD_BVH.replace("OFFSET 0 -1 0\n    CHANNELS", "OFFSET 0 inf 0\n    CHANNELS"),
     ":8: OFFSET of 'Knee' must be finite", {}),
    ("zero.bvh", GOOD_BVH.replace("Frames: 2", "Frames: 0"), ":17: the file declares 0 frames", {}),
    ("ft.bvh", GOOD_BVH.replace("Frame Time: 0.1", "Frame Time: -1"), ":18: expected a positive Frame Time", {}),
    ("pos.bvh", GOOD_BVH.replace("CHANNELS 2 Xrotation", "CHANNELS 2 Xposition"), "has position channels",
     {"strict": True}),
    ("fasttime.bvh", GOOD_BVH.replace("Frame Time: 0.1", "Frame Time: 1e-9"),
     ":18: Frame Time: 1e-09 s is under the limit of 0.0001 s (10,000 frames per second)", {}),
    ("slowtime.bvh", GOOD_BVH.replace("Frame Time: 0.1", "Frame Time: 60"),
     "Frame Time: 60 s is over the limit of 10 s", {}),
    ("manyframes.bvh", GOOD_BVH.replace("Frames: 2", "Frames: 99999999"),
     ":17: frames of the motion: 99,999,999 is over the limit of 1,000,000", {}),
    ("json.bvh", '{"Frames": []}', "looks like JSON", {}),
    ("empty.bvh", "", "empty file", {}),
    ("binary.bvh", b"\x00\x9c\xffHIER", "not a UTF-8 text file", {}),
    ("utf16.bvh", "HIERARCHY\n".encode("utf-16"), "the file is UTF-16 text; save it as UTF-8", {}),
    ("notjson.txt", GOOD_BVH, ":1: not valid JSON", {}),
    ("noframes.txt", '{"Loop": "wrap"}', '"Frames" list', {}),
    ("zeroframes.json", '{"Frames": []}', "zero frames", {}),
    ("short.txt", '{"Frames": [[0.1, 1, 2]]}', "frame 0: expected a list of 44 numbers", {}),
    ("nanclip.txt", '{"Frames": [[NaN' + ", 1" * 43 + "]]}", "frame 0, value 0: expected a finite number", {}),
    ("quat.txt", '{"Frames": [[0.1' + ", 0" * 43 + "]]}", "expected a unit quaternion", {}),
    ("dur.txt", '{"Frames": [[0' + ", 1" * 43 + "], [0" + ", 1" * 43 + "]]}", "duration must be positive", {}),
    ("notime.csv", "t,Wrist.x\n0,1\n", "no time column 'time'", {"units": "deg"}),
    ("badcol.csv", "time,wrist\n0,1\n", "expected a DOF name", {"units": "deg"}),
    ("missing.csv", "time,Wrist.x,Wrist.z\n0,1,2\n0.1,2\n", ":3: expected 3 columns as in the header, found 2 (missing",
     {"units": "deg"}),
    ("nonmono.csv", "time,Wrist.x\n0,1\n0.2,2\n0.1,3\n", ":4: column 'time': time must be strictly increasing",
     {"units": "deg"}),
    ("nancsv.csv", "time,Wrist.x\n0,1\n0.1,nan\n", ":3: column 'Wrist.x': expected a finite", {"units": "rad"}),
    ("textcsv.csv", "time,Wrist.x\n0,one\n", "expected a number", {"units": "rad"}),
    ("rows.csv", "time,Wrist.x\n", "zero rows", {"units": "rad"}),
    ("bvh.csv", GOOD_BVH, "looks like BVH", {"units": "deg"}),
    ("clip.xyz", "x", "unknown motion file extension", {}),
]


#: Catalogue entries over a limit of snnctl.limits rather than malformed.
OVER_A_LIMIT = {"fasttime.bvh", "slowtime.bvh", "manyframes.bvh"}


@pytest.mark.parametrize("fname, content, fragment, kwargs", CATALOGUE, ids=[c[0] for c in CATALOGUE])
def test_catalogue(tmp_path, fname, content, fragment, kwargs):
    path = tmp_path / fname
    (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
    with pytest.raises(ResourceLimitError if fname in OVER_A_LIMIT else MotionFormatError) as exc:
        load_motion(path, **kwargs)
    assert fragment in str(exc.value)
    assert str(path) in str(exc.value)


def test_good_files_load(tmp_path):
    (tmp_path / "g.bvh").write_text(GOOD_BVH)
    m = load_motion(tmp_path / "g.bvh")
    assert m.dof_names == ("Hips.z", "Hips.y", "Hips.x", "Knee.x", "Knee.z")
    assert m.skeleton.joint("Knee_End").end_site
    (tmp_path / "g.csv").write_text(GOOD_CSV)
    assert load_motion(tmp_path / "g.csv", units="rad").dof("Wrist.z").tolist() == [2, 3, 4]


def test_units_rules(tmp_path):
    (tmp_path / "g.csv").write_text(GOOD_CSV)
    with pytest.raises(MotionError, match="needs units"):
        load_motion(tmp_path / "g.csv")
    with pytest.raises(MotionError, match="only applies to CSV"):
        load_motion(bundled_path("walk"), units="deg")
    with pytest.raises(InputFileNotFoundError):
        load_motion(tmp_path / "missing.bvh")


def test_cli_exit_status_2(tmp_path, capsys):
    bad = tmp_path / "bad.bvh"
    bad.write_text(GOOD_BVH.replace("Frames: 2", "Frames: 0"))
    assert main(["motion", "info", str(bad)]) == 2
    assert "0 frames" in capsys.readouterr().err
    assert main(["motion", "info", "no_such_clip"]) == 2
    assert main(["motion", "triggers", "walk", "--dof", "Knee.q", "-o", str(tmp_path / "x.png")]) == 2


def _variants():
    texts = {
        "bvh": Path(bundled_path("cmu_01_01")).read_text().splitlines()[:200],  # header + 13 frames
        "txt": json.dumps({"Loop": "wrap", "Frames": json.loads(Path(bundled_path("run")).read_text())["Frames"][:3]},
                          indent=1).splitlines(),
        "csv": GOOD_CSV.splitlines(),
    }
    return {k: ("\n".join(v) + "\n").encode() for k, v in texts.items()}


VARIANTS = _variants()
_fixed = VARIANTS["bvh"].decode().splitlines()
_fixed[_fixed.index("MOTION") + 1] = "Frames: 13"
VARIANTS["bvh"] = ("\n".join(_fixed) + "\n").encode()


def test_fuzz_seeds_are_valid(tmp_path):
    for ext, data in VARIANTS.items():
        (tmp_path / f"s.{ext}").write_bytes(data)
        load_motion(tmp_path / f"s.{ext}", **({"units": "deg"} if ext == "csv" else {}))


@st.composite
def mutated(draw):
    ext = draw(st.sampled_from(sorted(VARIANTS)))
    data = bytearray(VARIANTS[ext])
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["flip", "truncate", "delete_line", "insert"]))
        if not data:
            break
        i = draw(st.integers(0, len(data) - 1))
        if kind == "flip":
            data[i] ^= 1 << draw(st.integers(0, 7))
        elif kind == "truncate":
            del data[i:]
        elif kind == "insert":
            data[i:i] = draw(st.sampled_from([b"nan", b"{", b"}", b"-", b",", b"\n", b"1e999", b" x "]))
        else:
            lines = data.split(b"\n")
            del lines[draw(st.integers(0, len(lines) - 1))]
            data = bytearray(b"\n".join(lines))
    return ext, bytes(data)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=mutated())
def test_fuzz_readers_raise_only_snnctl_errors(tmp_path, case):
    ext, data = case
    path = tmp_path / f"fuzz.{ext}"
    path.write_bytes(data)
    try:
        load_motion(path, **({"units": "deg"} if ext == "csv" else {}))
    except SnnctlError:
        pass
