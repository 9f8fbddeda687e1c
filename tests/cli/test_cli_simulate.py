"""``snnctl simulate``: both backends, inputs, JSON, and exit status 2 on bad input."""

import json

import pytest

from snnctl.cli import main

B3 = "examples/words/fig2_b3.snn"


def test_step_response_json_same_on_both_backends(capsys, tmp_path):
    out = {}
    for backend in ("reference", "brian2"):
        assert main(["simulate", B3, "--input", "step:0.5", "--duration", "0.3", "--backend", backend,
                     "-o", str(tmp_path / f"{backend}.png"), "--json"]) == 0
        out[backend] = json.loads(capsys.readouterr().out)
        assert (tmp_path / f"{backend}.png").read_bytes()[:4] == b"\x89PNG"
    a, b = out["reference"], out["brian2"]
    assert a["backend"] == "reference" and b["backend"] == "brian2" and a["genome"] == [1, 1, 1, 1, 1, 50, 50]
    def same(d):
        return {k: v for k, v in d.items() if k not in ("backend", "output")}

    assert same(a) == same(b) and a["spike_counts"] and len(a["theta"]) == 300


def test_csv_input(tmp_path, capsys):
    f = tmp_path / "d.csv"
    f.write_text("time,angle\n0,0\n0.1,0.2\n0.2,0.4\n")
    assert main(["simulate", B3, "--input", str(f), "-o", str(tmp_path / "r.png")]) == 0


@pytest.mark.parametrize("argv,message", [
    (["--input", "wave:1"], "unknown kind 'wave'"),
    (["--input", "step:abc"], "'abc' is not a number"),
    (["--input", "step:0.5", "--duration", "-1"], "-1 is out of range"),
    (["--input", "step:0.5", "--backend", "nest"], "unknown simulator backend 'nest'"),
    (["--input", "{tmp}/nan.csv"], "NaN"),
])
def test_bad_input(argv, message, tmp_path, capsys):
    (tmp_path / "nan.csv").write_text("time,angle\n0,0\n0.1,nan\n")
    argv = ["simulate", B3, "-o", str(tmp_path / "r.png")] + [a.format(tmp=tmp_path) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "r.png").exists()
