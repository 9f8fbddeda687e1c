"""The command line: parse, genome, draw, --version, and exit status 2 on bad input."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from snnctl import __version__
from snnctl.cli import main

ROOT = Path(__file__).resolve().parents[2]
B2 = ROOT / "examples" / "words" / "fig2_b2.snn"


def test_parse_prints_word_genome_counts(capsys):
    assert main(["parse", str(B2)]) == 0
    out = capsys.readouterr().out
    assert "ff eN => syn adapt" in out and "genome:   [1,0,1,1,0,15,15]" in out
    assert "eN 2, dN 2, PSI 1, MN 30  (total 35)" in out


def test_parse_json(capsys):
    assert main(["parse", str(B2), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["genome"] == [1, 0, 1, 1, 0, 15, 15] and data["neurons"]["MN"] == 30
    assert data["n_neurons"] == 35


def test_parse_no_genome(capsys, tmp_path):
    f = tmp_path / "w.snn"
    f.write_text("net theta_d -> theta { bus + { ff eN => syn MN[7] } bus - { ff eN => syn MN[5] } }")
    assert main(["parse", str(f)]) == 0
    assert "genome:   none (bus + has a pool of 7 MN" in capsys.readouterr().out


def test_genome_prints_canonical_word(capsys):
    assert main(["genome", "1,0,1,1,0,15,15"]) == 0
    assert capsys.readouterr().out == "\n".join(B2.read_text().splitlines()[2:]) + "\n"


@pytest.mark.parametrize("argv,message", [
    (["genome", "1,0,1"], "has 3"),
    (["genome", "1,0,1,1,0,15,16"], "gene 7 (n-) is 16"),
    (["parse", "no/such/file.snn"], "no such file"),
    (["draw", "no/such/file.snn", "-o", "x.png"], "no such file"),
])
def test_bad_input_exits_2_with_one_message(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and err.count("\n") == 1


def test_malformed_word_from_stdin_exits_2():
    r = subprocess.run([sys.executable, "-m", "snnctl", "parse", "-"], input="net theta_d -> theta { bus + }",
                       capture_output=True, text=True)
    assert r.returncode == 2 and r.stdout == ""
    assert "<stdin>:1:30: unexpected '}'" in r.stderr and "^" in r.stderr and "Traceback" not in r.stderr


def test_draw(tmp_path, capsys):
    out = tmp_path / "net.png"
    assert main(["draw", str(B2), "-o", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_version():
    r = subprocess.run([sys.executable, "-m", "snnctl", "--version"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == f"snnctl {__version__}"


def test_usage_error_exits_2():
    r = subprocess.run([sys.executable, "-m", "snnctl", "parse"], capture_output=True, text=True)
    assert r.returncode == 2 and "usage:" in r.stderr
