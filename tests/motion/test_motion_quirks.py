"""Real-world quirks: each small file made here loads with one warning saying what was done, and is refused
with strict=True / --strict; broken data is still refused with file:line."""

import json
from pathlib import Path

import numpy as np
import pytest

from snnctl.cli import main
from snnctl.errors import MotionFormatError, MotionWarning
from snnctl.motion import bundled_path, load_motion, read_bvh, write_bvh

BVH = """HIERARCHY
ROOT Hips
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
\tJOINT Chest
\t{
\t\tOFFSET 0 1 0
\t\tCHANNELS 3 Zrotation Yrotation Xrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 1 0
\t\t}
\t}
}
MOTION
Frames: 3
Frame Time: 0.1
0 1 0 10 20 30 5 6 7
0 1 0 11 21 31 6 7 8
0 1 0 12 22 32 7 8 9
"""

BLENDER_STYLE = BVH.replace("CHANNELS 3 Zrotation", "CHANNELS 6 Xposition Yposition Zposition Zrotation").replace(
    "5 6 7\n", "0 1 0 5 6 7\n").replace("6 7 8\n", "0 1.5 0 6 7 8\n").replace("7 8 9\n", "0 2 0 7 8 9\n")


def _dm_clip(scale):
    doc = json.loads(Path(bundled_path("walk")).read_text())
    frames = doc["Frames"][:4]
    frames[2][8:12] = [v * scale for v in frames[2][8:12]]  # Chest quaternion of frame 2
    return json.dumps({"Loop": "wrap", "Frames": frames})


QUIRKS = [
    ("extra.bvh", BVH + "0 1 0 13 23 33 8 9 10\n", ":22: 1 more frame line than the 3 declared on line 17; read the "
     "3 declared frames, ignored the rest", 3),
    ("missing.bvh", BVH.rsplit("\n", 2)[0] + "\n",
     ":20: expected 3 frames (line 17), found 2 (file truncated?); read the 2 frames present", 2),
    ("crlf.bvh", BVH.replace("\n", "\r\n"), ":1: CRLF (Windows) line endings; read them as plain line ends", 3),
    ("tabs.bvh", BVH.replace("0 1 0 11 21 31", "0\t1\t0\t11\t21\t31"), ":20: tabs between the frame values; read "
     "them as spaces", 3),
    ("blender.bvh", BLENDER_STYLE, ":9: 1 joint other than the root ('Chest') has position channels; kept them as "
     "joint translations, written back on output and not fitted", 3),
    ("quat.txt", _dm_clip(0.85), "frame 2, values 8-11: quaternions with norms 0.85 to 0.85 (not 1) for Chest in "
     "frame 2; normalised them to unit length (as DeepMimic does)", 4),
]


@pytest.mark.parametrize("fname, content, message, n_frames", QUIRKS, ids=[q[0] for q in QUIRKS])
def test_quirk_loads_with_one_warning_and_strict_refuses(tmp_path, fname, content, message, n_frames):
    path = tmp_path / fname
    path.write_bytes(content.encode())
    with pytest.warns(MotionWarning) as caught:
        m = load_motion(path)
    assert len(caught) == 1
    assert str(caught[0].message) == f"{path}{'' if message.startswith(':') else ': '}{message}"
    assert m.n_frames == n_frames
    with pytest.raises(MotionFormatError, match="refused: strict reading") as exc:
        load_motion(path, strict=True)
    assert str(path) in str(exc.value)


@pytest.mark.parametrize("fname, content, message, n_frames", QUIRKS[:2], ids=[q[0] for q in QUIRKS[:2]])
def test_cli_prints_the_warning_and_strict_exits_2(tmp_path, capsys, fname, content, message, n_frames):
    path = tmp_path / fname
    path.write_bytes(content.encode())
    assert main(["motion", "info", str(path)]) == 0
    err = capsys.readouterr().err
    assert err.startswith("snnctl motion: warning: ") and message in err and len(err.splitlines()) == 1
    assert main(["motion", "info", str(path), "--strict"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("snnctl motion: error: ") and "Traceback" not in err


def test_joint_positions_are_kept_and_written_back(tmp_path):
    path = tmp_path / "blender.bvh"
    path.write_text(BLENDER_STYLE)
    with pytest.warns(MotionWarning):
        m = read_bvh(path)
    assert m.dof_names == ("Hips.z", "Hips.y", "Hips.x", "Chest.z", "Chest.y", "Chest.x")  # positions are no DOF
    np.testing.assert_array_equal(m.joint_positions["Chest"][:, 1], [1.0, 1.5, 2.0])
    out = tmp_path / "out.bvh"
    write_bvh(m, out)
    with pytest.warns(MotionWarning):
        back = read_bvh(out)
    np.testing.assert_array_equal(back.joint_positions["Chest"], m.joint_positions["Chest"])
    assert back.skeleton.joint("Chest").channels == m.skeleton.joint("Chest").channels


def test_quaternions_are_normalised(tmp_path):
    good, bad = tmp_path / "good.txt", tmp_path / "bad.txt"
    good.write_text(_dm_clip(1.0))
    bad.write_text(_dm_clip(0.85))
    with pytest.warns(MotionWarning):
        m = load_motion(bad)
    np.testing.assert_allclose(m.angles, load_motion(good).angles, atol=1e-12)


def test_broken_data_is_still_refused_with_the_line(tmp_path):
    path = tmp_path / "broken.bvh"
    path.write_text(BVH.replace("0 1 0 11 21 31 6 7 8", "0 1 0 11 21 31 6 x 8"))
    with pytest.raises(MotionFormatError, match=r"broken.bvh:20: frame 1, value 8: expected a number"):
        load_motion(path)


def test_flat_ten_thousand_joint_hierarchy_reads(tmp_path):
    # linear-time hierarchy reading (the time is measured in validation/bench_motion_io.py)
    n = 10_000
    body = "".join(f"JOINT J{k}\n{{\nOFFSET 0 1 0\nCHANNELS 1 Zrotation\nEnd Site\n{{\nOFFSET 0 1 0\n}}\n}}\n"
                   for k in range(n))
    text = ("HIERARCHY\nROOT R\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n" + body + "}\nMOTION\nFrames: 1\n"
            "Frame Time: 0.1\n" + " ".join(["0"] * (n + 1)) + "\n")
    path = tmp_path / "flat.bvh"
    path.write_text(text)
    m = read_bvh(path)
    assert m.n_dofs == n + 1 and len(m.skeleton.children("R")) == n
