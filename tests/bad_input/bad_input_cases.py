"""Shared machinery of the bad-input suite: run the CLI in-process on a case and check the clean failure.

Each case is a row: the command line (with ``{tmp}``, ``{ctl}``, ``{word}`` placeholders), the files to create
first, the exit status and the key words the message must hold. :func:`check` runs ``snnctl.cli.main`` and
asserts the exit status, one ``snnctl CMD: error:`` line and the key words, no traceback, and that every file
in the case's folder is byte-for-byte what it was (no output written, no input changed). A timer aborts a case
that runs over :data:`CASE_TIMEOUT_S` seconds (a bound on the time, not a timing assertion).
"""

from __future__ import annotations

import hashlib
import re
import signal
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from snnctl.cli import main
from snnctl.errors import SnnctlWarning

CASE_TIMEOUT_S = 60

WORD = "net theta_d -> theta { bus + { ff eN => syn fac MN[15] } bus - { ff eN => syn MN[15] } }\n"


@dataclass(frozen=True)
class Case:
    id: str
    argv: tuple
    words: tuple = ()
    code: int = 2
    files: dict = field(default_factory=dict)

    def __str__(self):
        return self.id


def case(id, argv, *words, code=2, files=None):
    return pytest.param(Case(id, tuple(argv), tuple(words), code, dict(files or {})), id=id)


def snapshot(folder: Path) -> dict:
    """``{relative path: sha256}`` of every file under ``folder`` (a lock file left beside an output counts too)."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def expand(argv, **names):
    return [str(a).format(**names) for a in argv]


def check(c: Case, tmp_path: Path, capsys, **names) -> str:
    """Run case ``c`` in ``tmp_path``; return standard error."""
    for name, content in c.files.items():
        p = tmp_path / name
        p.parent.mkdir(parents=True, exist_ok=True)
        (p.write_bytes if isinstance(content, bytes) else p.write_text)(content)
    names = {"tmp": tmp_path, **names}
    before = snapshot(tmp_path)
    outside = {k: hashlib.sha256(Path(v).read_bytes()).hexdigest() for k, v in names.items()
               if k != "tmp" and Path(v).is_file()}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            code = main(expand(c.argv, **names))
        except SystemExit as exc:  # argparse usage errors
            code = exc.code
    err = capsys.readouterr().err
    assert code == c.code, err[-3000:]
    assert "Traceback" not in err
    # a warning Python would show the user (not snnctl's own one-line warnings, not the kinds Python hides)
    shown = [f"{w.category.__name__}: {w.message}" for w in caught
             if not issubclass(w.category, (SnnctlWarning, DeprecationWarning, PendingDeprecationWarning,
                                            ImportWarning, ResourceWarning))]
    assert not shown, shown
    lines = [ln for ln in err.splitlines() if re.match(r"snnctl( [a-z]+)*: error: ", ln)]
    assert len(lines) == 1, err[-3000:]
    for word in c.words:
        assert word.lower() in err.lower(), f"{word!r} not in {err!r}"
    assert snapshot(tmp_path) == before, "files changed"
    assert {k: hashlib.sha256(Path(names[k]).read_bytes()).hexdigest() for k in outside} == outside
    return err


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


@pytest.fixture(scope="session", name="fitted")
def fitted_fixture(tmp_path_factory):
    """A small controller file of the bundled walk (two DOFs, a short search)."""
    out = tmp_path_factory.mktemp("fitted") / "walk.json"
    assert main(["fit", "walk", "--dofs", "RightKnee.z,LeftHip.z", "--limit", "20", "--workers", "1",
                 "--no-progress", "-o", str(out)]) == 0
    return out


@pytest.fixture(scope="session", name="word_file")
def word_file_fixture(tmp_path_factory):
    p = tmp_path_factory.mktemp("word") / "w.snn"
    p.write_text(WORD)
    return p
