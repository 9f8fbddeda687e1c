"""The drive (snnctl.motion.drive): the signal θd made from the trigger points, through task, search, file,
reconstruction, synthesis and the CLI."""

import json

import numpy as np
import pytest

from snnctl.cli import main
from snnctl.errors import ParameterError
from snnctl.lang import parse_word
from snnctl.motion import Triggers, drive_signal, load_bundled, target_staircase
from snnctl.motion.baselines import pchip
from snnctl.motion.drive import fit_ease
from snnctl.search import (
    SEARCH_PRESETS,
    Execution,
    SearchSettings,
    fit_character,
    fit_dof,
    load_controllers,
    make_task,
    reconstruct,
    save_controllers,
    simulate_controller,
    with_drive,
)
from snnctl.search.controllers import SCHEMA, controllers_from_data, controllers_to_data
from snnctl.sim import ABSOLUTE_PARAMS, DEFAULT_PARAMS

DOF = "RightKnee.z"
TR = Triggers(np.array([0.0, 0.2, 0.5, 1.0]), np.array([0.0, 1.0, -0.5, 0.25]), np.array([0, 2, 5, 10]))


# ---------------------------------------------------------------- exact tiny cases
def test_staircase_drive_is_algorithm_1():
    t = np.linspace(0.0, 1.2, 13)
    np.testing.assert_array_equal(drive_signal(TR, t, "staircase"), target_staircase(TR, t))


@pytest.mark.parametrize("drive", ["linear", "pchip"])
def test_interpolant_drives_pass_through_the_triggers_and_hold_the_ends(drive):
    assert np.array_equal(drive_signal(TR, TR.times, drive), TR.values)
    assert drive_signal(TR, [-1.0], drive)[0] == TR.values[0] and drive_signal(TR, [5.0], drive)[0] == TR.values[-1]


def test_pchip_drive_never_overshoots_a_segment():
    t = np.linspace(0.0, 1.0, 1001)
    d = drive_signal(TR, t, "pchip")
    for k in range(len(TR) - 1):
        seg = d[(t >= TR.times[k]) & (t <= TR.times[k + 1])]
        lo, hi = sorted(TR.values[k:k + 2])
        assert lo - 1e-12 <= seg.min() and seg.max() <= hi + 1e-12


def test_lead_reads_the_interpolant_ahead():
    t = np.linspace(0.0, 0.9, 10)
    np.testing.assert_array_equal(drive_signal(TR, t, "pchip", 0.03), pchip(TR, t + 0.03))
    np.testing.assert_allclose(drive_signal(TR, [0.0, 0.1], "linear", 0.1), [0.5, 1.0])


@pytest.mark.parametrize("drive, lead, words", [
    ("cubic", 0.0, ["drive 'cubic'", "pchip", "staircase"]),
    ("pchip", -0.01, ["lead", "0 to 0.5"]),
    ("pchip", 0.6, ["lead", "0 to 0.5"]),
    ("pchip", float("nan"), ["lead"]),
    ("pchip", True, ["lead"]),
])
def test_bad_drives_are_refused(drive, lead, words):
    with pytest.raises(ParameterError) as exc:
        drive_signal(TR, [0.0], drive, lead)
    assert all(w in str(exc.value) for w in words), exc.value


# ---------------------------------------------------------------- task and search
@pytest.fixture(scope="module")
def walk():
    return load_bundled("walk")


def test_task_target_is_its_drive(walk):
    task = make_task(walk, DOF)
    assert (task.drive, task.lead) == (SEARCH_PRESETS["refine"].drive, SEARCH_PRESETS["refine"].lead)
    assert task.ease == fit_ease([(task.triggers, task.t, task.reference)])
    np.testing.assert_array_equal(task.target, drive_signal(task.triggers, task.t, task.drive, task.lead, task.ease))
    st = with_drive(task, "staircase", 0.0)
    assert st.ease is None
    np.testing.assert_array_equal(st.target, target_staircase(task.triggers, task.t))
    # back to the eased drive: its ease fitted on the task's reference again, the same target
    assert with_drive(st, "ease", task.lead).target.tobytes() == task.target.tobytes()
    # a given ease is kept, not refitted
    other = with_drive(task, "ease", task.lead, (0.0, 0.0))
    assert other.ease == (0.0, 0.0) and not np.array_equal(other.target, task.target)


def test_each_search_fits_with_its_own_drive_and_the_result_replays(walk):
    task = make_task(walk, DOF)
    for search, drive in (("paper", "staircase"), ("refine", "ease")):
        r = fit_dof(task, SearchSettings.preset(search, limit=20, tune=False))
        assert r.drive == drive and (r.ease is None) == (drive != "ease")
        # the fitted θ is the controller driven by its own drive, from the task's triggers
        replay = simulate_controller(parse_word(r.word),
                                     drive_signal(task.triggers, task.t, r.drive, r.lead, r.ease),
                                     theta0=float(task.reference[0]), gain=r.gain, speed=r.speed, scale=r.scale,
                                     params=ABSOLUTE_PARAMS if search == "paper" else DEFAULT_PARAMS)
        assert np.array_equal(replay, r.theta)


def test_the_default_drive_fits_the_walk_knee_better_than_the_staircase(walk):
    task = make_task(walk, DOF)
    pc = fit_dof(task, SearchSettings.preset("refine", limit=60, tune=False))
    st = fit_dof(task, SearchSettings.preset("refine", limit=60, tune=False, drive="staircase", lead=0.0))
    assert pc.error < st.error


# ---------------------------------------------------------------- the lead round
def _fake_lead_evaluate(err_of_lead, shift_of_lead, task):
    """An evaluator whose error is ``err_of_lead(lead)`` and whose θ is the reference delayed by a shift."""
    def evaluate(cands, _task, **_):
        leads = [c[3] for c in cands]
        rows = [np.interp(task.t - shift_of_lead(x), task.t, task.reference) for x in leads]
        return np.array([err_of_lead(x) for x in leads]), np.array(rows)
    return evaluate


def test_the_lead_round_is_not_held_at_a_bound(walk, monkeypatch):
    from snnctl.motion.drive import MAX_LEAD
    from snnctl.search import astar

    task = make_task(walk, DOF)
    calls = []
    fake = _fake_lead_evaluate(lambda x: 1.0 - x, lambda x: 0.0, task)
    monkeypatch.setattr(astar, "evaluate", lambda c, t, **kw: calls.append(len(c)) or fake(c, t, **kw))
    lead, err, theta, n = astar._lead_round((0,) * 7, 1.0, 1.0, 0.03, 0.97, task.reference, task, seed=0,
                                            params=DEFAULT_PARAMS, backend="reference", batched=True, error=None)
    # the error keeps falling with the lead: the round goes on upwards until MAX_LEAD
    assert lead == MAX_LEAD and err == pytest.approx(1.0 - MAX_LEAD) and len(calls) > 1 and n == sum(calls)


def test_near_equal_leads_are_told_apart_by_their_lag(walk, monkeypatch):
    from snnctl.search import astar, lag_seconds

    task = make_task(walk, DOF)
    # every lead has the same error; the θ of lead x lags the reference by (0.08 - x) s
    fake = _fake_lead_evaluate(lambda x: 0.5, lambda x: 0.08 - x, task)
    monkeypatch.setattr(astar, "evaluate", fake)
    start = fake([((0,) * 7, 1.0, 1.0, 0.03)], task)[1][0]  # the controller's θ at its own lead
    lead, err, theta, _ = astar._lead_round((0,) * 7, 1.0, 1.0, 0.03, 0.5, start, task, seed=0,
                                            params=DEFAULT_PARAMS, backend="reference", batched=True, error=None)
    assert lead == pytest.approx(0.08) and abs(lag_seconds(task.reference, theta, task.dt)) < 0.002
    # a lead that is more than 1 % worse is never taken for its lag
    fake = _fake_lead_evaluate(lambda x: 0.5 if x < 0.06 else 0.51, lambda x: 0.08 - x, task)
    monkeypatch.setattr(astar, "evaluate", fake)
    lead, err, _, _ = astar._lead_round((0,) * 7, 1.0, 1.0, 0.03, 0.5, start, task, seed=0,
                                        params=DEFAULT_PARAMS, backend="reference", batched=True, error=None)
    assert lead == pytest.approx(0.05) and err == 0.5


# ---------------------------------------------------------------- files, reconstruction, synthesis
@pytest.fixture(scope="module")
def linear_set(walk):
    return fit_character(walk, SearchSettings.preset("refine", limit=20, tune=False, drive="linear", lead=0.02),
                         dofs=[DOF, "LeftHip.z"], execution=Execution(workers=1, progress=False))


def test_the_file_keeps_the_drive_and_reconstruction_uses_it(linear_set, walk, tmp_path):
    e = linear_set.entries[DOF]
    assert (e.drive, e.lead) == ("linear", 0.02)
    save_controllers(tmp_path / "c.json", linear_set)
    data = json.loads((tmp_path / "c.json").read_text())
    assert data["schema"] == SCHEMA and data["dofs"][DOF]["drive"] == "linear" and data["dofs"][DOF]["lead"] == 0.02
    assert data["dofs"][DOF]["ease"] is None
    cs = load_controllers(tmp_path / "c.json")
    _, rep = reconstruct(cs, walk)
    assert rep["dofs"][DOF]["snn"] == pytest.approx(e.error, abs=0.0)
    # the same controller driven by the staircase is another reconstruction
    data["dofs"][DOF]["drive"], data["dofs"][DOF]["lead"] = "staircase", 0.0
    _, rep2 = reconstruct(controllers_from_data(data), walk)
    assert rep2["dofs"][DOF]["snn"] != rep["dofs"][DOF]["snn"]


def test_a_schema_2_file_is_driven_by_the_staircase(linear_set, walk):
    data = controllers_to_data(linear_set)
    data["schema"] = 2
    for d in data["dofs"].values():
        del d["drive"], d["lead"], d["ease"]
    cs = controllers_from_data(data)
    assert {(e.drive, e.lead) for e in cs.entries.values()} == {("staircase", 0.0)}
    motion, rep = reconstruct(cs, walk)
    e = cs.entries[DOF]
    task = with_drive(make_task(walk, DOF, scale=e.scale), "staircase", 0.0)
    theta = simulate_controller(parse_word(e.word), task.target, theta0=float(task.reference[0]), gain=e.gain,
                                speed=e.speed, scale=e.scale)
    assert rep["dofs"][DOF]["snn"] == pytest.approx(float(np.mean(np.abs(theta - task.reference)))
                                                        / task.range, rel=1e-12)


def test_synthesis_drives_keyframes_with_the_controllers_drive(linear_set, walk):
    from snnctl.search.synthesize import synthesize

    keys = {DOF: (np.array([0.0, 0.4, 0.8]), np.array([0.0, 0.6, 0.1]))}
    _, rep = synthesize(linear_set, keys, walk)
    tr = Triggers(*keys[DOF], np.full(3, -1))
    t = np.asarray(rep["tracks"][DOF]["t"])
    np.testing.assert_array_equal(rep["tracks"][DOF]["target"], drive_signal(tr, t, "linear", 0.02))


# ---------------------------------------------------------------- CLI
def test_cli_fit_takes_drive_and_lead(tmp_path, capsys):
    out = tmp_path / "w.json"
    assert main(["fit", "walk", "-o", str(out), "--dofs", DOF, "--workers", "1", "--limit", "5", "--no-tune",
                 "--drive", "staircase", "--lead", "0", "--no-progress"]) == 0
    e = json.loads(out.read_text())["dofs"][DOF]
    assert (e["drive"], e["lead"]) == ("staircase", 0.0)
    capsys.readouterr()
    assert main(["fit", "walk", "-o", str(tmp_path / "x.json"), "--dofs", DOF, "--lead", "2"]) == 2
    err = capsys.readouterr().err
    assert "lead" in err and "0 to 0.5" in err and "Traceback" not in err
    assert not (tmp_path / "x.json").exists()
