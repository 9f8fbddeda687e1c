"""Screening windows (snnctl.search.screen): long clips rank candidates on windows, the finalists on the whole clip."""

import sys
from pathlib import Path

import numpy as np
import pytest

from snnctl.motion import load_bundled
from snnctl.search import Execution, SearchSettings, evaluate, fit_dof, make_task
from snnctl.search.screen import BURN_IN_S, MIN_FRACTION, SCREEN_MIN_S, screen_plan, screen_task

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "validation"))

import params as P  # noqa: E402  (validation/params.py: the long clip the benchmarks use)

DOF = "RightUpLeg.z"


def _long(seconds):
    """The held-out CMU excerpt played forwards and backwards (no jump) up to ``seconds``."""
    return P.long_clip(seconds)


@pytest.fixture(scope="module")
def long_task():
    return make_task(_long(12.0), DOF)


def test_windows_are_slices_of_the_whole_task(long_task):
    w = screen_task(long_task)
    assert len(w.windows) == screen_plan(12.0) >= 2
    assert w.scored_samples >= MIN_FRACTION * long_task.t.size
    b = int(round(BURN_IN_S / long_task.dt))
    assert w.offsets[0] == 0 and w.offsets[-1] + w.windows[-1].t.size == long_task.t.size  # start to end
    for win, skip, start in zip(w.windows, w.skip, w.offsets):
        assert np.array_equal(win.target, long_task.target[start:start + win.t.size])
        assert np.array_equal(win.reference, long_task.reference[start:start + win.t.size])
        assert skip in (0, b) and win.t[0] == 0.0
        assert win.triggers.times[0] == 0.0 and win.triggers.times[-1] == pytest.approx(win.t[-1])


def test_the_windowed_error_pools_the_scored_samples_over_the_whole_range(long_task):
    w = screen_task(long_task)
    cands = [((0, 0, 0, 0, 0, 1, 1), 1.0, 1.0), ((1, 0, 1, 1, 0, 15, 15), 1.5, 0.8)]
    errs, _ = evaluate(cands, w)
    total, n = np.zeros(2), 0
    for win, k in zip(w.windows, w.skip):
        _, th = evaluate(cands, win)
        total += np.abs(th[:, k:] - win.reference[k:]).sum(axis=1)
        n += win.t.size - k
    np.testing.assert_array_equal(errs, total / (n * np.ptp(long_task.reference)))


def test_a_screened_fit_reports_the_exact_whole_clip_error(long_task):
    from snnctl.search.task import with_ease_policy

    r = fit_dof(long_task, SearchSettings.preset("refine", limit=40))
    assert r.windows == len(screen_task(long_task).windows)
    fitted = with_ease_policy(long_task, SearchSettings.preset("refine").ease)  # the task as the fit drove it
    e, th = evaluate([(r.genome, r.gain, r.speed, r.lead)], fitted)
    assert e[0] == r.error and np.array_equal(th[0], r.theta) and r.theta.size == long_task.t.size


def test_windows_rank_only_the_genomes_tuning_and_the_lead_see_the_whole_clip(long_task, monkeypatch):
    from snnctl.search import astar

    seen = []
    real = astar.evaluate

    def spy(cands, task, **kw):
        seen.append((len(cands[0]) > 3 or cands[0][1:3] != (1.0, 1.0), bool(task.windows)))
        return real(cands, task, **kw)

    monkeypatch.setattr(astar, "evaluate", spy)
    r = fit_dof(long_task, SearchSettings.preset("refine", limit=30))
    assert r.windows > 0 and any(w for _, w in seen)  # the discrete phase ran on the windows
    assert any(tuned for tuned, _ in seen)
    assert all(not w for tuned, w in seen if tuned)    # every tuned gene or lead on the whole clip


def test_short_clips_are_not_screened():
    task = make_task(load_bundled("walk"), "RightKnee.z")
    assert task.t[-1] < SCREEN_MIN_S and screen_task(task) is task
    a, b = fit_dof(task, SearchSettings.preset("refine", limit=30)), fit_dof(task,
                   SearchSettings.preset("refine", limit=30, screen=False))
    assert a.windows == 0 and a.genome == b.genome and a.error == b.error


def test_screening_is_deterministic(long_task):
    a, b = fit_dof(long_task, SearchSettings.preset("refine", limit=30)), fit_dof(long_task,
                   SearchSettings.preset("refine", limit=30))
    assert (a.genome, a.gain, a.speed, a.error) == (b.genome, b.gain, b.speed, b.error)


def test_fit_character_passes_the_screen_choice(long_task):
    from snnctl.search import fit_character

    m = _long(12.0)
    cs = fit_character(m, SearchSettings.preset("refine", limit=20, screen=False), dofs=[DOF],
                       execution=Execution(workers=1, progress=False))
    assert cs.entries[DOF].error == fit_dof(long_task, SearchSettings.preset("refine", limit=20, screen=False)).error
    assert cs.search["screen"] is False


def test_the_paper_search_never_screens(long_task):
    r = fit_dof(long_task, SearchSettings.preset("paper", limit=20))
    assert r.windows == 0 and r.drive == "staircase"
