"""The report's yardsticks: the SNN next to its drive alone and every in-betweener, per DOF and pooled."""

import json

import numpy as np
import pytest

from snnctl.cli import main
from snnctl.motion import load_bundled
from snnctl.motion.baselines import BASELINES, INBETWEENERS
from snnctl.motion.drive import drive_signal
from snnctl.motion.error import SEARCH_ERROR
from snnctl.search import (
    Execution,
    SearchSettings,
    fit_character,
    make_task,
    reconstruct,
    save_controllers,
    summary_line,
    write_report,
)
from snnctl.search.reconstruct import YARDSTICKS, summarize, velocity_rms_error

DOFS = ["RightKnee.z", "LeftHip.z", "RightElbow.z", "Chest.z"]


@pytest.fixture(scope="module")
def fitted():
    return fit_character(load_bundled("walk"), SearchSettings.preset("refine", limit=40), dofs=DOFS,
                         execution=Execution(workers=1, progress=False))


@pytest.fixture(scope="module")
def transfer(fitted):
    return reconstruct(fitted, load_bundled("turn_left0"))[1]


def test_every_row_has_every_yardstick_by_err_and_velocity(transfer):
    assert YARDSTICKS == ("drive_alone", *INBETWEENERS)
    for row in transfer["dofs"].values():
        for m in ("snn", *YARDSTICKS):
            assert np.isfinite(row[m]) and row[m] >= 0
            assert np.isfinite(row[f"velocity_rms_error_{m}"]) and row[f"velocity_rms_error_{m}"] >= 0


def test_the_yardsticks_are_what_they_say(fitted, transfer):
    motion = load_bundled("turn_left0")
    for dof, row in transfer["dofs"].items():
        e = fitted.entries[dof]
        # the controller's own drive and ease (never refitted on the new motion), read without its lead
        task = make_task(motion, dof, scale=e.scale, drive=e.drive, lead=e.lead, ease=e.ease)
        alone = drive_signal(task.triggers, task.t, e.drive, 0.0, e.ease)
        assert row["drive_alone"] == pytest.approx(float(SEARCH_ERROR(task.reference, alone)), rel=1e-12)
        assert e.lead > 0 and row["drive_alone"] != float(SEARCH_ERROR(task.reference, task.target))
        for name, fn in INBETWEENERS.items():
            assert row[name] == pytest.approx(float(SEARCH_ERROR(task.reference, fn(task.triggers, task.t))),
                                              rel=1e-12)


def test_the_pooled_yardsticks_match_the_rows(transfer):
    s, rows = transfer["summary"], list(transfer["dofs"].values())
    y = s["yardsticks"]
    assert y["methods"] == list(YARDSTICKS)
    for measure, key in (("err", lambda m: m), ("velocity_rms_error", lambda m: f"velocity_rms_error_{m}")):
        e = y[measure]
        snn = np.array([r[key("snn")] for r in rows])
        assert e["n"] == len(rows) and e["mean"]["snn"] == pytest.approx(snn.mean())
        for m in YARDSTICKS:
            it = np.array([r[key(m)] for r in rows])
            assert e["snn_beats"][m] == int(np.sum(snn < it)) and e["others_beat"][m] == int(np.sum(it < snn))
            assert e["mean"][m] == pytest.approx(it.mean()) and e["median"][m] == pytest.approx(np.median(it))
            assert e["median_difference"][m] == pytest.approx(np.median(snn - it))
    for m in YARDSTICKS:  # the flat keys, as the baselines have them
        assert s[f"snn_beats_{m}"] == y["err"]["snn_beats"][m] and s[f"mean_{m}"] == y["err"]["mean"][m]
    for b in BASELINES:  # what older readers use is unchanged
        assert s[f"snn_beats_{b}"] == s["measures"]["err"]["snn_beats"][b] == y["err"]["snn_beats"][b]


def test_the_summary_says_how_often_linear_and_the_drive_would_have_done_better(transfer):
    rows = list(transfer["dofs"].values())
    n = len(rows)
    linear_better = sum(r["linear"] < r["snn"] for r in rows)
    beats_drive = sum(r["snn"] < r["drive_alone"] for r in rows)
    text = summary_line(transfer)
    assert f"linear through the same keys would have been better on {linear_better} of {n} DOFs" in text
    assert f"the network beats the drive it follows (alone, lead 0) on {beats_drive} of {n} DOFs" in text
    for label in ("drive alone", "Bezier", "min jerk", "PCHIP", "cubic", "median SNN − it"):
        assert label in text
    # and says so when the network loses to its drive on most of them
    drive_better = sum(r["drive_alone"] < r["snn"] for r in rows)
    verdict = f"does not earn its place (the drive alone, the eased interpolant through the same keys, is closer to " \
              f"the reference on {drive_better} of {n})"
    assert (verdict in text) == (2 * beats_drive < n)


def test_the_summary_says_when_the_network_does_not_earn_its_place(transfer):
    import copy

    for snn_wins in (False, True):
        made = copy.deepcopy(transfer)
        y = made["summary"]["yardsticks"]["err"]
        n = y["n"]
        y["snn_beats"]["drive_alone"] = n if snn_wins else 0
        y["others_beat"]["drive_alone"] = 0 if snn_wins else n
        assert ("does not earn its place" in summary_line(made)) is not snn_wins


def test_report_files_carry_the_yardsticks(transfer, tmp_path):
    write_report(transfer, tmp_path)
    md = (tmp_path / "report.md").read_text()
    assert "ERR (* better than the SNN)" in md and "velocity RMS / range" in md
    assert "linear through the same keys would have been better on" in md
    for dof in DOFS:
        assert sum(line.startswith(dof) for line in md.splitlines()) == 2  # both tables
    data = json.loads((tmp_path / "report.json").read_text())
    assert data["summary"]["yardsticks"]["err"]["n"] == len(DOFS)
    assert all("bezier" in r and "velocity_rms_error_min_jerk" in r for r in data["dofs"].values())


def test_reconstruct_report_on_the_command_line(fitted, tmp_path, capsys):
    ctl = tmp_path / "walk.json"
    save_controllers(ctl, fitted)
    out = tmp_path / "t.bvh"
    assert main(["reconstruct", str(ctl), "turn_left0", "-o", str(out), "--report", str(tmp_path / "r")]) == 0
    printed = capsys.readouterr().out
    assert "linear through the same keys would have been better on" in printed and "drive alone" in printed
    assert "the network beats the drive it follows" in (tmp_path / "r" / "report.md").read_text()


def test_rows_without_the_yardsticks_are_summarised_as_before():
    rows = {"a": {"snn": 0.1, "cubic": 0.2, "pchip": 0.2, "linear": 0.05}}
    s = summarize(rows)
    assert "yardsticks" not in s and s["snn_beats_linear"] == 0 and "snn_beats_drive_alone" not in s
    rows["a"].update({m: 0.3 for m in YARDSTICKS if m not in rows["a"]})
    rows["a"].update({f"velocity_rms_error_{m}": 0.1 for m in ("snn", *YARDSTICKS)})
    y = summarize(rows)["yardsticks"]
    assert y["err"]["snn_beats"]["drive_alone"] == 1 and y["err"]["others_beat"]["linear"] == 1
    assert y["velocity_rms_error"]["snn_beats"]["linear"] == 0  # a tie is no win


def test_velocity_rms_error_is_relative_to_the_reference_velocity_range():
    t = np.arange(0.0, 2.0, 1e-3)
    ref = np.sin(2 * np.pi * t) + 0.3 * np.sin(6 * np.pi * t)
    assert velocity_rms_error(ref, ref, 1e-3, smoothing=0.01) == 0.0
    half = velocity_rms_error(ref, 0.5 * ref, 1e-3, smoothing=0.01)
    assert velocity_rms_error(ref, 0.0 * ref, 1e-3, smoothing=0.01) == pytest.approx(2 * half)
    # the same in any unit of angle and time
    assert velocity_rms_error(3 * ref, 1.5 * ref, 2e-3, smoothing=0.02) == pytest.approx(half)
    batch = velocity_rms_error(ref, np.vstack([ref, 0.5 * ref]), 1e-3, smoothing=0.01)
    assert batch.tolist() == pytest.approx([0.0, half])
    assert np.isnan(velocity_rms_error(np.full_like(t, 0.2), ref, 1e-3, smoothing=0.01))


def test_the_report_says_how_the_controllers_were_made(fitted, transfer):
    # the default search's record, and "own" for a file from before the ease was recorded
    assert transfer["fitted_with"] == {"search": "refine", "ease": "coarticulated"}
    assert "(search refine, ease coarticulated)" in summary_line(transfer)
    from dataclasses import replace

    older = replace(fitted, search={k: v for k, v in fitted.search.items() if k != "ease"})
    assert reconstruct(older, load_bundled("turn_left0"), report=False)[1]["fitted_with"]["ease"] == "own"
