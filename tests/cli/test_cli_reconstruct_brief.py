"""``snnctl reconstruct`` without ``--report``: the same motion, the SNN's ERR alone, none of the report's work."""

import json

import numpy as np
import pytest

from snnctl.cli import main
from snnctl.motion import load_bundled, read_bvh
from snnctl.search import Execution, SearchSettings, fit_character, reconstruct


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    out = tmp_path_factory.mktemp("brief") / "c.json"
    return fit_character(load_bundled("walk"), SearchSettings.preset("refine", limit=20),
                         dofs=["RightKnee.z", "LeftHip.z"], out=out,
                         execution=Execution(workers=1, progress=False)), out


def test_no_report_is_the_same_motion_with_the_same_err(fitted):
    cs, _ = fitted
    walk = load_bundled("walk")
    rec, full = reconstruct(cs, walk)
    rec_brief, brief = reconstruct(cs, walk, report=False)
    assert np.array_equal(rec.angles, rec_brief.angles)
    assert {d: r["snn"] for d, r in brief["dofs"].items()} == {d: r["snn"] for d, r in full["dofs"].items()}
    assert all(set(r) == {"snn", "triggers"} for r in brief["dofs"].values())
    assert "tracks" not in brief and "joints" not in brief
    assert brief["summary"]["mean_snn"] == pytest.approx(full["summary"]["mean_snn"])
    assert brief["summary"]["own_motion"] is True and brief["summary"]["n_dofs"] == 2


def test_the_command_without_report_prints_the_err_and_no_table(fitted, tmp_path, capsys):
    _, controllers = fitted
    out = tmp_path / "w.bvh"
    assert main(["reconstruct", str(controllers), "walk", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "2 DOFs, mean ERR SNN" in text and "--report compares it" in text and f"wrote {out}" in text
    assert "cubic" not in text.split("(--report")[0]  # no comparison was computed
    assert read_bvh(out).n_frames == load_bundled("walk").n_frames


def test_json_still_gives_the_whole_comparison(fitted, tmp_path, capsys):
    _, controllers = fitted
    assert main(["reconstruct", str(controllers), "walk", "-o", str(tmp_path / "w.bvh"), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert "cubic" in rep["dofs"]["RightKnee.z"] and "joints" in rep
