"""Fixtures of the bad-input suite (the case machinery is in ``bad_input_cases.py``)."""

import signal

import pytest

from bad_input_cases import CASE_TIMEOUT_S, WORD
from snnctl.cli import main


class _Timeout(BaseException):  # not an Exception: the CLI must not catch it
    pass


@pytest.fixture(autouse=True)
def case_timeout():
    """Abort a case that runs over ``CASE_TIMEOUT_S`` (a bound, not a timing assertion)."""
    def fire(signum, frame):
        raise _Timeout(f"case ran over {CASE_TIMEOUT_S} s")

    old = signal.signal(signal.SIGALRM, fire)
    signal.alarm(CASE_TIMEOUT_S)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


@pytest.fixture(scope="session")
def fitted(tmp_path_factory):
    """A small controller file of the bundled walk (two DOFs, a short search)."""
    out = tmp_path_factory.mktemp("fitted") / "walk.json"
    assert main(["fit", "walk", "--dofs", "RightKnee.z,LeftHip.z", "--limit", "20", "--workers", "1",
                 "--no-progress", "-o", str(out)]) == 0
    return out


@pytest.fixture(scope="session")
def word_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("word") / "w.snn"
    p.write_text(WORD)
    return p
