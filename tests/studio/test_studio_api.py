"""Every endpoint of the studio's API, good and bad requests. A bad request is a 4xx with a message, never a 500."""

import json

import numpy as np
import pytest

from snnctl.search import Execution, SearchSettings

DOF = "RightKnee.z"


def test_health_and_motion(client, walk):
    h = client.get("/api/health").json()
    assert h["ok"] and h["motion"] == "walk" and h["engine"] == "snnctl.studio.engine"
    m = client.get("/api/motion").json()
    assert m["dof_names"] == list(walk.dof_names)
    assert len(m["angles"]) == walk.n_frames and len(m["angles"][0]) == walk.n_dofs
    assert m["times"][0] == 0.0 and m["rotation_orders"]["RightHip"] == "ZYX"
    assert {j["name"] for j in m["joints"]} >= {"Root", "Neck_End", "RightKnee"}


def test_state_starts_unfitted_and_follows_reference(client, walk):
    s = client.get("/api/state").json()
    assert s["fitted"] == [] and not s["can_undo"]
    assert np.allclose(s["angles"], walk.angles)
    assert client.get("/api/revision").json() == {"revision": s["revision"]}


def test_dof_detail_has_algorithm1_triggers(client, walk):
    d = client.get(f"/api/dofs/{DOF}").json()
    assert d["trigger_times"][0] == 0.0
    assert d["trigger_times"][-1] == pytest.approx(walk.duration)
    assert len(d["target"]) == len(d["times"]) == walk.n_frames
    assert d["word"] is None and d["theta"] is None


def test_retrain_fits_and_updates_state(client, walk):
    r = client.post(f"/api/dofs/{DOF}/retrain", json={})
    assert r.status_code == 200, r.text
    d = r.json()
    assert d["word"].startswith("net theta_d -> theta") and len(d["genome"]) == 7
    assert 0 <= d["error"] < 1 and len(d["theta"]) == walk.n_frames
    s = client.get("/api/state").json()
    assert s["fitted"] == [DOF] and s["can_undo"]
    col = walk.dof_names.index(DOF)
    assert np.allclose(np.array(s["angles"])[:, col], d["theta"])


def test_retrain_without_body_uses_defaults(client):
    assert client.post(f"/api/dofs/{DOF}/retrain").status_code == 200


def test_trigger_edit_marks_stale_and_retrain_changes_reconstruction(client, walk):
    before = client.post(f"/api/dofs/{DOF}/retrain", json={}).json()
    times = before["trigger_times"]
    new = sorted(times + [0.3, 0.7])
    d = client.put(f"/api/dofs/{DOF}/triggers", json={"times": new}).json()
    assert d["trigger_times"] == pytest.approx(new) and d["stale"]
    assert d["trigger_values"][new.index(0.3)] == pytest.approx(np.interp(0.3, walk.times, walk.dof(DOF)))
    after = client.post(f"/api/dofs/{DOF}/retrain", json={}).json()
    assert not after["stale"]
    assert not np.allclose(before["theta"], after["theta"])


def test_trigger_values_can_be_set(client):
    d = client.get(f"/api/dofs/{DOF}").json()
    vals = list(d["trigger_values"])
    vals[1] += 0.1
    d2 = client.put(f"/api/dofs/{DOF}/triggers", json={"times": d["trigger_times"], "values": vals}).json()
    assert d2["trigger_values"][1] == pytest.approx(vals[1])


def test_word_edit_resimulates(client):
    fit = client.post(f"/api/dofs/{DOF}/retrain", json={}).json()
    word = fit["word"]
    text = word.replace("MN[", "MN[1", 1) if "MN[1]" not in word else word.replace("MN[1]", "MN[35]", 1)
    r = client.put(f"/api/dofs/{DOF}/word", json={"text": text})
    assert r.status_code == 200, r.text
    d = r.json()
    assert d["word"] != fit["word"] and not np.allclose(d["theta"], fit["theta"])


def test_undo_restores_last_edit(client):
    d0 = client.get(f"/api/dofs/{DOF}").json()
    client.put(f"/api/dofs/{DOF}/triggers", json={"times": sorted(d0["trigger_times"] + [0.42])})
    r = client.post("/api/undo")
    assert r.status_code == 200 and r.json()["dof"] == DOF and not r.json()["can_undo"]
    assert client.get(f"/api/dofs/{DOF}").json()["trigger_times"] == d0["trigger_times"]
    r = client.post("/api/undo")
    assert r.status_code == 409 and "nothing to undo" in r.json()["detail"]


def test_session_save_download_load_roundtrip(client, tmp_path, walk):
    fit = client.post(f"/api/dofs/{DOF}/retrain", json={}).json()
    r = client.post("/api/session/save")
    assert r.status_code == 200, r.text
    assert r.json()["n_controllers"] == 1
    saved = tmp_path / "walk.controllers.json"
    assert saved.is_file()
    doc = client.get("/api/session/controllers.json").json()
    assert doc == json.loads(saved.read_text())
    client.post("/api/undo")  # forget the fit
    assert client.get("/api/state").json()["fitted"] == []
    r = client.post("/api/session/load", json=doc)
    assert r.status_code == 200, r.text
    d = client.get(f"/api/dofs/{DOF}").json()
    assert d["word"] == fit["word"] and np.allclose(d["theta"], fit["theta"], atol=1e-9)


def test_saved_file_is_read_by_the_search_layer(client, tmp_path):
    from snnctl.search import load_controllers
    from snnctl.sim import DEFAULT_PARAMS

    client.post(f"/api/dofs/{DOF}/retrain", json={})
    client.post("/api/session/save")
    cs = load_controllers(tmp_path / "walk.controllers.json")
    assert list(cs.entries) == [DOF] and cs.motion == "walk"
    assert cs.dt == DEFAULT_PARAMS.dt and cs.model_params() == DEFAULT_PARAMS


def test_startup_from_controller_file(walk, engine, tmp_path, client):
    from conftest import authed
    from snnctl.studio.app import create_app

    client.post(f"/api/dofs/{DOF}/retrain", json={})
    client.post("/api/session/save")
    app = create_app(walk, controllers=tmp_path / "walk.controllers.json", engine=engine)
    with authed(app) as c2:
        s = c2.get("/api/state").json()
        assert s["fitted"] == [DOF] and s["started_from"].endswith("walk.controllers.json")


def test_export_bvh_is_the_reconstruction(client, walk):
    from snnctl.motion import parse_bvh

    fit = client.post(f"/api/dofs/{DOF}/retrain", json={}).json()
    r = client.get("/api/export.bvh")
    assert r.status_code == 200 and "attachment" in r.headers["content-disposition"]
    m = parse_bvh(r.text)
    assert np.allclose(m.dof(DOF), fit["theta"], atol=1e-6)
    assert np.allclose(m.dof("LeftKnee.z"), walk.dof("LeftKnee.z"), atol=1e-6)


def test_index_and_vendor_files(client):
    html = client.get("/").text
    assert '"three": "/vendor/three/build/three.module.js"' in html and "https://" not in html
    expected = {"/static/js/main.js": ("text/javascript", "createPlot"),
                "/static/js/character.js": ("text/javascript", "export function buildCharacter"),
                "/static/js/plot.js": ("text/javascript", "export function createPlot"),
                "/static/style.css": ("text/css", "#panel-c"),
                "/vendor/three/build/three.module.js": ("text/javascript", "three.core.js"),
                "/vendor/three/build/three.core.js": ("text/javascript", "REVISION"),
                "/vendor/three/examples/jsm/controls/OrbitControls.js": ("text/javascript", "class OrbitControls")}
    for url, (media, marker) in expected.items():
        r = client.get(url, follow_redirects=False)
        assert r.status_code == 200, url  # served, not redirected
        assert r.headers["content-type"].startswith(media), (url, r.headers["content-type"])
        assert marker in r.text, url
    assert "openapi" in client.get("/openapi.json").json()
    assert client.get("/docs").status_code == 404  # FastAPI's page would load scripts from a CDN


# ------------------------------------------------------------------------------------------- bad requests

BAD = [
    ("get", "/api/dofs/RightKnee.q", None, 404, "no DOF 'RightKnee.q'"),
    ("get", "/api/dofs/Rightknee.z", None, 404, "close matches: RightKnee.z"),
    ("put", "/api/dofs/Nope/triggers", {"times": [0, 1.26]}, 404, "no DOF"),
    ("post", "/api/dofs/Nope/retrain", {}, 404, "no DOF"),
    ("put", "/api/dofs/Nope/word", {"text": "net"}, 404, "no DOF"),
    ("put", f"/api/dofs/{DOF}/triggers", {"times": [0, 0.5, 3.0]}, 422, "outside the clip"),
    ("put", f"/api/dofs/{DOF}/triggers", {"times": [-0.5, 0.5, 1.266616]}, 422, "outside the clip"),
    ("put", f"/api/dofs/{DOF}/triggers", {"times": [0.2, 0.5]}, 422, "first trigger must be at 0 s"),
    ("put", f"/api/dofs/{DOF}/triggers", {"times": []}, 422, "at least 1"),
    ("put", f"/api/dofs/{DOF}/triggers", {"times": [0, 1.266616], "values": [1.0]}, 422, "one value per time"),
    ("put", f"/api/dofs/{DOF}/triggers", {"times": ["a"]}, 422, "valid number"),
    ("put", f"/api/dofs/{DOF}/triggers", {"times": [0, 1.266616], "extra": 1}, 422, "Extra inputs"),
    ("put", f"/api/dofs/{DOF}/word", {"text": "net theta_d -> theta { bus + { ff eN => syn MN[1] } }"}, 422,
     "exactly two buses"),
    ("put", f"/api/dofs/{DOF}/word", {"text": ""}, 422, "at least 1 character"),
    ("put", f"/api/dofs/{DOF}/word", {"text": "x" * 20_001}, 422, "at most 20000"),
    ("post", f"/api/dofs/{DOF}/retrain", {"limit": 0}, 422, "greater than or equal to 1"),
    ("post", f"/api/dofs/{DOF}/retrain", {"limit": 10_000}, 422, "less than or equal to 270"),
    ("post", f"/api/dofs/{DOF}/retrain", {"eps": -1}, 422, "greater than or equal to 0"),
    ("post", "/api/session/load", {"format": "nope"}, 422, ""),
    ("post", "/api/session/load", [1, 2], 422, "valid dictionary"),
]


@pytest.mark.parametrize("method,url,body,status,message", BAD, ids=[f"{b[0]} {b[1]} {b[3]}" for b in BAD])
def test_bad_requests_get_4xx_with_message(client, method, url, body, status, message):
    r = getattr(client, method)(url, **({} if body is None else {"json": body}))
    assert r.status_code == status, r.text
    assert message in r.text


def test_word_syntax_error_carries_line_and_column(client):
    text = "net theta_d -> theta {\n    bus + {\n        ff eN => sin\n"
    r = client.put(f"/api/dofs/{DOF}/word", json={"text": text})
    assert r.status_code == 422
    e = r.json()
    assert (e["line"], e["column"]) == (3, 18) and "^" in e["context"] and e["expected"]


def test_non_json_and_malformed_json(client):
    r = client.put(f"/api/dofs/{DOF}/triggers", content=b"{not json", headers={"content-type": "application/json"})
    assert r.status_code == 422
    r = client.post("/api/session/load", content=b"\xff\xfe", headers={"content-type": "application/json"})
    assert 400 <= r.status_code < 500


def test_nan_trigger_times_refused(client):
    r = client.put(f"/api/dofs/{DOF}/triggers", content=b'{"times": [0, NaN, 1.266616]}',
                   headers={"content-type": "application/json"})
    assert 400 <= r.status_code < 500


def test_corrupt_controller_file_is_refused(client):
    r = client.get("/api/session/controllers.json")
    doc = r.json()
    doc.pop(next(iter(doc)))  # drop the first key (format marker)
    r = client.post("/api/session/load", json=doc)
    assert 400 <= r.status_code < 500 and r.json()["detail"]


def test_flat_dof_retrain_is_a_clear_4xx(client, walk):
    flat = [d for d in walk.dof_names if np.ptp(walk.dof(d)) <= 1e-12]
    if not flat:
        pytest.skip("the walking clip has no DOF that never moves")
    r = client.post(f"/api/dofs/{flat[0]}/retrain", json={})
    assert r.status_code == 422 and "never moves" in r.json()["detail"]


def test_dof_panel_shows_err_and_realism_of_the_snn_and_every_baseline(client):
    d = client.post("/api/dofs/RightKnee.z/retrain", json={"seconds": 30}).json()
    m = d["measures"]
    assert set(m) == {"snn", "cubic", "pchip", "linear"}
    assert m["snn"]["err"] == pytest.approx(d["error"])
    for name, row in m.items():
        assert set(row) == {"err", "velocity_error", "peak_timing_error", "sparc_error"}
        assert row["err"] > 0 and row["velocity_error"] > 0
    # editing the triggers makes the numbers stale: the panel hides them until the next retrain
    put = client.put("/api/dofs/RightKnee.z/triggers", json={"times": d["trigger_times"][:1] + d["trigger_times"][-1:]})
    assert put.status_code == 200 and put.json()["measures"] is None


def _drive_of(d, ease):
    from snnctl.motion import Triggers, drive_signal

    tr = Triggers(np.array(d["trigger_times"]), np.array(d["trigger_values"]), np.full(len(d["trigger_times"]), -1))
    return drive_signal(tr, np.array(d["times"]), "ease", d["lead"], ease)


def test_the_eased_drive_keeps_the_controllers_own_ease_through_edits(client, walk):
    from snnctl.motion import Triggers
    from snnctl.motion.drive import fit_ease

    # before any fit: the ease a fit would give, and the target it makes
    u = client.get(f"/api/dofs/{DOF}").json()
    tr = Triggers(np.array(u["trigger_times"]), np.array(u["trigger_values"]), np.full(len(u["trigger_times"]), -1))
    # (the default search's: co-articulated, six numbers)
    assert not u["has_controller"] and u["ease"] == list(fit_ease([(tr, np.array(u["times"]),
                                                                    np.array(u["reference"]))], coarticulated=True))
    np.testing.assert_allclose(u["target"], _drive_of(u, u["ease"]), atol=1e-12)
    d = client.post(f"/api/dofs/{DOF}/retrain", json={}).json()
    assert d["drive"] == "ease" and len(d["ease"]) == 6
    # the retrain fitted the ease on this DOF through its triggers, and the plot's target is that drive
    tr = Triggers(np.array(d["trigger_times"]), np.array(d["trigger_values"]), np.full(len(d["trigger_times"]), -1))
    t = np.array(d["times"])
    fitted = fit_ease([(tr, t, np.array(d["reference"]))], coarticulated=True)
    # (the fit's on its 1-ms grid, this one on the clip's frames: the six numbers agree to a few hundredths)
    assert d["ease"] == pytest.approx(fitted, abs=0.05)
    np.testing.assert_allclose(d["target"], _drive_of(d, d["ease"]), atol=1e-12)
    # edited triggers: the controller keeps its ease, its target moves with the triggers
    e = client.put(f"/api/dofs/{DOF}/triggers", json={"times": sorted(d["trigger_times"] + [0.3])}).json()
    assert e["stale"] and e["ease"] == d["ease"]
    np.testing.assert_allclose(e["target"], _drive_of(e, d["ease"]), atol=1e-12)
    # the saved file keeps it; an upload with an ease out of bounds is refused with the DOF and the bounds
    doc = client.get("/api/session/controllers.json").json()
    assert doc["dofs"][DOF]["drive"] == "ease" and doc["dofs"][DOF]["ease"] == d["ease"]
    assert doc["search"]["ease"] == "coarticulated"  # a session started without controllers fits as the default
    doc["dofs"][DOF]["ease"] = [0.5, 7.0]
    r = client.post("/api/session/load", json=doc)
    assert 400 <= r.status_code < 500 and DOF in r.json()["detail"] and "0 to 3" in r.json()["detail"]


@pytest.mark.parametrize("choice", ["directional", "shared"])
def test_a_retrain_chooses_the_ease_as_the_sessions_controllers_were_fitted(walk, engine, tmp_path, choice):
    from conftest import authed
    from snnctl.search import directional_ease, fit_character, load_controllers, make_task, save_controllers
    from snnctl.studio.app import create_app

    path = tmp_path / "walk.controllers.json"
    cs = fit_character(walk, SearchSettings.preset("refine", limit=20, ease=choice), dofs=[DOF, "LeftKnee.z"],
                       execution=Execution(workers=1, progress=False))
    save_controllers(path, cs)
    with authed(create_app(walk, controllers=path, engine=engine, warm_up=False)) as c:
        d = c.post("/api/dofs/LeftHip.z/retrain", json={"limit": 5}).json()
        if choice == "directional":  # a pair per direction, fitted on the retrained DOF
            assert d["ease"] == pytest.approx(directional_ease(make_task(walk, "LeftHip.z")), abs=1e-9)
        else:  # the one pair the session's controllers share
            assert d["ease"] == list(cs.entries[DOF].ease)
        c.post("/api/session/save")
    assert load_controllers(path).search["ease"] == choice
