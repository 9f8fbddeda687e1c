"""Retrains run off the event loop, are bounded in number, and a superseded one is discarded.

Behaviour only; how fast a superseded retrain stops and how fast reads answer during a retrain are measured by
validation/bench_studio.py."""

import threading
import time

import numpy as np
import pytest

from snnctl.search import astar

DOF = "RightKnee.z"


def _in_thread(fn):
    out = {}
    t = threading.Thread(target=lambda: out.setdefault("r", fn()))
    t.start()
    return t, out


def test_superseded_retrain_is_discarded(fake_client, fake):
    fake.fit_delay = 0.5           # 7 candidates: 3.5 s if it ran to the end
    fake.started.clear()
    t, out = _in_thread(lambda: fake_client.post(f"/api/dofs/{DOF}/retrain", json={}))
    assert fake.started.wait(5)
    d = fake_client.get(f"/api/dofs/{DOF}").json()
    edited = sorted(d["trigger_times"] + [0.33])
    assert fake_client.put(f"/api/dofs/{DOF}/triggers", json={"times": edited}).status_code == 200
    t.join(10)
    r = out["r"]
    assert r.status_code == 409 and "superseded" in r.json()["detail"]
    # it stopped at its next poll, not after all 7 candidates
    assert fake.last_fit["stopped"] == "cancelled" and fake.last_fit["tried"] < 7
    now = fake_client.get(f"/api/dofs/{DOF}").json()
    assert now["trigger_times"] == pytest.approx(edited) and now["word"] is None


def test_newer_retrain_of_same_dof_wins(fake_client, fake):
    fake.fit_delay = 0.1
    fake.started.clear()
    t, out = _in_thread(lambda: fake_client.post(f"/api/dofs/{DOF}/retrain", json={}))
    assert fake.started.wait(5)
    r2 = fake_client.post(f"/api/dofs/{DOF}/retrain", json={"limit": 2})
    t.join(10)
    assert r2.status_code == 200 and out["r"].status_code == 409
    assert fake_client.get(f"/api/dofs/{DOF}").json()["n_evaluated"] == 2


def test_concurrent_retrains_are_bounded(fake_client, fake):
    fake.fit_delay = 0.1
    fake.started.clear()
    threads = [_in_thread(lambda d=d: fake_client.post(f"/api/dofs/{d}/retrain", json={}))
               for d in ("LeftKnee.z", "RightKnee.z")]
    assert fake.started.wait(5)
    time.sleep(0.1)
    r = fake_client.post("/api/dofs/RightHip.z/retrain", json={})
    assert r.status_code == 429 and "too many retrains" in r.json()["detail"]
    for t, out in threads:
        t.join(10)
        assert out["r"].status_code == 200
    assert fake_client.post("/api/dofs/RightHip.z/retrain", json={"limit": 1}).status_code == 200


def test_other_requests_answer_while_retraining(fake_client, fake):
    fake.fit_delay = 0.5           # the retrain takes 3.5 s
    fake.started.clear()
    t, out = _in_thread(lambda: fake_client.post(f"/api/dofs/{DOF}/retrain", json={}))
    assert fake.started.wait(5)
    assert fake_client.get("/api/state").status_code == 200
    assert fake_client.get("/api/dofs/LeftKnee.z").status_code == 200
    assert fake.running.is_set() and t.is_alive()  # answered while the retrain still ran
    t.join(10)
    assert out["r"].status_code == 200


def test_many_tabs_editing_different_dofs(client, walk):
    """Several clients (tabs) at once on different DOFs: every edit lands, nothing is lost or mixed up."""
    dofs = ["LeftKnee.z", "RightKnee.z", "LeftHip.z", "RightHip.z"]
    results = {}

    def tab(d):
        det = client.get(f"/api/dofs/{d}").json()
        client.put(f"/api/dofs/{d}/triggers", json={"times": sorted(det["trigger_times"] + [0.5123])})
        r = client.post(f"/api/dofs/{d}/retrain", json={"limit": 20})
        if r.status_code == 429:  # two at once at most: try again
            time.sleep(0.5)
            r = client.post(f"/api/dofs/{d}/retrain", json={"limit": 20})
        results[d] = r

    threads = [threading.Thread(target=tab, args=(d,)) for d in dofs]
    for t in threads:
        t.start()
    for t in threads:
        t.join(30)
    s = client.get("/api/state").json()
    for d in dofs:
        r = results[d]
        assert r.status_code in (200, 429), r.text
        det = client.get(f"/api/dofs/{d}").json()
        assert 0.5123 in det["trigger_times"]
        if r.status_code == 200:
            col = walk.dof_names.index(d)
            assert np.allclose(np.array(s["angles"])[:, col], det["theta"])


def test_retrain_answers_with_the_searched_controller(client, walk):
    """A retrain of a walk DOF returns the best controller of the search, applied to the reconstruction.
    (Its latency is measured by validation/bench_studio.py, not asserted here: speed is for benchmarks.)"""
    for d in ("RightKnee.z", "LeftHip.z", "Chest.z"):
        r = client.post(f"/api/dofs/{d}/retrain", json={})
        assert r.status_code == 200, r.text
        det = client.get(f"/api/dofs/{d}").json()
        most = 270 + astar._TUNE_ROUNDS * astar._TUNE_TOP * len(astar._GRID_STEPS) ** 2  # genomes + tuning
        assert det["stopped"] in ("eps", "limit", "time") and 0 < det["n_evaluated"] <= most
        assert 0 < det["error"] < 1 and len(det["genome"]) == 7


def test_time_budget_stops_the_search_and_keeps_the_best():
    """On 2 s of the 120 fps CMU capture a tiny budget stops the search early; the best controller so far is
    kept. This is what bounds a retrain's answer time on longer clips."""
    from dataclasses import replace

    from conftest import authed
    from snnctl.motion import load_bundled
    from snnctl.studio.app import create_app

    m = load_bundled("cmu_01_01")
    n = int(2.0 * m.fps) + 1
    m = replace(m, angles=m.angles[:n], times=m.times[:n], root_positions=m.root_positions[:n])
    with authed(create_app(m, warm_up=False)) as c:
        r = c.post("/api/dofs/RightLeg.z/retrain", json={"seconds": 0.01})
        assert r.status_code == 200, r.text
        det = c.get("/api/dofs/RightLeg.z").json()
    assert det["stopped"] == "time" and 1 <= det["n_evaluated"] < 270 and det["genome"] is not None
