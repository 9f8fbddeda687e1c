"""``snnctl fit`` and ``snnctl reconstruct`` end to end, and their bad-input exits."""

import json
import os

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


def test_fit_says_when_it_must_compile_the_simulator(tmp_path, capsys, monkeypatch):
    import snnctl.search.character as character

    monkeypatch.setattr(character, "_simulator_compiled", lambda: False)
    assert main(["fit", "walk", "--dofs", "RightKnee.z", "--limit", "5", "--workers", "1", "--no-progress",
                 "-o", str(tmp_path / "c.json")]) == 0
    assert "compiling the simulator (once" in capsys.readouterr().err
    monkeypatch.setattr(character, "_simulator_compiled", lambda: True)
    assert main(["fit", "walk", "--dofs", "LeftHip.z", "--limit", "5", "--workers", "1", "--no-progress",
                 "-o", str(tmp_path / "d.json")]) == 0
    assert "compiling" not in capsys.readouterr().err


def test_numba_cache_is_per_machine():
    from pathlib import Path

    from snnctl.search.character import _simulator_compiled, warm_simulator
    from snnctl.sim import kernel

    warm_simulator()
    assert _simulator_compiled() is True
    assert Path(kernel._compiled.stats.cache_path).is_relative_to(Path(os.environ["NUMBA_CACHE_DIR"]))
