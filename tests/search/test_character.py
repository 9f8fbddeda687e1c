"""Whole-character fitting: parallel, Dask, controller files, resume, reconstruction and transfer."""

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np
import pytest

from snnctl.errors import ControllerFileError, SchedulerError, SearchError, UnknownDOFError
from snnctl.motion import load_bundled
from snnctl.search import (
    Execution,
    SearchSettings,
    fit_character,
    load_controllers,
    reconstruct,
    save_controllers,
    write_report,
)
from snnctl.search.controllers import SCHEMA, controllers_to_data

DOFS = ["RightKnee.z", "LeftKnee.z", "RightElbow.z"]
FAST = SearchSettings.preset("refine", limit=40, tune=False)


@pytest.fixture(scope="module")
def walk():
    return load_bundled("walk")


@pytest.fixture(scope="module")
def fitted(walk, tmp_path_factory):
    out = tmp_path_factory.mktemp("fit") / "c.json"
    cs = fit_character(walk, FAST, dofs=DOFS, out=out, execution=Execution(workers=1, progress=False))
    return cs, out


def test_fit_writes_a_complete_controller_file(fitted, walk):
    cs, out = fitted
    data = json.loads(out.read_text())
    assert data["format"] == "snnctl-controllers" and data["schema"] == SCHEMA
    assert sorted(data["dofs"]) == sorted(DOFS) and data["motion"] == "walk"
    for dof, d in data["dofs"].items():
        assert len(d["genome"]) == 7 and d["word"].startswith("net theta_d -> theta")
        assert 0 < d["error"] < 1 and d["n_evaluated"] <= 40
        assert d["triggers"]["times"][0] == 0.0 and len(d["triggers"]["times"]) == len(d["triggers"]["values"])
    assert load_controllers(out) == cs


def test_workers_and_dask_give_the_same_controllers(fitted, walk, tmp_path):
    cs, _ = fitted
    two = fit_character(walk, FAST, dofs=DOFS, execution=Execution(workers=2, progress=False))
    assert two.entries == cs.entries
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        via_dask = fit_character(walk, FAST, dofs=DOFS, execution=Execution(client=client, progress=False))
    assert via_dask.entries == cs.entries


def test_resume_keeps_finished_dofs(fitted, walk, tmp_path):
    cs, _ = fitted
    out = tmp_path / "partial.json"
    partial = replace(cs, entries={"RightKnee.z": cs.entries["RightKnee.z"]})
    save_controllers(out, partial)
    calls = []
    import snnctl.search.character as ch

    orig = ch._fit_one
    try:
        ch._fit_one = lambda task, settings, options: calls.append(task.dof) or orig(task, settings, options)
        resumed = fit_character(walk, FAST, dofs=DOFS, out=out, execution=Execution(workers=1, progress=False))
    finally:
        ch._fit_one = orig
    assert sorted(calls) == ["LeftKnee.z", "RightElbow.z"]
    assert resumed.entries == cs.entries


def test_resume_refuses_a_file_fitted_with_other_settings(fitted, walk):
    _, out = fitted
    with pytest.raises(SearchError, match=r"fitted with other settings \(search: eps file 0.0, now 0.05\)"):
        fit_character(walk, FAST.replace(eps=0.05), dofs=DOFS, out=out, execution=Execution(workers=1, progress=False))
    with pytest.raises(SearchError, match="seed: file 0, now 4"):
        fit_character(walk, FAST, dofs=DOFS, out=out, seed=4, execution=Execution(workers=1, progress=False))
    from snnctl.sim import DEFAULT_PARAMS

    with pytest.raises(SearchError, match="model parameters: k_in"):
        fit_character(walk, FAST, dofs=DOFS, out=out, params=DEFAULT_PARAMS.replace(k_in=5.0),
                      execution=Execution(workers=1, progress=False))


class _Bar:
    """A tqdm-like bar that records what a fit tells it."""

    def __init__(self, total):
        self.total, self.n = total, 0

    def update(self, n=1):
        self.n += n

    def refresh(self):
        pass

    def set_postfix_str(self, text):
        pass


def test_the_progress_counts_the_dofs_that_get_a_controller(walk, tmp_path):
    """A DOF that never moves is skipped: the bar neither counts it as done nor waits for it."""
    dofs = ["RightKnee.z", "Neck.z", "Neck.x"]
    bar = _Bar(total=len(dofs))
    out = tmp_path / "c.json"
    cs = fit_character(walk, FAST.replace(limit=5), dofs=dofs, out=out, execution=Execution(workers=1, progress=bar))
    assert sorted(cs.skipped) == ["Neck.x", "Neck.z"] and list(cs.entries) == ["RightKnee.z"]
    assert (bar.n, bar.total) == (1, 1)
    # resumed, with one more DOF: the one in the file counts as done, the skipped ones still not at all
    bar = _Bar(total=len(dofs) + 1)
    cs = fit_character(walk, FAST.replace(limit=5), dofs=[*dofs, "LeftKnee.z"], out=out,
                       execution=Execution(workers=1, progress=bar))
    assert (bar.n, bar.total) == (2, 2) == (len(cs.entries), len(cs.entries))


def test_the_command_line_bar_ends_at_the_dofs_it_fitted(tmp_path, capsys):
    from snnctl.cli import main

    out = tmp_path / "c.json"
    assert main(["fit", "walk", "--dofs", "RightKnee.z,Neck.z", "--limit", "3", "--no-tune", "--workers", "1",
                 "-o", str(out)]) == 0
    captured = capsys.readouterr()
    assert "fitted 1 DOFs" in captured.out
    bar = captured.err.replace("\r", "\n").splitlines()
    assert any("1/1" in line for line in bar) and not any("/2" in line for line in bar), captured.err


def test_interrupted_fit_resumes(tmp_path):
    out = tmp_path / "c.json"
    code = ("from snnctl.motion import load_bundled; from snnctl.search import Execution, fit_character;"
            f"fit_character(load_bundled('walk'), out={str(out)!r}, execution=Execution(workers=1, progress=False))")
    p = subprocess.Popen([sys.executable, "-c", code])
    deadline = time.time() + 120
    while time.time() < deadline:
        if out.exists() and len(json.loads(out.read_text())["dofs"]) >= 2:
            break
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    p.wait(timeout=60)
    done = json.loads(out.read_text())["dofs"]  # never half-written
    assert len(done) >= 2
    cs = fit_character(load_bundled("walk"), out=out, dofs=list(done)[:2],
                       execution=Execution(workers=1, progress=False))
    assert all(cs.entries[d].genome == tuple(done[d]["genome"]) for d in list(done)[:2])


def test_reconstruct_own_motion_and_transfer(fitted, walk, tmp_path):
    cs, _ = fitted
    rec, report = reconstruct(cs, walk)
    assert set(report["dofs"]) == set(DOFS) and report["summary"]["own_motion"]
    for dof in DOFS:
        assert report["dofs"][dof]["snn"] == pytest.approx(cs.entries[dof].error, rel=1e-9)
        assert not np.allclose(rec.dof(dof), walk.dof(dof))
    untouched = [d for d in walk.dof_names if d not in DOFS]
    assert np.array_equal(rec.select(untouched).angles, walk.select(untouched).angles)
    variant = load_bundled("turn_left0")
    rec2, rep2 = reconstruct(cs, variant)
    assert not rep2["summary"]["own_motion"] and rec2.name == variant.name
    write_report(rep2, tmp_path / "r")
    assert {p.name for p in (tmp_path / "r").iterdir()} == {"report.json", "report.md", "best.png", "worst.png"}


@pytest.mark.parametrize("mutate,message", [
    (lambda d: d.update(schema=SCHEMA + 1), "newer than this snnctl"),
    (lambda d: d.update(format="x"), "not a snnctl controller file"),
    (lambda d: d["dofs"]["RightKnee.z"].update(word="net {"), "unexpected"),
    (lambda d: d["dofs"]["RightKnee.z"].update(genome=[0, 0, 0, 0, 0, 1, 2]), "allowed pool sizes"),
    (lambda d: d["dofs"]["RightKnee.z"]["triggers"].update(
        times=[0.0] * len(d["dofs"]["RightKnee.z"]["triggers"]["values"])), "strictly increasing"),
    (lambda d: d["dofs"]["RightKnee.z"]["triggers"].update(times=[0.0]), "the same length"),
    (lambda d: d.pop("dt"), "missing field 'dt'"),
])
def test_bad_controller_files(fitted, tmp_path, mutate, message):
    data = controllers_to_data(fitted[0])
    mutate(data)
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(data))
    with pytest.raises(ControllerFileError, match=message):
        load_controllers(p)
    p.write_text(json.dumps(controllers_to_data(fitted[0]))[:-20])
    with pytest.raises(ControllerFileError, match="corrupt JSON"):
        load_controllers(p)


def test_bad_character_inputs(walk, fitted):
    with pytest.raises(UnknownDOFError, match="RightKnee.z"):
        fit_character(walk, FAST, dofs=["RightKnee.q"], execution=Execution(progress=False))
    with pytest.raises(SearchError, match="eps"):
        fit_character(walk, FAST.replace(eps=2.0), dofs=DOFS, execution=Execution(progress=False))
    t0 = time.perf_counter()
    with pytest.raises(SchedulerError, match="cannot reach the Dask scheduler"):
        fit_character(walk, FAST, dofs=DOFS,
                      execution=Execution(scheduler="tcp://127.0.0.1:9", scheduler_timeout=2, progress=False))
    assert time.perf_counter() - t0 < 15
    cmu = load_bundled("cmu_01_01")
    with pytest.raises(SearchError, match="has no DOF"):
        reconstruct(fitted[0], cmu)


def test_a_dof_that_never_moves_is_reported_not_fitted(walk):
    angles = walk.angles.copy()
    i = walk.dof_index("RightElbow.z")
    angles[:, i] = 0.3
    cs = fit_character(walk.with_angles(angles), FAST, dofs=["RightElbow.z", "RightKnee.z"],
                       execution=Execution(workers=1, progress=False))
    assert "RightElbow.z" in cs.skipped and "never moves" in cs.skipped["RightElbow.z"]
    assert list(cs.entries) == ["RightKnee.z"]


def test_a_killed_worker_loses_no_finished_dof(tmp_path):
    """Kill one worker process of a running `snnctl fit`: the command says so (exit 2), the controller file
    keeps every DOF finished before, and the same command resumes from it."""
    out = tmp_path / "c.json"
    cmd = [sys.executable, "-m", "snnctl", "fit", "walk", "--workers", "2", "--no-progress", "-o", str(out)]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and p.poll() is None:
        if out.exists() and len(json.loads(out.read_text())["dofs"]) >= 2:
            break
        time.sleep(0.05)
    children = subprocess.run(["ps", "-o", "pid=", "--ppid", str(p.pid)], capture_output=True, text=True).stdout
    # the pool's workers (forked or spawned), not multiprocessing's resource tracker
    workers = [int(x) for x in children.split()
               if "resource_tracker" not in open(f"/proc/{int(x)}/cmdline", "rb").read().decode(errors="replace")]
    if p.poll() is not None or not workers:
        p.kill()
        pytest.fail("the fit ended before a worker could be killed")
    saved = json.loads(out.read_text())["dofs"]
    os.kill(workers[-1], signal.SIGKILL)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 2 and "a worker process died" in err and "run the same command again" in err
    kept = json.loads(out.read_text())["dofs"]
    assert set(saved) <= set(kept)
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    final = json.loads(out.read_text())["dofs"]
    assert {d: final[d]["genome"] for d in kept} == {d: kept[d]["genome"] for d in kept}
    assert len(final) == 28


def test_a_family_fit_serves_every_member():
    from snnctl.motion.error import err_mean
    from snnctl.search import evaluate, make_family_task

    family = [load_bundled("turn_left0"), load_bundled("turn_right0")]
    cs = fit_character(family, SearchSettings.preset("refine", limit=20, tune=False), dofs=["RightKnee.z"],
                       execution=Execution(workers=1, progress=False))
    e = cs.entries["RightKnee.z"]
    assert cs.motion == "turn_left0+turn_right0"
    from snnctl.search.task import with_ease_policy

    ft = with_ease_policy(make_family_task(family, "RightKnee.z"), SearchSettings.preset("refine").ease)
    assert e.scale == ft.scale and ft.t is ft.members[0].t
    errs = [err_mean(m.reference, evaluate([(e.genome, e.gain, e.speed)], m)[1][0]) for m in ft.members]
    assert e.error == pytest.approx(np.mean(errs))  # the mean of the members' per-sample ERRs


def test_check_scheduler_and_connect_against_a_real_scheduler_and_its_worker(walk):
    """A scheduler on a TCP port passes the check and connects; its worker's port is told apart from it."""
    from distributed import LocalCluster

    from snnctl.search import connect
    from snnctl.search.character import check_scheduler

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp://",
                      dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        check_scheduler(address, 5)
        client = connect(address, timeout=5)
        try:
            assert client.submit(sum, [1, 2]).result() == 3
            via_dask = fit_character(walk, FAST, dofs=["RightKnee.z"],
                                     execution=Execution(client=client, progress=False))
        finally:
            client.close()
        assert "RightKnee.z" in via_dask.entries
        (worker,) = cluster.scheduler.workers
        with pytest.raises(SchedulerError, match="is a Dask Worker, not the scheduler"):
            check_scheduler(worker, 5)
    with pytest.raises(SchedulerError, match=r"scheduler_timeout = -1"):
        check_scheduler("tcp://127.0.0.1:8786", -1)
