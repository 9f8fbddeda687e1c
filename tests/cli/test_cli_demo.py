"""The README's main command: ``snnctl demo`` fits the bundled walk, reconstructs it and a variant."""

import json

from snnctl.cli import main
from snnctl.motion import read_bvh


def test_demo_writes_controllers_bvh_and_reports(tmp_path, capsys):
    (tmp_path / "walk_controllers.json").write_text("{}")  # a stale file does not block the demo
    assert main(["demo", "--out", str(tmp_path), "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert "SNN beats cubic on" in out and "turn_left0" in out
    data = json.loads((tmp_path / "walk_controllers.json").read_text())
    assert data["motion"] == "walk" and len(data["dofs"]) == 28 and len(data["skipped"]) == 3
    for name in ("walk", "turn_left0"):
        assert read_bvh(tmp_path / f"{name}_reconstructed.bvh").n_frames > 30
        rep = json.loads((tmp_path / f"report_{name}" / "report.json").read_text())
        assert rep["summary"]["n_dofs"] == 28
