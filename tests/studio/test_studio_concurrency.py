"""Retrains run off the event loop, are bounded in number, and a superseded one is discarded."""

import threading
import time

import numpy as np
import pytest

DOF = "RightKnee.z"


def _in_thread(fn):
    out = {}
    t = threading.Thread(target=lambda: out.setdefault("r", fn()))
    t.start()
    return t, out


def test_superseded_retrain_is_discarded(fake_client, fake):
    fake.fit_delay = 0.15          # 7 candidates: about a second
    fake.started.clear()
    t, out = _in_thread(lambda: fake_client.post(f"/api/dofs/{DOF}/retrain", json={}))
    assert fake.started.wait(5)
    d = fake_client.get(f"/api/dofs/{DOF}").json()
    edited = sorted(d["trigger_times"] + [0.33])
    t0 = time.perf_counter()
    assert fake_client.put(f"/api/dofs/{DOF}/triggers", json={"times": edited}).status_code == 200
    t.join(10)
    r = out["r"]
    assert r.status_code == 409 and "superseded" in r.json()["detail"]
    assert time.perf_counter() - t0 < 0.6, "the retrain should stop at its next poll, not run to the end"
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
    fake.fit_delay = 0.15
    fake.started.clear()
    t, out = _in_thread(lambda: fake_client.post(f"/api/dofs/{DOF}/retrain", json={}))
    assert fake.started.wait(5)
    t0 = time.perf_counter()
    assert fake_client.get("/api/state").status_code == 200
    assert fake_client.get("/api/dofs/LeftKnee.z").status_code == 200
    assert time.perf_counter() - t0 < 0.5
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


def _latencies(client, dofs, repeats=2):
    best = {}
    for d in dofs:
        for _ in range(repeats):
            t0 = time.perf_counter()
            r = client.post(f"/api/dofs/{d}/retrain", json={})
            assert r.status_code == 200, r.text
            best[d] = min(best.get(d, 1e9), time.perf_counter() - t0)
    return best


def test_retrain_latency_walk(client, engine):
    """Issue #7: retraining one DOF of a 1–2 s clip answers in under a second (the walking clip is 1.27 s).

    Best of two tries per DOF, since this runs next to another pytest worker on the same CPUs; the strict,
    serial version is the slow test below.
    """
    best = _latencies(client, ("RightKnee.z", "LeftHip.z", "Chest.z"))
    print("retrain latency, walk (s):", {k: round(v, 3) for k, v in best.items()}, "engine:", engine.__name__)
    assert max(best.values()) < 1.0, best


@pytest.mark.slow
def test_retrain_latency_two_second_capture(engine):
    """The same claim on 2 s of the 120 fps CMU capture, where the full 270-controller search would take
    longer: the time budget stops the search in time and keeps the best controller found."""
    from dataclasses import replace

    from fastapi.testclient import TestClient

    from snnctl.motion import load_bundled
    from snnctl.studio.app import create_app

    m = load_bundled("cmu_01_01")
    n = int(2.0 * m.fps) + 1
    m = replace(m, angles=m.angles[:n], times=m.times[:n], root_positions=m.root_positions[:n])
    with TestClient(create_app(m, engine=engine)) as c:
        best = _latencies(c, ("RightLeg.z", "LeftUpLeg.x", "RightArm.z"), repeats=1)
        stopped = {d: c.get(f"/api/dofs/{d}").json()["stopped"] for d in best}
    print("retrain latency, 2 s of CMU 01_01 (s):", {k: round(v, 3) for k, v in best.items()}, stopped)
    assert max(best.values()) < 1.0, (best, stopped)
