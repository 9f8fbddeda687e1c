"""Outputs: unwritable places, read-only and full filesystems, an output that is an input — a clean error,
and no file changed or half-written."""

import errno
import os

import pytest
from bad_input_cases import case, case_timeout, check, fitted_fixture, snapshot, word_file_fixture  # noqa: F401 - fixtures

from snnctl.cli import main
from snnctl.motion import bundled_path

WALK = bundled_path("walk")

CASES = [
    case("fit-proc", ["fit", "walk", "--no-progress", "-o", "/proc/x.json"], "/proc/x.json", "cannot write"),
    case("fit-folder", ["fit", "walk", "--no-progress", "-o", "{tmp}/d"], "is a folder", files={"d/keep": "x"}),
    case("fit-parent-is-file", ["fit", "walk", "--no-progress", "-o", "{tmp}/f.txt/x.json"], "cannot write",
         files={"f.txt": "x"}),
    case("fit-output-is-motion", ["fit", "{tmp}/walk.txt", "--no-progress", "-o", "{tmp}/walk.txt"],
         "also an input", files={"walk.txt": open(WALK).read()}),
    case("fit-output-is-motion-relative", ["fit", "{tmp}/walk.txt", "--no-progress", "-o", "{tmp}/./walk.txt"],
         "also an input", files={"walk.txt": open(WALK).read()}),
    case("reconstruct-over-controllers", ["reconstruct", "{tmp}/c.json", "walk", "-o", "{tmp}/c.json"],
         "also an input", files={}),
    case("reconstruct-over-motion", ["reconstruct", "{tmp}/c.json", "{tmp}/walk.txt", "-o", "{tmp}/walk.txt"],
         "also an input", files={"walk.txt": open(WALK).read()}),
    case("reconstruct-proc", ["reconstruct", "{tmp}/c.json", "walk", "-o", "/proc/x.bvh"], "cannot write"),
    case("reconstruct-folder", ["reconstruct", "{tmp}/c.json", "walk", "-o", "{tmp}/d"], "is a folder",
         files={"d/keep": "x"}),
    case("reconstruct-report-proc", ["reconstruct", "{tmp}/c.json", "walk", "-o", "{tmp}/r.bvh", "--report",
                                     "/proc/rep"], "/proc/rep", "cannot write"),
    case("reconstruct-report-is-file", ["reconstruct", "{tmp}/c.json", "walk", "-o", "{tmp}/r.bvh", "--report",
                                        "{tmp}/rep"], "is not a folder", files={"rep": "x"}),
    case("simulate-proc", ["simulate", "{tmp}/w.snn", "-o", "/proc/x.png"], "cannot write"),
    case("simulate-over-word", ["simulate", "{tmp}/w.snn", "-o", "{tmp}/w.snn"], "also an input"),
    case("simulate-over-csv", ["simulate", "{tmp}/w.snn", "--input", "{tmp}/in.csv", "-o", "{tmp}/in.csv"],
         "also an input", files={"in.csv": "time,angle\n0,0\n0.1,0.5\n"}),
    case("draw-proc", ["draw", "{tmp}/w.snn", "-o", "/proc/x.png"], "cannot write"),
    case("draw-over-word", ["draw", "{tmp}/w.snn", "-o", "{tmp}/w.snn"], "also an input"),
    case("draw-folder", ["draw", "{tmp}/w.snn", "-o", "{tmp}"], "is a folder"),
    case("demo-proc", ["demo", "--out", "/proc/demo"], "cannot"),
    case("demo-out-is-file", ["demo", "--out", "{tmp}/w.snn"], "is not a folder"),
    case("batch-out-is-file", ["fit", "{tmp}/clips", "-o", "{tmp}/w.snn", "--no-progress"], "not a folder",
         files={"clips/a.txt": open(WALK).read()}),
    case("batch-same-stem", ["fit", "{tmp}/clips", "-o", "{tmp}/outdir", "--no-progress"], "both write",
         files={"clips/a.txt": open(WALK).read(), "clips/a.bvh": "HIERARCHY\n"}),
    case("export-proc", ["export", "{tmp}/c.json", "--format", "graph", "-o", "/proc/xx"], "/proc/xx", "cannot write"),
    case("export-out-is-file", ["export", "{tmp}/c.json", "--format", "nir", "-o", "{tmp}/w.snn"], "is not a folder"),
    case("export-an-output-is-a-folder", ["export", "{tmp}/c.json", "--format", "graph", "-o", "{tmp}/e"],
         "RightKnee.z.json: is a folder", files={"e/RightKnee.z.json/keep": "x"}),
    case("batch-bad-clip-first", ["fit", "{tmp}/clips", "-o", "{tmp}/outdir", "--no-progress"], "b.bvh",
         files={"clips/a.txt": open(WALK).read(), "clips/b.bvh": "HIERARCHY\n"}),
]


@pytest.fixture
def setup(tmp_path, fitted, word_file):
    (tmp_path / "c.json").write_bytes(fitted.read_bytes())
    (tmp_path / "w.snn").write_bytes(word_file.read_bytes())
    return tmp_path


@pytest.mark.parametrize("c", CASES)
def test_bad_output(c, setup, capsys):
    check(c, setup, capsys)
    assert not (setup / "outdir").exists()


def test_output_through_a_link_to_an_input(setup, capsys):
    os.symlink(setup / "c.json", setup / "link.bvh")
    before = snapshot(setup)
    assert main(["reconstruct", str(setup / "c.json"), "walk", "-o", str(setup / "link.bvh")]) == 2
    assert "also an input" in capsys.readouterr().err and snapshot(setup) == before


@pytest.mark.parametrize("err", [errno.ENOSPC, errno.EROFS, errno.EACCES, errno.EDQUOT])
def test_full_or_read_only_filesystem(err, setup, capsys, monkeypatch):
    """A write that fails half-way leaves the old file and no temporary file, and exits 2."""
    import snnctl._io

    def fail(fd):
        raise OSError(err, os.strerror(err))

    monkeypatch.setattr(snnctl._io.os, "fsync", fail)
    before = snapshot(setup)
    assert main(["draw", str(setup / "w.snn"), "-o", str(setup / "old.png")]) == 2
    msg = capsys.readouterr().err
    assert "snnctl draw: error:" in msg and os.strerror(err) in msg and "Traceback" not in msg
    assert snapshot(setup) == before and not list(setup.glob(".*tmp"))


def test_existing_output_keeps_its_mode(setup):
    from snnctl._io import atomic_write_text

    p = setup / "mode.txt"
    p.write_text("a")
    p.chmod(0o640)
    atomic_write_text(p, "b")
    assert p.read_text() == "b" and (p.stat().st_mode & 0o777) == 0o640
