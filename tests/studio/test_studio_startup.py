"""Start-up: the engine is warmed up before the first retrain's budget starts; "Fit all DOFs" with progress."""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import authed
from snnctl.studio.app import create_app

DOF = "RightKnee.z"
HERE = Path(__file__).parent


def test_warm_up_runs_at_start_and_the_budget_starts_after_it(walk, fake):
    """A retrain sent while the warm-up still runs waits for it; its budget counts only its own search."""
    fake.warm_delay = 1.0
    before = fake.warm_ups
    app = create_app(walk, engine=fake, retrain_seconds=0.5)
    with authed(app) as c:
        assert c.get("/api/health").json()["warm"] is False
        d = c.post(f"/api/dofs/{DOF}/retrain", json={}).json()
        assert fake.warm_ups == before + 1
        assert d["stopped"] == "limit" and d["n_evaluated"] == 7, d["stopped"]  # not stopped by the budget
        h = c.get("/api/health").json()
        assert h["warm"] and h["warm_note"].startswith("warmed up in")


def test_no_warm_up_without_a_server_start(walk, fake):
    before = fake.warm_ups
    create_app(walk, engine=fake)
    assert fake.warm_ups == before


@pytest.mark.slow
def test_first_retrain_evaluates_as_many_controllers_as_the_second(tmp_path):
    """In a fresh process with an empty numba cache (the simulator must compile), the first retrain after
    start-up gets as far as the second: the same controllers evaluated, not stopped by its time budget (10 s
    here, so that a loaded test machine does not cut the whole search; a cold compile takes longer)."""
    script = f"""
import json, sys
sys.path.insert(0, {str(HERE)!r})
from conftest import authed
from snnctl.studio.app import create_app
with authed(create_app()) as c:
    runs = [c.post("/api/dofs/{DOF}/retrain", json={{"seconds": 10}}).json() for _ in range(2)]
    print(json.dumps([(r["n_evaluated"], r["stopped"]) for r in runs]))
"""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba-cache")}
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    (n1, s1), (n2, s2) = json.loads(out.stdout.strip().splitlines()[-1])
    assert s1 != "time" and s2 != "time", (s1, s2)
    assert n1 == n2 > 1


def _wait_fit_all(c, timeout=120):
    deadline = time.time() + timeout
    seen = []
    while time.time() < deadline:
        p = c.get("/api/fit-all").json()
        seen.append(p["done"])
        if not p["running"]:
            return p, seen
        time.sleep(0.05)
    raise AssertionError(f"fit-all did not finish: {p}")


def test_fit_all_fits_every_dof_with_progress(fake_client, walk, fake):
    fake.fit_delay = 0.002
    r = fake_client.post("/api/fit-all", json={})
    assert r.status_code == 200 and r.json()["running"] and r.json()["total"] == walk.n_dofs
    assert fake_client.post("/api/fit-all", json={}).status_code == 409  # one at a time
    p, seen = _wait_fit_all(fake_client)
    assert p["stopped"] == "done" and p["done"] == walk.n_dofs
    assert seen == sorted(seen) and len(set(seen)) > 2  # progress was visible while it ran
    s = fake_client.get("/api/state").json()
    moving = [d for d in walk.dof_names if d not in p["skipped"]]
    assert sorted(s["fitted"]) == sorted(p["fitted"]) == sorted(moving)
    assert fake_client.post("/api/undo").json()["dof"] == p["fitted"][-1]  # each DOF an undoable edit


def test_fit_all_can_be_cancelled(fake_client, fake, walk):
    fake.fit_delay = 0.05
    fake_client.post("/api/fit-all", json={})
    fake.started.wait(5)
    fake_client.post("/api/fit-all/cancel")
    p, _ = _wait_fit_all(fake_client)
    assert p["stopped"] == "cancelled" and p["done"] < walk.n_dofs


@pytest.mark.slow
def test_fit_all_with_the_real_search_reconstructs_every_moving_dof(client, walk):
    assert client.post("/api/fit-all", json={}).status_code == 200
    p, _ = _wait_fit_all(client, timeout=300)
    assert p["stopped"] == "done", p
    s = client.get("/api/state").json()
    assert len(s["fitted"]) == walk.n_dofs - len(p["skipped"]) and len(s["fitted"]) >= 20
    assert all("never moves" in why for why in p["skipped"].values()), p["skipped"]
    errors = [d["error"] for d in s["dofs"] if d["has_controller"]]
    assert max(errors) < 1
