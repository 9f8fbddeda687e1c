"""snnctl synthesize: a keyframe table → motion (BVH that bvhio reads), the controllers making the in-betweens."""

import json

import numpy as np
import pytest

from snnctl.cli import main
from snnctl.errors import MotionError, ResourceLimitError
from snnctl.motion import load_bundled
from snnctl.motion.load import load_motion
from snnctl.search import load_controllers
from snnctl.search.synthesize import read_keyframes_text, synthesize

KEYS = """# six keyframes: the right knee bends twice, the hip swings once (degrees)
time,dof,value
0.0,RightKnee.z,0
0.4,RightKnee.z,-50
0.8,RightKnee.z,-5
0.3,LeftKnee.z,-40
0.9,LeftKnee.z,0
0.6,RightHip.z,25
"""


def test_six_keyframes_to_a_bvh_that_bvhio_reads(controller_file, tmp_path, capsys):
    bvhio = pytest.importorskip("bvhio")
    keys, out, report = tmp_path / "keys.csv", tmp_path / "keys.bvh", tmp_path / "report"
    keys.write_text(KEYS)
    assert main(["synthesize", str(controller_file), str(keys), "-o", str(out), "--report", str(report)]) == 0
    assert "3 keyed DOFs" in capsys.readouterr().out
    c = bvhio.readAsBvh(str(out))
    walk = load_bundled("walk")
    assert c.FrameCount == int(round(0.9 * walk.fps)) + 1
    m = load_motion(out)
    assert set(walk.dof_names) <= set(m.dof_names)
    knee = np.degrees(m.dof("LeftKnee.z"))
    assert knee.min() < -20 and abs(knee[0]) < 1e-6  # from rest towards its keyframe of -40°
    assert np.degrees(m.dof("RightKnee.z")).min() < -3  # the weak B1 controller moves too
    still = [d for d in m.dof_names if d not in ("RightKnee.z", "LeftKnee.z", "RightHip.z")]
    assert np.allclose(m.select(still).angles, 0.0, atol=1e-6)  # the rest pose
    data = json.loads((report / "report.json").read_text())
    assert data["dofs"]["RightKnee.z"]["n_keyframes"] == 3 and sorted(data["dofs"]) == sorted(
        ["LeftKnee.z", "RightHip.z", "RightKnee.z"])
    assert (report / "synthesis.png").stat().st_size > 5000
    assert "| LeftKnee.z | 2 |" in (report / "report.md").read_text()


def test_keyframes_start_from_rest_and_are_followed(controller_file):
    cs = load_controllers(controller_file)
    keys = read_keyframes_text(KEYS)
    motion, report = synthesize(cs, keys, load_bundled("walk"), fps=100)
    tr = report["tracks"]["LeftKnee.z"]
    assert tr["snn"][0] == 0.0 and tr["target"][0] == pytest.approx(np.radians(-40))  # from rest, towards key 1
    assert motion.n_frames == 91 and report["rest"] and "LeftKnee.z" not in report["rest"]


def test_json_table_and_radians(controller_file):
    rows = [{"time": 0, "dof": "RightKnee.z", "value": 0}, {"time": 0.5, "dof": "RightKnee.z", "value": -0.8}]
    keys = read_keyframes_text(json.dumps(rows), units="rad")
    assert keys["RightKnee.z"][1].tolist() == [0.0, -0.8]
    assert read_keyframes_text(json.dumps({"keyframes": rows}), units="rad").keys() == keys.keys()


@pytest.mark.parametrize("text, match", [
    ("time,dof\n0,Knee.z\n", r"<keyframes>:1: .*lacks the column\(s\) value"),
    ("time,dof,value\n0,Knee.z,abc\n", r"<keyframes>:2: value is 'abc'; expected a number"),
    ("time,dof,value\n-1,Knee.z,0\n", r"<keyframes>:2: time -1.0 is negative"),
    ("time,dof,value\n0,Knee.z,0\n0,Knee.z,1\n", r"<keyframes>:3: a second keyframe of 'Knee.z'"),
    ("[{\"time\": 0}]", r"keyframes\[0\]: expected an object with time, dof and value"),
])
def test_bad_tables_name_the_line_and_field(text, match):
    with pytest.raises(MotionError, match=match):
        read_keyframes_text(text)


def test_unknown_dof_is_a_cli_error(controller_file, tmp_path, capsys):
    keys = tmp_path / "k.csv"
    keys.write_text("time,dof,value\n0,Nose.x,0\n1,Nose.x,10\n")
    out = tmp_path / "k.bvh"
    assert main(["synthesize", str(controller_file), str(keys), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("snnctl synthesize: error: ") and "'Nose.x'" in err and not out.exists()


def test_glb_output_reads_back(controller_file, tmp_path):
    keys, out = tmp_path / "keys.json", tmp_path / "keys.glb"
    keys.write_text(json.dumps([{"time": 0.0, "dof": "LeftKnee.z", "value": 0.0},
                                {"time": 0.5, "dof": "LeftKnee.z", "value": -0.6}]))
    assert main(["synthesize", str(controller_file), str(keys), "-o", str(out), "--units", "rad", "--fps", "50",
                 "--json"]) == 0
    m = load_motion(out)
    assert m.n_frames == 26 and np.degrees(m.dof("LeftKnee.z")).min() < -20


@pytest.mark.parametrize("text, error, match", [
    ("[" * 100_000 + "]" * 100_000, ResourceLimitError, r"<keyframes>: nesting depth of the JSON document: 100,000"),
    ('[{"time": 0, "dof": "Knee.z", "value": 0, "value": 1}]', MotionError, r"the key 'value' appears twice"),
    ('[{"time": ' + "1" * 5000 + ', "dof": "Knee.z", "value": 0}]', MotionError,
     r"keyframes\[0\]: time is a number of 5,000 digits; expected a finite number"),
    ("time,dof,value\n0,Knee.z," + "1" * 5000 + "\n", MotionError, r"<keyframes>:2: value is .*expected a finite"),
    ("time,dof,value\n0,Knee.z," + "x" * 200_000 + "\n", MotionError, r"not a readable CSV keyframe table"),
    ("time,dof,value\n1e7,Knee.z,0\n", ResourceLimitError, r"<keyframes>:2: keyframe time: 10,000,000 s is over"),
    ("time,dof,value\n1,Knee.z,1e300\n", ResourceLimitError, r"keyframe angle: 1e\+300 degrees is over the limit"),
    ('[{"time": 0, "dof": 7, "value": 0}]', MotionError, r"dof is 7; expected a DOF name"),
])
def test_hostile_tables_are_refused(text, error, match):
    with pytest.raises(error, match=match):
        read_keyframes_text(text)


def test_table_with_a_byte_order_mark_reads():
    assert list(read_keyframes_text("\ufefftime,dof,value\n0,Knee.z,0\n")) == ["Knee.z"]


@pytest.mark.parametrize("kwargs, error, match", [
    ({"duration": 1e9}, ResourceLimitError, "duration of the synthesized motion: 1,000,000,000 s is over"),
    ({"fps": 1e9}, ResourceLimitError, "frame rate of the synthesized motion: 1,000,000,000 fps is over"),
    ({"fps": 1e-9}, ResourceLimitError, "under the limit of 0.1"),
    ({"fps": 0.0}, MotionError, "expected a positive number of frames per second"),
    ({"duration": 239.0, "fps": 9999.0}, ResourceLimitError, "frames of the motion: 2,389,762"),
])
def test_synthesis_limits_before_any_work(controller_file, kwargs, error, match):
    cs = load_controllers(controller_file)
    with pytest.raises(error, match=match):
        synthesize(cs, read_keyframes_text(KEYS), load_bundled("walk"), **kwargs)
