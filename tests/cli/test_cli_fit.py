"""``snnctl fit`` and ``snnctl reconstruct`` end to end, and their bad-input exits."""

import json

import pytest

from snnctl.cli import main
from snnctl.motion import read_bvh


@pytest.fixture(scope="module")
def controllers(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "c.json"
    assert main(["fit", "walk", "--dofs", "RightKnee.z,LeftHip.z", "--limit", "30", "--workers", "1",
                 "--no-progress", "-o", str(out)]) == 0
    return out


def test_fit_then_reconstruct_and_transfer(controllers, tmp_path, capsys):
    data = json.loads(controllers.read_text())
    assert sorted(data["dofs"]) == ["LeftHip.z", "RightKnee.z"]
    bvh = tmp_path / "t.bvh"
    assert main(["reconstruct", str(controllers), "turn_left0", "-o", str(bvh), "--report", str(tmp_path / "r")]) == 0
    out = capsys.readouterr().out
    assert "RightKnee.z" in out and "SNN beats cubic on" in out and "/2 DOFs" in out
    rec = read_bvh(bvh)
    assert rec.n_frames == 38 and (tmp_path / "r" / "report.json").exists()


def test_reconstruct_json(controllers, tmp_path, capsys):
    assert main(["reconstruct", str(controllers), "walk", "-o", str(tmp_path / "w.bvh"), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["summary"]["own_motion"] and set(rep["dofs"]) == {"RightKnee.z", "LeftHip.z"}


@pytest.mark.parametrize("argv,message", [
    (["fit", "walk", "--dofs", "RightKnee.q", "-o", "{tmp}/x.json"], "RightKnee.z"),
    (["fit", "walk", "--eps", "3", "-o", "{tmp}/x.json"], "eps = 3.0 is out of range"),
    (["fit", "walk", "--limit", "0", "-o", "{tmp}/x.json"], "limit = 0 is out of range"),
    (["fit", "walk", "--backend", "gpu", "-o", "{tmp}/x.json"], "gpu"),
    (["fit", "nowhere.bvh", "-o", "{tmp}/x.json"], "no such file"),
    (["reconstruct", "{ctl}", "cmu_01_01", "-o", "{tmp}/x.bvh"], "has no DOF 'LeftHip.z', 'RightKnee.z'"),
    (["reconstruct", "{tmp}/none.json", "walk", "-o", "{tmp}/x.bvh"], "no such controller file"),
])
def test_bad_input_exits_2(argv, message, controllers, tmp_path, capsys):
    argv = [a.format(tmp=tmp_path, ctl=controllers) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "x.bvh").exists()
