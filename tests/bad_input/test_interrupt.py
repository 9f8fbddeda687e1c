"""Ctrl-C (SIGINT) and SIGTERM: one line, exit status 130 or 143, every file whole.

A real ``snnctl fit`` of a bundled clip is interrupted once it has started fitting, with one worker (the search
runs in the process, through numba's compiled kernel) and with two (a process pool): the controller file it leaves
loads, no temporary file is left, and the same command finishes it with the bytes of an uninterrupted fit. A
command stuck in compiled code that never returns is still ended; a signal during a write lets the write finish.
"""

import json
import os
import signal
import subprocess
import sys
import time

import pytest
from bad_input_cases import case_timeout  # noqa: F401 - fixture

from snnctl.cli import main
from snnctl.search import load_controllers

DOFS = "RightKnee.z,LeftHip.z,RightHip.z,LeftKnee.z,RightElbow.z,LeftElbow.z"
FIT = ["fit", "walk", "--dofs", DOFS, "--limit", "30", "--no-progress"]
TIMEOUT = 120  # s, bound on every subprocess
FIT_LINE = "snnctl fit: interrupted; resume with the same command"

# the child takes SIGINT even where the test runs with it ignored (a shell's background job passes SIG_IGN on)
_DEFAULT_SIGINT = "import signal, runpy; signal.signal(signal.SIGINT, signal.default_int_handler); "
SNNCTL = [sys.executable, "-c", _DEFAULT_SIGINT + "runpy.run_module('snnctl', run_name='__main__')"]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "ref.json"
    assert main(FIT + ["--workers", "1", "-o", str(out)]) == 0
    return out.read_bytes()


def _started(out, p):
    """Wait until the fit has written its first DOF (it is fitting), or has ended."""
    deadline = time.monotonic() + TIMEOUT
    while time.monotonic() < deadline and p.poll() is None:
        try:
            if json.loads(out.read_text() or "{}").get("dofs"):
                return True
        except (OSError, ValueError):
            pass
        time.sleep(0.05)
    return False


@pytest.mark.parametrize("workers,sig", [
    (1, signal.SIGINT),
    (2, signal.SIGTERM),
    pytest.param(1, signal.SIGTERM, marks=pytest.mark.slow),
    pytest.param(2, signal.SIGINT, marks=pytest.mark.slow),
], ids=["1-SIGINT", "2-SIGTERM", "1-SIGTERM", "2-SIGINT"])
def test_interrupted_fit_says_one_line_and_resumes_to_the_same_bytes(workers, sig, reference, tmp_path):
    out = tmp_path / "c.json"
    argv = FIT + ["--workers", str(workers), "-o", str(out)]
    p = subprocess.Popen(SNNCTL + argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert _started(out, p) and p.poll() is None, "the fit ended before it could be interrupted"
        p.send_signal(sig)
        _, err = p.communicate(timeout=TIMEOUT)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 128 + sig and err.strip() == FIT_LINE, err[-3000:]
    done = load_controllers(out)  # whole, and what a resumed fit continues from
    assert done.entries and set(done.entries) < set(DOFS.split(","))
    assert not [f.name for f in tmp_path.iterdir() if f.name.endswith(".tmp")]
    assert main(argv) == 0
    assert out.read_bytes() == reference


SPIN = """
import sys
from numba import njit

@njit(nogil=True)  # as the simulator's kernel: compiled code that releases the GIL and never checks for signals
def spin(n):
    x = 1
    for i in range(n):
        x = (x * 1103515245 + 12345) & 0xffffffff
    return x

spin(1)

def run(args):
    print("started", flush=True)
    return spin(10 ** 15)  # days

import snnctl.cli.simulate as command
command._run = run
from snnctl.cli import main
sys.exit(main(["simulate", "x"]))
"""


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_command_inside_compiled_code_is_still_ended(sig, tmp_path):
    p = subprocess.Popen([sys.executable, "-c", _DEFAULT_SIGINT + "exec(" + repr(SPIN) + ")"], cwd=tmp_path,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline() == "started\n"
        time.sleep(0.5)  # inside spin() by now: the Python handler cannot run until it returns
        p.send_signal(sig)
        _, err = p.communicate(timeout=TIMEOUT)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 128 + sig and err == "snnctl simulate: interrupted\n"


def test_a_signal_during_a_write_lets_it_finish(tmp_path, monkeypatch):
    import snnctl._io as io

    fsync = os.fsync

    def interrupted_fsync(fd):
        os.kill(os.getpid(), signal.SIGINT)  # arrives in the middle of the write
        time.sleep(0.1)
        fsync(fd)

    path = tmp_path / "a.txt"
    path.write_text("old")
    monkeypatch.setattr(io.os, "fsync", interrupted_fsync)
    with io.catch_signals() as got:
        with pytest.raises(io.Interrupted):
            io.atomic_write_text(path, "new")
    assert got.signum == signal.SIGINT and path.read_text() == "new"
    assert [f.name for f in tmp_path.iterdir()] == ["a.txt"]  # no temporary file


def test_an_interruption_that_compiled_code_turned_into_another_error(capsys, monkeypatch):
    """numba reports an exception raised by a signal handler inside its dispatcher as SystemError."""
    import snnctl.cli.simulate as command

    def run(args):
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1)
        except KeyboardInterrupt:
            raise SystemError("CPUDispatcher(<function _loop>) returned a result with an exception set") from None

    monkeypatch.setattr(command, "_run", run)
    assert main(["simulate", "x"]) == 143
    assert capsys.readouterr().err == "snnctl simulate: interrupted\n"


def test_an_ignored_signal_stays_ignored():
    from snnctl._io import catch_signals

    old = signal.signal(signal.SIGTERM, signal.SIG_IGN), signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with catch_signals():
            assert signal.getsignal(signal.SIGTERM) is signal.SIG_IGN
            assert signal.getsignal(signal.SIGINT) not in (signal.SIG_IGN, signal.default_int_handler)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored
    finally:
        signal.signal(signal.SIGTERM, old[0])
        signal.signal(signal.SIGINT, old[1])


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")
def test_a_forked_worker_does_not_share_the_watchdog():
    """A pool worker forked inside catch_signals() must not write its own signals into the parent's watchdog pipe
    (the parent would take a killed worker's SIGTERM for its own)."""
    from snnctl._io import catch_signals

    with catch_signals():
        pid = os.fork()
        if pid == 0:  # the child reports its wakeup fd and leaves at once
            os._exit(0 if signal.set_wakeup_fd(-1) == -1 else 1)
        _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0
