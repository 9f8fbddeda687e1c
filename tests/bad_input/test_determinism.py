"""Determinism, interrupted and concurrent fits, and the CLI's error path (bugs vs. user errors).

Same seed → same bytes whatever the worker count; a fit killed with SIGKILL or SIGTERM leaves no process
behind and resumes to the same bytes; two fits of one file keep each other's DOFs.
"""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from bad_input_cases import case_timeout, fitted_fixture, word_file_fixture  # noqa: F401 - fixtures

from snnctl.cli import main
from snnctl.search import Execution

DOFS = "RightKnee.z,LeftHip.z,RightHip.z,LeftKnee.z"
FIT = ["fit", "walk", "--dofs", DOFS, "--limit", "30", "--no-progress"]
TIMEOUT = 120  # s, bound on every subprocess


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "ref.json"
    assert main(FIT + ["--workers", "1", "-o", str(out)]) == 0
    return out.read_bytes()


def _cli(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "snnctl", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            **kw)


def _children(pid):
    """Every descendant process of ``pid`` (from /proc)."""
    out, todo = set(), [pid]
    while todo:
        p = todo.pop()
        for task in Path(f"/proc/{p}/task").glob("*"):
            try:
                kids = (task / "children").read_text().split()
            except OSError:
                continue
            for k in map(int, kids):
                if k not in out:
                    out.add(k)
                    todo.append(k)
    return out


def _alive(pid):
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


def test_same_bytes_with_one_or_two_workers(reference, tmp_path):
    out = tmp_path / "w2.json"
    assert main(FIT + ["--workers", "2", "-o", str(out)]) == 0
    assert out.read_bytes() == reference


def test_dofs_sorted_in_the_file(reference):
    data = json.loads(reference)
    assert list(data["dofs"]) == sorted(data["dofs"])


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs Linux /proc")
@pytest.mark.parametrize("sig", [signal.SIGKILL, pytest.param(signal.SIGTERM, marks=pytest.mark.slow)])
def test_killed_fit_leaves_nothing_and_resumes_to_the_same_bytes(sig, reference, tmp_path):
    out = tmp_path / "c.json"
    p = _cli(*FIT, "--workers", "2", "-o", str(out))
    kids = set()
    deadline = time.monotonic() + TIMEOUT
    while time.monotonic() < deadline and p.poll() is None:  # wait for the first finished DOF
        kids |= _children(p.pid)
        if out.exists() and json.loads(out.read_text() or "{}").get("dofs"):
            break
        time.sleep(0.05)
    assert p.poll() is None, "the fit ended before it could be interrupted"
    kids |= _children(p.pid)
    assert kids, "no worker processes seen"
    p.send_signal(sig)
    stdout, stderr = p.communicate(timeout=10)  # EOF: nobody holds the pipes any more
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and any(map(_alive, kids)):
        time.sleep(0.1)
    assert not [k for k in kids if _alive(k)], "worker processes outlived the fit"
    if sig == signal.SIGTERM:
        assert p.returncode == 143 and b"interrupted" in stderr and b"Traceback" not in stderr
    saved = json.loads(out.read_text())["dofs"]
    assert saved
    r = _cli(*FIT, "--workers", "2", "-o", str(out))
    r.communicate(timeout=TIMEOUT)
    assert r.returncode == 0
    assert out.read_bytes() == reference


def test_two_fits_of_one_file_keep_both(reference, tmp_path):
    out = tmp_path / "c.json"
    a = _cli("fit", "walk", "--dofs", "RightKnee.z,LeftHip.z", "--limit", "30", "--no-progress", "--workers", "1",
             "-o", str(out))
    b = _cli("fit", "walk", "--dofs", "RightHip.z,LeftKnee.z", "--limit", "30", "--no-progress", "--workers", "1",
             "-o", str(out))
    for p in (a, b):
        p.communicate(timeout=TIMEOUT)
        assert p.returncode == 0
    assert sorted(json.loads(out.read_text())["dofs"]) == sorted(DOFS.split(","))
    assert out.read_bytes() == reference


def test_merge_refuses_a_file_of_other_settings(reference, tmp_path):
    from dataclasses import replace

    from snnctl.errors import ControllerFileError
    from snnctl.search import load_controllers
    from snnctl.search.controllers import merge_controllers

    out = tmp_path / "c.json"
    out.write_bytes(reference)
    other = replace(load_controllers(out), search={"eps": 0.01, "limit": 5, "neighbourhood": "single"})
    with pytest.raises(ControllerFileError, match="other settings"):
        merge_controllers(out, other)
    assert out.read_bytes() == reference


def test_bad_scheduler_fails_at_once_with_one_line(tmp_path):
    p = _cli("fit", "walk", "--scheduler", "not a url", "-o", str(tmp_path / "c.json"))
    _, err = p.communicate(timeout=20)
    lines = err.decode().strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1 and "not a Dask scheduler address" in lines[0]
    assert not (tmp_path / "c.json").exists()


def test_a_bug_keeps_its_traceback_and_exit_1(tmp_path):
    code = ("import sys, snnctl.cli.lang as l\n"
            "def boom(args):\n    raise RuntimeError('a bug')\n"
            "l._parse = boom\nfrom snnctl.cli import main\nsys.exit(main(['parse', 'x']))\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=TIMEOUT)
    assert p.returncode == 1 and b"Traceback" in p.stderr and b"RuntimeError: a bug" in p.stderr


def test_debug_shows_the_traceback_of_a_user_error(tmp_path, capsys):
    assert main(["--debug", "parse", str(tmp_path / "none.snn")]) == 2
    err = capsys.readouterr().err
    assert "Traceback" in err and "snnctl parse: error: " in err and "no such file" in err


def test_missing_command_module_fails_loudly(monkeypatch):
    import snnctl.cli

    monkeypatch.setattr(snnctl.cli, "COMMAND_MODULES", snnctl.cli.COMMAND_MODULES + ["snnctl.cli.nope"])
    with pytest.raises(ModuleNotFoundError, match="snnctl.cli.nope"):
        snnctl.cli.build_parser()


def test_workers_over_the_cpu_count_refused_in_the_library():
    from snnctl.errors import ResourceLimitError
    from snnctl.limits import cpu_count
    from snnctl.motion import load_bundled
    from snnctl.search import fit_character

    with pytest.raises(ResourceLimitError, match="CPUs"):
        fit_character(load_bundled("walk"), execution=Execution(workers=cpu_count() + 1, progress=False))


def test_simulate_refuses_before_allocating():
    import numpy as np

    from snnctl.errors import ResourceLimitError
    from snnctl.lang import genome_to_word
    from snnctl.network import word_to_graph
    from snnctl.sim import simulate

    G = word_to_graph(genome_to_word([1, 1, 1, 1, 1, 50, 50]))
    theta_d = np.broadcast_to(np.zeros(1), (20_000_000,))  # a view: nothing allocated
    with pytest.raises(ResourceLimitError, match="time steps"):
        simulate(G, theta_d)
    with pytest.raises(ResourceLimitError, match="bytes recorded"):
        simulate([G] * 20, np.broadcast_to(np.zeros(1), (5_000_000,)))


def test_batch_fit_resumes_into_a_folder(tmp_path, capsys):
    from snnctl.motion import bundled_path

    clips = tmp_path / "clips"
    clips.mkdir()
    for name in ("walk", "turn_left0"):
        (clips / f"{name}.txt").write_bytes(Path(bundled_path(name)).read_bytes())
    args = ["fit", str(clips), "--dofs", "RightKnee.z", "--limit", "10", "--workers", "1", "--no-progress",
            "-o", str(tmp_path / "out")]
    assert main(args) == 0
    files = sorted(p.name for p in (tmp_path / "out").glob("*.json"))
    assert files == ["turn_left0.json", "walk.json"]
    first = {f: (tmp_path / "out" / f).read_bytes() for f in files}
    capsys.readouterr()
    assert main(args) == 0  # resumes: nothing left to do, the same bytes
    assert {f: (tmp_path / "out" / f).read_bytes() for f in files} == first
    assert "fitted 2 DOFs of 2 clips" in capsys.readouterr().out
