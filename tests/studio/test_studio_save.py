"""Every Save path refuses to write over an input of the session (the motion file, a keyframes file, the
controller file it started from when it saves elsewhere), also through a link; and Save never writes a file
that the controller-file reader refuses."""

import copy
import dataclasses
import json
import os

import numpy as np
import pytest

from conftest import authed
from snnctl.studio.app import create_app

DOF = "RightKnee.z"
ROLES = ["motion file", "keyframes file", "controller file"]


def _fitted(c):
    assert c.post(f"/api/dofs/{DOF}/retrain", json={}).status_code == 200


@pytest.mark.parametrize("what", ROLES)
def test_save_refuses_to_write_over_an_input_and_says_save_as(walk, fake, tmp_path, what):
    """The keyframe session's trap: its save path is one of its inputs (keys.csv -> keys.controllers.json)."""
    src = tmp_path / "keys.controllers.json"
    src.write_text("the input\n")
    app = create_app(walk, engine=fake, controllers_path=src, inputs={what: src}, warm_up=False)
    with authed(app) as c:
        _fitted(c)
        r = c.post("/api/session/save")
        assert r.status_code == 409, r.text
        assert r.json()["detail"] == (f"keys.controllers.json is an input of this session (its {what}, {src}); the "
                                      "studio never writes over an input: use Save as to write a new file")
        r = c.post("/api/session/save-as", json={"name": "keys.edited.json"})
        assert r.status_code == 200 and json.loads((tmp_path / "keys.edited.json").read_text())["entries"][DOF]
        assert c.post("/api/session/save").status_code == 200  # Save now writes the new file
    assert src.read_text() == "the input\n"


@pytest.mark.parametrize("link", ["same", "symlink", "hardlink"])
@pytest.mark.parametrize("what", ROLES)
def test_save_as_refuses_an_input_even_when_asked_to_overwrite(walk, fake, tmp_path, what, link):
    src = tmp_path / "walk.json"
    src.write_text('{"an": "input"}')
    name = "walk.json"
    if link == "symlink":
        name = "planted.json"
        (tmp_path / name).symlink_to(src)
    elif link == "hardlink":
        name = "planted.json"
        os.link(src, tmp_path / name)
    app = create_app(walk, engine=fake, controllers_path=tmp_path / "walk.controllers.json", inputs={what: src},
                     warm_up=False)
    with authed(app) as c:
        _fitted(c)
        for overwrite in (False, True):
            r = c.post("/api/session/save-as", json={"name": name, "overwrite": overwrite})
            assert r.status_code == 409, r.text
            assert r.json()["detail"] == (f"{name} is an input of this session (its {what}, {src}); the studio never "
                                          "writes over an input: choose another name")
        assert c.get("/api/state").json()["controllers_path"] == str(tmp_path / "walk.controllers.json")
    assert src.read_text() == '{"an": "input"}'
    assert (tmp_path / name).read_text() == '{"an": "input"}'
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted({"walk.json", name})  # nothing else written


def test_the_file_a_session_started_from_is_an_input_when_it_saves_elsewhere(walk, fake, tmp_path):
    """As after `make demo`: started from one file, saving to another; the first is never written."""
    start = tmp_path / "walk_controllers.json"
    app = create_app(walk, engine=fake, controllers_path=start, warm_up=False)
    with authed(app) as c:
        _fitted(c)
        assert c.post("/api/session/save").status_code == 200
    original = start.read_bytes()
    app = create_app(walk, controllers=start, engine=fake, controllers_path=tmp_path / "walk.controllers.json",
                     warm_up=False)
    with authed(app) as c:
        assert c.get("/api/state").json()["fitted"] == [DOF]
        r = c.post("/api/session/save-as", json={"name": start.name, "overwrite": True})
        assert r.status_code == 409 and r.json()["detail"] == (
            f"{start.name} is an input of this session (its controller file, {start}); the studio never writes over "
            "an input: choose another name")
        assert c.post("/api/session/save").status_code == 200
    assert start.read_bytes() == original
    # a session that starts from its save file writes it, as documented
    app = create_app(walk, controllers=start, engine=fake, warm_up=False)
    with authed(app) as c:
        assert c.post("/api/session/save").status_code == 200


# ------------------------------------------------------------------------------ only files the reader loads

@pytest.mark.parametrize("field,value", [("error", float("nan")), ("error", -1.0), ("gain", float("inf")),
                                         ("seed", -3)])
def test_save_refuses_controllers_the_reader_would_refuse_and_writes_nothing(client, tmp_path, field, value):
    """However a bad value got into the state, Save, Save as and Download check the file through the reader."""
    _fitted(client)
    assert client.post("/api/session/save").status_code == 200
    saved = (tmp_path / "walk.controllers.json").read_bytes()
    st = client.app.state.studio
    with st.lock:
        if field == "error":
            st.dofs[DOF] = dataclasses.replace(st.dofs[DOF], error=value)
        else:  # past the spec's own check, as a bug could put it there
            spec = copy.copy(st.dofs[DOF].spec)
            object.__setattr__(spec, field, value)
            st.dofs[DOF] = dataclasses.replace(st.dofs[DOF], spec=spec)
    for method, url, body in (("post", "/api/session/save", None),
                              ("post", "/api/session/save-as", {"name": "other.json"}),
                              ("get", "/api/session/controllers.json", None)):
        r = getattr(client, method)(url, **({} if body is None else {"json": body}))
        assert r.status_code == 422, (url, r.text)
        detail = r.json()["detail"]
        assert detail.startswith("cannot save the session: ") and detail.endswith("; nothing was written"), detail
        assert DOF in detail and field in detail, detail
    assert (tmp_path / "walk.controllers.json").read_bytes() == saved
    assert not (tmp_path / "other.json").exists()


def test_what_the_api_accepts_at_its_bounds_saves_a_file_the_cli_and_the_studio_load(client, walk, engine,
                                                                                     tmp_path):
    from snnctl.cli import main
    from snnctl.search import load_controllers
    from snnctl.studio.models import MAX_ANGLE

    d = client.get(f"/api/dofs/{DOF}").json()
    values = [MAX_ANGLE if i % 2 else -MAX_ANGLE for i in range(len(d["trigger_times"]))]
    assert client.put(f"/api/dofs/{DOF}/triggers", json={"times": d["trigger_times"], "values": values}).status_code \
        == 200
    assert client.post(f"/api/dofs/{DOF}/retrain", json={"limit": 3, "seed": 2**31 - 1}).status_code == 200
    assert client.post("/api/session/save").status_code == 200
    path = tmp_path / "walk.controllers.json"
    cs = load_controllers(path)
    assert np.abs(cs.entries[DOF].trigger_values).max() == MAX_ANGLE
    out = tmp_path / "rec.bvh"
    assert main(["reconstruct", str(path), "walk", "-o", str(out)]) == 0
    with authed(create_app(walk, controllers=path, engine=engine, warm_up=False)) as c:
        assert c.get("/api/state").json()["fitted"] == [DOF]


@pytest.mark.parametrize("err", ["ENOSPC", "EROFS", "EACCES"])
def test_a_full_or_read_only_disk_is_a_4xx_and_keeps_the_old_file(walk, fake, tmp_path, monkeypatch, err):
    import errno

    import snnctl._io

    path = tmp_path / "walk.controllers.json"
    app = create_app(walk, engine=fake, controllers_path=path, warm_up=False)
    with authed(app) as c:
        _fitted(c)
        assert c.post("/api/session/save").status_code == 200
        old = path.read_bytes()
        c.put(f"/api/dofs/{DOF}/word", json={"text": "net theta_d -> theta { bus + { ff eN => syn MN[5] } "
                                                     "bus - { ff eN => syn MN[5] } }"})
        code = getattr(errno, err)

        def fail(fd):
            raise OSError(code, os.strerror(code))

        monkeypatch.setattr(snnctl._io.os, "fsync", fail)
        for url, body in (("/api/session/save", None), ("/api/session/save-as", {"name": "new.json"})):
            r = c.post(url, **({} if body is None else {"json": body}))
            assert r.status_code == 400, r.text
            assert r.json()["detail"].endswith(f"cannot write ({os.strerror(code)}); choose a place you can write to")
        assert c.get("/api/state").json()["controllers_path"] == str(path)  # Save as did not move on
    assert path.read_bytes() == old
    assert sorted(p.name for p in tmp_path.iterdir()) == ["walk.controllers.json"]  # no temporary file left
