"""The validation suite runs (``run_all.py --quick``) and its table is filled from the scripts' JSON."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

VALIDATION = Path(__file__).resolve().parents[2] / "validation"
sys.path.insert(0, str(VALIDATION))

import params as P  # noqa: E402


def test_scripts_write_to_scratch_unless_told():
    assert P.DEFAULT_OUT == VALIDATION / "scratch" and P.RECORD_OUT == VALIDATION / "out"
    assert P.parse_args("x", ["--out", str(VALIDATION / "scratch")]).out == P.DEFAULT_OUT
    for name in ("fig3_step_responses", "parity", "bench_simulators", "bench_motion_io", "bench_studio", "run_all"):
        text = (VALIDATION / f"{name}.py").read_text()
        assert 'default="validation/out"' not in text and ("P.DEFAULT_OUT" in text or "P.parse_args(" in text), name
    makefile = (VALIDATION.parent / "Makefile").read_text()
    assert "validation/run_all.py --out validation/out" in makefile


def test_provenance_records_settings_code_version_and_machine(tmp_path, monkeypatch):
    import argparse

    args = argparse.Namespace(out=VALIDATION / "scratch", quick=True, workers=1, words=3)
    prov = P.provenance(args)
    assert set(prov) == {"settings", "code_version", "machine"}
    assert prov["settings"]["options"] == {"out": "validation/scratch", "quick": True, "workers": 1, "words": 3}
    assert prov["settings"]["quick"] is True and prov["settings"]["eps"] == P.EPS
    assert prov["machine"]["cores"] >= 1 and prov["machine"]["versions"]["numpy"]
    assert prov["code_version"] != "unknown"  # the tests run from a checkout
    P.save_results(tmp_path, "x", None, {"n": 1}, args)
    saved = json.loads((tmp_path / "x.json").read_text())
    assert saved["n"] == 1 and saved["code_version"] == prov["code_version"]
    assert saved["settings"]["options"]["words"] == 3
    monkeypatch.setattr(P, "HERE", tmp_path / "not_a_checkout" / "validation")
    (tmp_path / "not_a_checkout" / "validation").mkdir(parents=True)
    assert P.code_version() == "unknown"


def _run_all(out, *extra, timeout=900):
    return subprocess.run([sys.executable, str(VALIDATION / "run_all.py"), "--quick", "--out", str(out), *extra],
                          capture_output=True, text=True, timeout=timeout)


def test_one_cheap_script_and_its_row(tmp_path):
    p = _run_all(tmp_path, "--only", "fig9_transfer_different", timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    data = json.loads((tmp_path / "fig9_transfer_different.json").read_text())
    assert set(data["holds"]) == {"walk->run lags", "walk->run covers less range", "run->walk leads"}
    assert data["machine"]["cores"] >= 1 and data["settings"]["eps"] == 0.08
    assert data["settings"]["quick"] is True and data["code_version"] == P.code_version() != "unknown"
    assert (tmp_path / "fig9_transfer_different.png").stat().st_size > 1000
    table = (tmp_path / "RESULTS.md").read_text()
    assert "Fig. 9 / §4.4 walk → run lag" in table
    # the fits are cached in the output folder and reused
    assert list((tmp_path / "controllers").glob("walk_*.json"))
    p = _run_all(tmp_path, "--only", "fig9_transfer_different", timeout=300)
    assert "reused" in (tmp_path / "logs" / "fig9_transfer_different.log").read_text()


def test_a_failing_script_is_reported(tmp_path, monkeypatch):
    import run_all

    monkeypatch.setattr(run_all, "SCRIPTS", (("fig6_interpolation", ["--no-such-option"], ["--no-such-option"],
                                              False),))
    assert run_all.main(["--out", str(tmp_path), "--quick"]) == 1
    table = (tmp_path / "RESULTS.md").read_text()
    assert "FAILED" in table and "**not measured**" in table


def test_crop_keeps_one_second():
    from snnctl.motion import load_bundled

    m = P.crop(load_bundled("walk"), 1.0)
    assert m.duration == pytest.approx(1.0, abs=1 / 30)
    assert m.angles.shape[0] == m.times.shape[0]


@pytest.mark.slow
def test_run_all_quick(tmp_path):
    p = _run_all(tmp_path)
    assert p.returncode == 0, p.stdout + p.stderr
    table = (tmp_path / "RESULTS.md").read_text()
    for name in ("fig6_interpolation", "fig7_reconstruction", "fig8_transfer_similar", "fig9_transfer_different",
                 "fig12_mocap_hand", "timings", "transfer_bound"):
        assert (tmp_path / f"{name}.png").exists() and (tmp_path / f"{name}.json").exists(), name
        assert f"({name}.png)" in table, name
    assert "not measured" not in table and "not understood" not in table


def test_code_version_is_dirty_for_code_changes_not_for_the_record(tmp_path, monkeypatch):
    import subprocess

    def git(*cmd):
        subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@example.org", *cmd], cwd=tmp_path,
                       check=True, capture_output=True)

    (tmp_path / "validation" / "out").mkdir(parents=True)
    (tmp_path / "validation" / "out" / "fig.json").write_text("{}\n")
    (tmp_path / "code.py").write_text("x = 1\n")
    git("init", "-q")
    git("add", "-A")
    git("commit", "-q", "-m", "start")
    monkeypatch.setattr(P, "HERE", tmp_path / "validation")
    monkeypatch.setattr(P, "RECORD_OUT", tmp_path / "validation" / "out")
    clean = P.code_version()
    assert clean != "unknown" and not clean.endswith("-dirty")
    (tmp_path / "validation" / "out" / "fig.json").write_text('{"rewritten": true}\n')
    assert P.code_version() == clean
    (tmp_path / "code.py").write_text("x = 2\n")
    assert P.code_version() == clean + "-dirty"
