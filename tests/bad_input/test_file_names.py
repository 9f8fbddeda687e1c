"""File names that are not UTF-8 (byte 0xff) or hold a newline: every command opens such a file or reports it, in
one printable line (the byte as ``\\xff``, the newline as ``\\n``), even to a stream that is ASCII only."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from bad_input_cases import case, case_timeout, check, fitted_fixture, word_file_fixture  # noqa: F401 - fixtures

from snnctl.cli import main
from snnctl.motion import bundled_path

FF = os.fsdecode(b"\xff")  # how Python hands the byte 0xff of a file name to the program
WALK_TEXT = Path(str(bundled_path("walk"))).read_text()

CASES = [
    case("fit-missing-non-utf8", ["fit", "{tmp}/" + FF + ".bvh", "-o", "{tmp}/x.json"], "\\xff.bvh: no such file"),
    case("fit-missing-newline", ["fit", "{tmp}/a\nb.bvh", "-o", "{tmp}/x.json"], "a\\nb.bvh: no such file"),
    case("fit-output-non-utf8-over-input", ["fit", "{tmp}/" + FF + ".txt", "--no-progress", "-o",
                                            "{tmp}/" + FF + ".txt"], "\\xff.txt: the output is also an input",
         files={FF + ".txt": WALK_TEXT}),
    case("convert-newline-bad-extension", ["motion", "convert", "walk", "{tmp}/a\nb.txt"],
         "a\\nb.txt: can only write"),
    case("convert-non-utf8-input-missing", ["motion", "convert", "{tmp}/" + FF + ".bvh", "{tmp}/x.bvh"], "\\xff"),
    case("triggers-non-utf8-unknown-dof", ["motion", "triggers", "{tmp}/" + FF + ".txt", "--dof", "Nope.z", "-o",
                                           "{tmp}/p.png"], "Nope.z", files={FF + ".txt": WALK_TEXT}),
    case("export-non-utf8-missing", ["export", "{tmp}/" + FF + ".json", "--format", "graph", "-o", "{tmp}/o"],
         "\\xff.json"),
    case("reconstruct-non-utf8-missing", ["reconstruct", "{tmp}/" + FF + ".json", "walk", "-o", "{tmp}/r.bvh"],
         "\\xff.json"),
    case("simulate-non-utf8-missing", ["simulate", "{tmp}/" + FF + "\n.snn"], "\\xff\\n.snn"),
    case("simulate-tab-in-csv-name", ["simulate", "{word}", "--input", "{tmp}/a\tb.csv", "-o",
                                              "{tmp}/a\tb.csv"], "a\\tb.csv: the output is also an input",
         files={"a\tb.csv": "time,angle\n0,0\n0.1,0.5\n"}),
]


@pytest.mark.parametrize("c", CASES)
def test_reported_in_one_printable_line(c, tmp_path, capsys, word_file):
    err = check(c, tmp_path, capsys, word=word_file)
    (line,) = [ln for ln in err.splitlines() if ": error: " in ln]
    assert line.isprintable() and FF not in err


def test_every_command_opens_a_non_utf8_file_name(tmp_path, capsys):
    """convert, info, triggers, fit, reconstruct (with its report) and export on files and folders named with the
    byte 0xff. A report and a plot show the name as ``\\xff``; the controller file keeps the motion's name as the
    fit always did (JSON escapes it)."""
    src = tmp_path / f"{FF}.txt"
    src.write_text(WALK_TEXT)
    for argv in (["motion", "convert", str(src), str(tmp_path / f"{FF}.bvh")],
                 ["motion", "convert", str(src), str(tmp_path / f"{FF}.glb")],
                 ["motion", "info", str(tmp_path / f"{FF}.bvh")],
                 ["motion", "triggers", str(src), "--dof", "RightKnee.z", "-o", str(tmp_path / f"{FF}.svg")],
                 ["fit", str(src), "--dofs", "RightKnee.z", "--limit", "5", "--workers", "1", "--no-progress",
                  "-o", str(tmp_path / f"{FF}.json")],
                 ["reconstruct", str(tmp_path / f"{FF}.json"), str(src), "-o", str(tmp_path / f"r{FF}.bvh"),
                  "--report", str(tmp_path / f"rep{FF}")],
                 ["export", str(tmp_path / f"{FF}.json"), "--format", "brian2", "-o", str(tmp_path / f"ex{FF}")]):
        assert main(argv) == 0, capsys.readouterr().err
        err = capsys.readouterr().err
        assert "Traceback" not in err and "error" not in err
    assert json.loads((tmp_path / f"{FF}.json").read_text())["motion"] == FF  # as before: the fit is unchanged
    assert "Reconstruction of \\xff" in (tmp_path / f"rep{FF}" / "report.md").read_text()
    assert (tmp_path / f"ex{FF}" / "RightKnee.z.py").is_file() and (tmp_path / f"{FF}.svg").is_file()


@pytest.mark.parametrize("argv,code", [
    (["fit", "{tmp}/ünï\udcff.bvh", "-o", "{tmp}/x.json"], 2),  # an error line with both kinds of odd bytes
    (["motion", "convert", "walk", "{tmp}/ünï\udcff.bvh"], 0),  # a success printing that name
])
def test_an_ascii_terminal_gets_escapes_not_a_traceback(argv, code, tmp_path):
    env = {**os.environ, "PYTHONIOENCODING": "ascii", "LC_ALL": "C"}
    argv = [os.fsencode(a.format(tmp=tmp_path)) for a in argv]
    p = subprocess.run([sys.executable, "-m", "snnctl", *argv], capture_output=True, env=env, timeout=120)
    assert p.returncode == code and b"Traceback" not in p.stderr, p.stderr[-2000:]
    if code:
        (line,) = p.stderr.decode("ascii").splitlines()
        assert line.startswith("snnctl fit: error: ") and "\\xff" in line
    else:
        assert b"frames" in p.stdout and (tmp_path / "ünï\udcff.bvh").is_file()
