"""Moving keys regenerates the in-betweens without refitting: each fitted DOF's controller is simulated through
its new keys (the whole character in one batched run), and the warm-up state is visible."""

import numpy as np
import pytest

from conftest import authed
from snnctl.search.settings import SearchSettings
from snnctl.sim import DEFAULT_PARAMS
from snnctl.studio import _motion
from snnctl.studio.app import create_app

DOF = "RightKnee.z"
OTHERS = ("LeftKnee.z", "RightHip.z")


def _moved(d, k=1, dt=0.05, dv=0.3):
    """The DOF's keys with key ``k`` moved ``dt`` s later and ``dv`` rad up."""
    times, values = list(d["trigger_times"]), list(d["trigger_values"])
    times[k] += dt
    values[k] += dv
    return times, values


def _at(d, t):
    return float(np.interp(t, d["times"], d["theta"]))


def test_a_key_move_regenerates_a_fitted_dof_without_refitting(client):
    fit = client.post(f"/api/dofs/{DOF}/retrain", json={"seconds": 30}).json()
    times, values = _moved(fit)
    r = client.put(f"/api/dofs/{DOF}/triggers", json={"times": times, "values": values})
    assert r.status_code == 200, r.text
    d = r.json()
    # the same controller (no search ran), a new reconstruction through the moved key
    assert (d["word"], d["genome"], d["n_evaluated"], d["seed"]) == (fit["word"], fit["genome"],
                                                                       fit["n_evaluated"], fit["seed"])
    assert d["stale"] and d["measures"] is None  # fitted on other keys: Retrain refits; no panel numbers
    span = np.ptp(d["reference"])
    assert abs(_at(d, times[1]) - values[1]) < 0.1 * span < abs(_at(fit, times[1]) - values[1])
    # its ERR is the new reconstruction's, and character B shows it
    assert d["error"] != fit["error"]
    col = client.get("/api/motion").json()["dof_names"].index(DOF)
    assert np.allclose(np.array(client.get("/api/state").json()["angles"])[:, col], d["theta"])


def test_a_dof_without_a_controller_just_takes_its_keys(client):
    d = client.get(f"/api/dofs/{DOF}").json()
    times, values = _moved(d)
    e = client.put(f"/api/dofs/{DOF}/triggers", json={"times": times, "values": values}).json()
    assert e["trigger_times"] == pytest.approx(times) and e["theta"] is None and not e["stale"]


def test_keys_of_many_dofs_move_as_one_edit(client):
    fits = {d: client.post(f"/api/dofs/{d}/retrain", json={"seconds": 30}).json() for d in (DOF, *OTHERS[:1])}
    plain = client.get(f"/api/dofs/{OTHERS[1]}").json()  # no controller
    rev = client.get("/api/revision").json()["revision"]
    edits = {d: dict(zip(("times", "values"), _moved(x))) for d, x in {**fits, OTHERS[1]: plain}.items()}
    r = client.put("/api/keys", json={"dofs": edits, "show": DOF})
    assert r.status_code == 200, r.text
    res = r.json()
    state = res["state"]
    assert state["revision"] == rev + 1  # one edit
    by = {s["dof"]: s for s in state["dofs"]}
    names = client.get("/api/motion").json()["dof_names"]
    for dof, e in edits.items():
        assert by[dof]["trigger_times"] == pytest.approx(e["times"])
        assert by[dof]["trigger_values"] == pytest.approx(e["values"])
    for dof, fit in fits.items():  # each fitted DOF re-simulated through its moved key
        now = client.get(f"/api/dofs/{dof}").json()
        assert now["stale"] and now["word"] == fit["word"]
        assert np.allclose(np.array(state["angles"])[:, names.index(dof)], now["theta"])
        assert abs(_at(now, edits[dof]["times"][1]) - edits[dof]["values"][1]) < \
            abs(_at(fit, edits[dof]["times"][1]) - edits[dof]["values"][1])
    assert res["dof"]["dof"] == DOF and res["dof"]["theta"] == client.get(f"/api/dofs/{DOF}").json()["theta"]
    # one undo step restores all three
    u = client.post("/api/undo").json()
    assert sorted(u["dofs"]) == sorted(edits)
    for dof, fit in fits.items():
        back = client.get(f"/api/dofs/{dof}").json()
        assert back["trigger_times"] == fit["trigger_times"] and back["theta"] == fit["theta"]
    assert client.get(f"/api/dofs/{OTHERS[1]}").json()["trigger_times"] == plain["trigger_times"]


@pytest.mark.parametrize("bad, status, words", [
    ({"Nope.z": {"times": [0.0, 1.0]}}, 404, "Nope.z"),
    ({OTHERS[0]: {"times": [0.2, 0.5]}}, 422, "first trigger must be at 0 s"),
])
def test_a_refused_key_edit_changes_nothing(client, bad, status, words):
    d = client.get(f"/api/dofs/{DOF}").json()
    before = client.get("/api/state").json()
    times, values = _moved(d)
    r = client.put("/api/keys", json={"dofs": {DOF: {"times": times, "values": values}, **bad}})
    assert r.status_code == status and words in r.json()["detail"], r.text
    assert client.get("/api/state").json() == before


def test_the_batched_key_move_gives_what_each_controller_gives_alone(walk, engine):
    """simulate_keys runs every DOF in one batch; each row is the DOF's own simulation (engine.simulate)."""
    from snnctl.lang import parse_word

    settings = SearchSettings.preset("refine", limit=30)
    edits = {}
    for dof in (DOF, *OTHERS):
        t, v = _motion.find_triggers(walk, dof)
        out = engine.fit(walk, dof, t, v, settings, params=DEFAULT_PARAMS, seed=0, should_stop=lambda: False)
        t, v = list(t), list(v)
        t[1] += 0.04
        v[1] -= 0.2
        edits[dof] = (out.spec, t, v)
    batched = engine.simulate_keys(walk, edits, settings, params=DEFAULT_PARAMS)
    assert list(batched) == list(edits)
    for dof, (spec, t, v) in edits.items():
        alone = engine.simulate(walk, dof, parse_word(spec.word), t, v, settings, params=DEFAULT_PARAMS, spec=spec)
        np.testing.assert_allclose(batched[dof].theta, alone.theta, rtol=0, atol=1e-12)
        np.testing.assert_allclose(batched[dof].plot_theta, alone.plot_theta, rtol=0, atol=1e-12)
        assert batched[dof].error == pytest.approx(alone.error, abs=1e-12)
        assert batched[dof].spec == spec and batched[dof].measures is None


def test_health_reports_warming_then_ready(walk, fake):
    fake.warm_delay = 0.6
    app = create_app(walk, engine=fake)
    with authed(app) as c:
        h = c.get("/api/health").json()
        assert (h["warm"], h["warm_state"]) == (False, "warming")
        app.state.studio.warm.wait(10)
        h = c.get("/api/health").json()
        assert (h["warm"], h["warm_state"]) == (True, "ready") and h["warm_note"].startswith("warmed up in")


def test_a_failed_warm_up_says_so(walk, fake, monkeypatch):
    def broken(motion, params, settings=None):
        raise RuntimeError("no simulator here")

    monkeypatch.setattr(fake, "warm_up", broken)
    app = create_app(walk, engine=fake)
    with authed(app) as c:
        app.state.studio.warm.wait(10)
        h = c.get("/api/health").json()
        assert h["warm_state"] == "failed" and "no simulator here" in h["warm_note"]


def test_the_real_warm_up_runs_the_studios_own_fit(walk, engine):
    n = engine.warm_up(walk, DEFAULT_PARAMS, SearchSettings.preset("refine"))
    assert n > 100  # a whole search, not a token one
