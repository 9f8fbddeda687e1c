"""Bounded work and no lost data: oversized words and networks, malformed uploads, uploads bounded by the
simulation slots, Save refusing to overwrite controllers of another motion (Save as instead), the model's dt."""

import json

import pytest

from conftest import authed
from snnctl.studio.app import create_app
from snnctl.studio.models import MAX_FF_PATHS

DOF = "RightKnee.z"
WORD = "net theta_d -> theta {{ bus + {{ ff eN => syn MN[{p}] }} bus - {{ ff eN => syn MN[1] }} }}"


def test_a_5000_digit_pool_size_is_a_422_and_keeps_the_connection(client):
    text = WORD.format(p="9" * 5000)
    r = client.put(f"/api/dofs/{DOF}/word", json={"text": text})
    assert r.status_code == 422, r.text
    e = r.json()
    assert "5000 digits" in e["detail"] and e["line"] == 1 and e["column"] == text.index("MN[") + 4
    assert r.headers.get("connection", "keep-alive") != "close"
    assert client.get("/api/revision").status_code == 200


@pytest.mark.parametrize("pool,status", [(1000, 200), (1001, 422)])
def test_pool_size_bounds(client, pool, status):
    r = client.put(f"/api/dofs/{DOF}/word", json={"text": WORD.format(p=pool)})
    assert r.status_code == status, r.text


def test_a_huge_network_is_refused_before_it_is_simulated(client, fake_client):
    ff = " ".join(["ff eN=>syn"] * 900)
    text = f"net theta_d->theta{{bus +{{{ff} MN[1]}}bus -{{{ff} MN[1]}}}}"
    assert len(text) <= 20_000
    for c in (client, fake_client):
        r = c.put(f"/api/dofs/{DOF}/word", json={"text": text})
        assert r.status_code == 422, r.text
        assert "900 feed-forward paths" in r.json()["detail"] and f"at most {MAX_FF_PATHS}" in r.json()["detail"]
    assert client.get(f"/api/dofs/{DOF}").json()["word"] is None


def test_many_motor_synapses_are_refused(fake_client):
    ff = " ".join(["ff eN => syn"] * 30)
    text = f"net theta_d -> theta {{ bus + {{ {ff} MN[1000] }} bus - {{ ff eN => syn MN[1] }} }}"
    r = fake_client.put(f"/api/dofs/{DOF}/word", json={"text": text})
    assert r.status_code == 422 and "30001 motor synapses" in r.json()["detail"], r.text


def _saved_doc(client):
    client.post(f"/api/dofs/{DOF}/retrain", json={})
    return client.get("/api/session/controllers.json").json()


@pytest.mark.parametrize("path,value", [
    (("dofs", DOF, "seed"), "zero"), (("dofs", DOF, "seed"), -1), (("dofs", DOF, "seed"), [0]),
    (("dofs", DOF, "word"), 7), (("dofs", DOF, "word"), None), (("dofs", DOF, "genome"), "x"),
    (("dofs", DOF, "triggers"), [1, 2]), (("dofs", DOF, "triggers", "times"), "a"),
    (("dofs", DOF, "triggers", "times"), [0, "x"]), (("dofs", DOF), []), (("dofs",), [1]),
    (("skipped",), [1, 2]), (("search",), [1]), (("params",), []), (("params", "dt"), "fast"),
    (("duration",), "long"), (("motion",), 5), (("dt",), None), (("dofs", DOF, "error"), "bad"),
    (("dofs", DOF, "word"), WORD.format(p="9" * 5000)),
])
def test_session_load_with_a_field_of_the_wrong_type_is_a_4xx(client, path, value):
    doc = _saved_doc(client)
    node = doc
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    r = client.post("/api/session/load", json=doc)
    assert 400 <= r.status_code < 500, (path, value, r.status_code, r.text)
    assert r.json()["detail"]


def test_session_upload_takes_a_simulation_slot(fake_client):
    doc = _saved_doc(fake_client)
    st = fake_client.app.state.studio
    for _ in range(st.max_sims):
        assert st.sim_slots.acquire(blocking=False)
    try:
        r = fake_client.post("/api/session/load", json=doc)
        assert r.status_code == 429 and "too many simulations" in r.json()["detail"]
    finally:
        for _ in range(st.max_sims):
            st.sim_slots.release()
    assert fake_client.post("/api/session/load", json=doc).status_code == 200


def test_session_upload_naming_other_dofs_is_refused(fake_client):
    doc = _saved_doc(fake_client)
    doc["entries"]["Tail.z"] = dict(doc["entries"][DOF], dof="Tail.z")
    r = fake_client.post("/api/session/load", json=doc)
    assert r.status_code == 422 and "Tail.z" in r.json()["detail"]


# ------------------------------------------------------------------------------ Save and Save as

@pytest.fixture
def other_motion_file(walk, engine, tmp_path):
    """A controller file fitted on another clip (the bundled run), where the studio will save."""
    from snnctl.motion import load_bundled

    run = load_bundled("run")
    path = tmp_path / "walk.controllers.json"
    app = create_app(run, engine=engine, controllers_path=path)
    with authed(app) as c:
        dof = next(d for d in run.dof_names if d.endswith("Knee.z"))
        assert c.post(f"/api/dofs/{dof}/retrain", json={"limit": 5}).status_code == 200
        assert c.post("/api/session/save").status_code == 200
    return path


def test_save_over_a_file_of_another_motion_asks_for_save_as(walk, engine, other_motion_file):
    original = other_motion_file.read_bytes()
    app = create_app(walk, controllers=other_motion_file, engine=engine)
    with authed(app) as c:
        assert c.get("/api/state").json()["fitted"]  # the run's controllers, on the walk's triggers
        c.post(f"/api/dofs/{DOF}/retrain", json={"limit": 5})
        r = c.post("/api/session/save")
        assert r.status_code == 409, r.text
        assert "fitted on motion 'run'" in r.json()["detail"] and "Save as" in r.json()["detail"]
        assert other_motion_file.read_bytes() == original
        r = c.post("/api/session/save-as", json={"name": "walk.edited.controllers.json"})
        assert r.status_code == 200, r.text
        new = other_motion_file.parent / "walk.edited.controllers.json"
        assert r.json()["path"] == str(new) and json.loads(new.read_text())["motion"] == "walk"
        assert c.post("/api/session/save").status_code == 200  # Save now writes the new file
        assert c.get("/api/state").json()["controllers_path"] == str(new)
    assert other_motion_file.read_bytes() == original


@pytest.mark.parametrize("name", ["../x.json", "/etc/x.json", "a/b.json", "x.txt", ".hidden.json", "..json",
                                  "x" * 200 + ".json", "c:\\x.json"])
def test_save_as_takes_a_plain_name_only(fake_client, tmp_path, name):
    r = fake_client.post("/api/session/save-as", json={"name": name})
    assert r.status_code == 422, (name, r.text)
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_save_as_does_not_overwrite_unless_asked(fake_client, tmp_path):
    (tmp_path / "mine.json").write_text("{}")
    r = fake_client.post("/api/session/save-as", json={"name": "mine.json"})
    assert r.status_code == 409 and (tmp_path / "mine.json").read_text() == "{}"
    fake_client.post(f"/api/dofs/{DOF}/retrain", json={})
    assert fake_client.post("/api/session/save-as", json={"name": "a.json"}).status_code == 200
    assert fake_client.post("/api/session/save-as", json={"name": "a.json"}).status_code == 409
    assert fake_client.post("/api/session/save-as", json={"name": "a.json", "overwrite": True}).status_code == 200


# ------------------------------------------------------------------------------ the model's dt

def test_the_session_runs_on_the_controller_files_dt(walk, fake, tmp_path):
    """No time step of the studio's own: a file fitted with dt = 2 ms is simulated with 2 ms."""
    path = tmp_path / "walk.controllers.json"
    app = create_app(walk, engine=fake, controllers_path=path)
    with authed(app) as c:
        c.post(f"/api/dofs/{DOF}/retrain", json={})
        c.post("/api/session/save")
        assert c.get("/api/state").json()["dt"] == 0.001
    doc = json.loads(path.read_text())
    doc["dt"] = 0.002
    path.write_text(json.dumps(doc))
    with authed(create_app(walk, engine=fake, controllers=path)) as c:
        s = c.get("/api/state").json()
        assert s["dt"] == 0.002 and s["fitted"] == [DOF]
        d = c.get(f"/api/dofs/{DOF}").json()
        assert d["plot_t"][1] - d["plot_t"][0] == pytest.approx(5 * 0.002)  # the fake sends every 5th step


def test_bad_words_keep_the_keep_alive_connection(walk, fake):
    """Over a real HTTP/1.1 connection: a 5000-digit pool size is a 422 and the same connection serves on."""
    import http.client
    import socket
    import threading
    import time

    import uvicorn

    app = create_app(walk, engine=fake, token="tok")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    srv = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    th = threading.Thread(target=srv.run, daemon=True)
    th.start()
    for _ in range(400):
        if srv.started:
            break
        time.sleep(0.05)
    try:
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        headers = {"X-Snnctl-Token": "tok", "Content-Type": "application/json"}
        for text in (WORD.format(p="9" * 5000), WORD.format(p="1" + "0" * 4299), "x" * 19_999):
            conn.request("PUT", f"/api/dofs/{DOF}/word", body=json.dumps({"text": text}), headers=headers)
            r = conn.getresponse()
            body = r.read()
            assert r.status == 422, body[:300]
            assert r.getheader("connection", "keep-alive").lower() != "close"
        sock = conn.sock
        conn.request("GET", "/api/revision", headers=headers)
        r = conn.getresponse()
        assert r.status == 200 and json.loads(r.read()) == {"revision": 0}
        assert conn.sock is sock  # the same connection throughout
        conn.close()
    finally:
        srv.should_exit = True
        th.join(10)
