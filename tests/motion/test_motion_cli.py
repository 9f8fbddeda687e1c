import json

from snnctl.cli import main
from snnctl.motion import read_bvh


def test_info_json(capsys):
    assert main(["motion", "info", "walk", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["frames"] == 39 and any(d["name"] == "RightKnee.z" for d in info["dofs"])


def test_triggers_plot(tmp_path):
    out = tmp_path / "t.png"
    assert main(["motion", "triggers", "cmu_01_01", "--dof", "RightArm.x", "--robust", "-o", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_convert_deepmimic_to_bvh(tmp_path):
    out = tmp_path / "walk.bvh"
    assert main(["motion", "convert", "walk", str(out)]) == 0
    assert read_bvh(out).n_frames == 39
    assert main(["motion", "convert", "walk", str(tmp_path / "walk.txt")]) == 2
