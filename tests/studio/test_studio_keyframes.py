"""The studio can start from keyframes: the controllers make the in-betweens, the keyframes are the triggers."""

import argparse
from pathlib import Path

import numpy as np
import pytest

from conftest import authed
from snnctl.cli.studio import _from_keyframes
from snnctl.errors import SearchError
from snnctl.motion import load_bundled
from snnctl.search import Execution, SearchSettings, fit_character
from snnctl.studio.app import create_app

DOFS = ["RightKnee.z", "RightHip.z"]
KEYS = "time,dof,value\n0.0,RightKnee.z,-10\n0.4,RightKnee.z,-60\n0.8,RightKnee.z,-15\n1.2,RightKnee.z,-50\n" \
       "0.3,RightHip.z,20\n0.9,RightHip.z,-10\n"


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("keys")
    ctl = d / "walk.json"
    fit_character(load_bundled("walk"), SearchSettings.preset("refine", limit=30, tune=False), dofs=DOFS, out=ctl,
                  execution=Execution(workers=1, progress=False))
    keys = d / "keys.csv"
    keys.write_text(KEYS)
    return ctl, keys


def _args(ctl, keys):
    return argparse.Namespace(controllers=str(ctl), keyframes=str(keys), motion=None, units="deg")


def test_studio_starts_from_keyframes(files):
    ctl, keys = files
    motion, triggers, start = _from_keyframes(_args(ctl, keys))
    assert motion.name == "keys" and start == ctl and set(triggers) == set(DOFS)
    app = create_app(motion, controllers=start, controllers_path=keys.with_suffix(".controllers.json"),
                     triggers=triggers, warm_up=False)
    with authed(app) as c:
        knee = c.get("/api/dofs/RightKnee.z").json()
        assert knee["has_controller"] and knee["trigger_times"][:4] == pytest.approx([0.0, 0.4, 0.8, 1.2])
        assert np.degrees(knee["trigger_values"][:4]) == pytest.approx([-10, -60, -15, -50])
        # the reconstruction is the synthesis: the controllers moved the knee towards the keyframes
        theta = np.degrees(knee["theta"])
        assert theta.min() < -40 and theta.max() > -20
        hip = c.get("/api/dofs/RightHip.z").json()
        assert hip["trigger_times"][:3] == pytest.approx([0.0, 0.3, 0.9])  # from rest at 0 s, as the synthesis
        state = c.get("/api/state").json()
        assert sorted(state["fitted"]) == sorted(DOFS)


def test_keyframes_need_controllers(files, tmp_path):
    _, keys = files
    with pytest.raises(SearchError, match="--keyframes needs --controllers"):
        _from_keyframes(argparse.Namespace(controllers=None, keyframes=str(keys), motion=None, units="deg"))


def test_a_keyframe_session_never_saves_over_its_controllers(files, tmp_path, monkeypatch):
    """`--controllers keys.controllers.json --keyframes keys.csv`: the keyframe session's save file would be its
    controller file. Save refuses (409, use Save as), Save as refuses every input, and the inputs stay as they were.

    The app is the one `snnctl studio` builds (uvicorn's serving loop is replaced by one that hands it over)."""
    import json
    import shutil

    import uvicorn

    from snnctl.cli import main

    ctl, keys = files
    # as if fitted on the keyframe motion itself (same name and duration): only the input rule stops the Save
    motion, _, _ = _from_keyframes(_args(ctl, keys))
    doc = json.loads(ctl.read_text())
    doc.update(motion=motion.name, duration=motion.duration)
    for entry in doc["dofs"].values():
        entry["triggers"] = {"times": [0.0, motion.duration], "values": [0.0, 0.0]}
    (tmp_path / "keys.controllers.json").write_text(json.dumps(doc))
    shutil.copyfile(keys, tmp_path / "keys.csv")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    built = []
    monkeypatch.setattr(uvicorn.Server, "run", lambda self: built.append(self.config.app))
    monkeypatch.chdir(tmp_path)
    assert main(["studio", "walk", "--port", "0", "--controllers", "keys.controllers.json",
                 "--keyframes", "keys.csv"]) == 0
    with authed(built[0]) as c:
        assert c.get("/api/state").json()["controllers_path"] == "keys.controllers.json"
        r = c.post("/api/session/save")
        assert r.status_code == 409, r.text
        assert r.json()["detail"] == ("keys.controllers.json is an input of this session (its controller file, "
                                      "keys.controllers.json); the studio never writes over an input: use Save as "
                                      "to write a new file")
        assert c.app.state.studio.inputs == {"keyframes file": Path("keys.csv"),
                                             "controller file": Path("keys.controllers.json")}
        r = c.post("/api/session/save-as", json={"name": "keys.controllers.json", "overwrite": True})
        assert r.status_code == 409 and r.json()["detail"].endswith("choose another name"), r.text
        r = c.post("/api/session/save-as", json={"name": "keys.edited.json"})
        assert r.status_code == 200 and r.json()["n_controllers"] == 2, r.text
    assert {name: (tmp_path / name).read_bytes() for name in before} == before
