"""The search's objective keyword: ERR + w · velocity error through evaluate_genomes, fit_dof, fit_character, CLI."""

import json

import numpy as np
import pytest

from snnctl.cli import main
from snnctl.errors import SearchError
from snnctl.motion import load_bundled
from snnctl.motion.error import err_mean as track_error
from snnctl.motion.realism import PositionVelocityError, velocity_error
from snnctl.search import (
    START,
    Execution,
    SearchSettings,
    evaluate_genomes,
    fit_character,
    fit_dof,
    make_task,
    mutate,
    with_drive,
)

DOF = "RightKnee.z"


@pytest.fixture(scope="module")
def walk():
    return load_bundled("walk")


@pytest.fixture(scope="module")
def task(walk):
    return make_task(walk, DOF)


def test_evaluate_genomes_ranks_by_the_given_objective(task):
    task = with_drive(task, "staircase", 0.0)  # where the velocity profile and ERR disagree on the best genome
    genomes = [START] + mutate(START, "single")
    objective = PositionVelocityError(100.0, smoothing=0.0167)
    err, theta = evaluate_genomes(genomes, task)
    obj, theta2 = evaluate_genomes(genomes, task, error=objective)
    assert np.array_equal(theta, theta2) and np.array_equal(err, track_error(task.reference, theta))
    vel = velocity_error(task.reference, theta, task.dt, smoothing=0.0167)
    assert np.allclose(obj, err + 100.0 * vel)
    # a heavy weight picks the genome with the best velocity profile, which is not the best by ERR here
    assert np.argmin(obj) == np.argmin(vel) != np.argmin(err)


def test_fit_dof_minimises_the_objective_and_defaults_to_err(task):
    objective = PositionVelocityError(0.5, smoothing=0.0167)
    r = fit_dof(task, SearchSettings.preset("refine", limit=60, tune=False), error=objective)
    assert r.error == pytest.approx(float(objective(task, r.theta[None, :])[0]))
    assert r.error == min(e for _, e in r.trace) and r.stopped == "limit"  # ERR + w·v never reaches ε = 0.08
    plain = fit_dof(task, SearchSettings.preset("refine", limit=60, tune=False))
    assert plain.error == pytest.approx(float(track_error(task.reference, plain.theta)))
    assert fit_dof(task, SearchSettings.preset("refine", limit=60, tune=False),
                   error=PositionVelocityError(0.0)).genome == plain.genome


def test_fit_character_keeps_err_in_the_file_and_the_objective_in_its_settings(walk, tmp_path):
    out = tmp_path / "c.json"
    objective = PositionVelocityError(0.5, smoothing=0.0167)
    cs = fit_character(walk, SearchSettings.preset("refine", limit=30), dofs=[DOF], out=out, error=objective,
                       execution=Execution(workers=1, progress=False))
    entry = cs.entries[DOF]
    assert cs.search["error"] == repr(objective)
    assert entry.error < 0.5  # the per-sample ERR, not ERR + 0.5 · velocity error
    with pytest.raises(SearchError, match="other settings"):
        fit_character(walk, SearchSettings.preset("refine", limit=30), dofs=[DOF, "LeftHip.z"], out=out,
                      execution=Execution(workers=1, progress=False))


def test_cli_velocity_weight(tmp_path, capsys):
    out = tmp_path / "c.json"
    assert main(["fit", "walk", "--dofs", DOF, "--limit", "20", "--workers", "1", "--no-progress",
                 "--velocity-weight", "0.3", "-o", str(out)]) == 0
    search = json.loads(out.read_text())["search"]
    assert "velocity_weight=0.3" in search["error"] and "smoothing=0.01666" in search["error"]
    assert main(["fit", "walk", "--dofs", DOF, "--velocity-weight", "-2", "-o", str(tmp_path / "x.json")]) == 2
    err = capsys.readouterr().err
    assert "snnctl fit: error: velocity weight = -2.0" in err and "Traceback" not in err
    assert not (tmp_path / "x.json").exists()
