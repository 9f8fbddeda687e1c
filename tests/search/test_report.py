"""Reconstruction reports: every baseline, means and medians, realism measures with win counts, readable plots."""

import json

import numpy as np
import pytest

from snnctl.motion import load_bundled
from snnctl.motion.baselines import BASELINES
from snnctl.motion.realism import MEASURES
from snnctl.search import Execution, SearchSettings, fit_character, reconstruct, summary_line, write_report
from snnctl.search.reconstruct import METHODS, REPORT_MEASURES, summarize
from snnctl.search.report import _figure

DOFS = ["RightKnee.z", "LeftHip.z", "RightElbow.z"]


@pytest.fixture(scope="module")
def report():
    walk = load_bundled("walk")
    cs = fit_character(walk, SearchSettings.preset("refine", limit=40), dofs=DOFS,
                       execution=Execution(workers=1, progress=False))
    return reconstruct(cs, load_bundled("turn_left0"))[1]


def test_every_dof_has_every_measure_for_every_method(report):
    assert METHODS == ("snn", *BASELINES) and REPORT_MEASURES == ("err", *MEASURES)
    for row in report["dofs"].values():
        for m in METHODS:
            assert np.isfinite(row[m]) and np.isfinite(row[f"lag_{m}"])
            for measure in MEASURES:
                assert np.isfinite(row[f"{measure}_{m}"]) and row[f"{measure}_{m}"] >= 0
        assert row["n_segments_reference"] >= 1 and np.isfinite(row["sparc_reference"])
    assert report["smoothing_s"] == pytest.approx(1 / 60)  # turn_left0 is 30 fps


def test_summary_means_medians_and_win_counts_match_the_rows(report):
    s, rows = report["summary"], list(report["dofs"].values())
    for measure in REPORT_MEASURES:
        key = (lambda m: m) if measure == "err" else (lambda m, ms=measure: f"{ms}_{m}")
        e = s["measures"][measure]
        for m in METHODS:
            vals = [r[key(m)] for r in rows]
            assert e["mean"][m] == pytest.approx(np.mean(vals)) and e["median"][m] == pytest.approx(np.median(vals))
        for b in BASELINES:
            assert e["snn_beats"][b] == sum(r[key("snn")] < r[key(b)] for r in rows)
    for b in BASELINES:  # the flat ERR keys older readers use
        assert s[f"snn_beats_{b}"] == s["measures"]["err"]["snn_beats"][b]
        assert s[f"median_{b}"] == s["measures"]["err"]["median"][b]


def test_a_median_is_not_dominated_by_one_blow_up():
    rows = {f"d{i}": {"snn": 0.05, "cubic": 0.04, "pchip": 0.06, "linear": 0.07} for i in range(4)}
    rows["d4"] = {"snn": 0.05, "cubic": 5.0, "pchip": 0.06, "linear": 0.07}
    for r in rows.values():
        r.update({f"{ms}_{m}": r[m] for ms in MEASURES for m in METHODS})
    e = summarize(rows)["measures"]["err"]
    assert e["mean"]["cubic"] > e["mean"]["snn"] and e["median"]["cubic"] < e["median"]["snn"]
    assert e["snn_beats"]["cubic"] == 1


def test_a_measure_undefined_on_a_dof_leaves_that_dof_out():
    rows = {"a": {"snn": 0.1, "cubic": 0.2, "pchip": 0.2, "linear": 0.2},
            "b": {"snn": 0.3, "cubic": 0.2, "pchip": 0.2, "linear": 0.2}}
    for r in rows.values():
        r.update({f"{ms}_{m}": r[m] for ms in MEASURES for m in METHODS})
    rows["b"]["sparc_error_snn"] = float("nan")
    s = summarize(rows)["measures"]
    assert s["err"]["n"] == 2 and s["sparc_error"]["n"] == 1 and s["sparc_error"]["snn_beats"]["cubic"] == 1


def test_summary_line_names_every_baseline_and_measure(report):
    text = summary_line(report)
    head = text.splitlines()[0]
    assert "SNN beats cubic on" in head and "PCHIP on" in head and "linear on" in head and "median" in head
    for label in ("ERR (position)", "velocity error", "peak-speed timing", "SPARC distance"):
        assert label in text
    assert f"of {len(DOFS)} DOFs" in text


def test_report_files_hold_every_method(report, tmp_path):
    write_report(report, tmp_path)
    md = (tmp_path / "report.md").read_text()
    assert all(w in md for w in ("PCHIP", "linear", "cubic", "median", "velocity error", "SPARC"))
    data = json.loads((tmp_path / "report.json").read_text())
    assert set(data["summary"]["measures"]) == set(REPORT_MEASURES)
    assert "tracks" not in data and data["smoothing_s"] == report["smoothing_s"]


def test_plots_draw_every_baseline_and_the_legend_covers_no_data(report):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = _figure(report, DOFS, "t")
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    for ax in fig.axes[::2]:
        labels = {line.get_label() for line in ax.get_lines()}
        assert {"reference", "SNN", "cubic", "PCHIP", "linear", "triggers", "target"} <= labels
    assert all(ax.get_legend() is None for ax in fig.axes) and len(fig.legends) == 1
    box = fig.legends[0].get_window_extent(renderer)
    for ax in fig.axes:
        assert not box.overlaps(ax.get_window_extent(renderer))


# ---------------------------------------------------------------- lag
def test_a_track_never_lags_itself_and_a_delay_is_recovered():
    from snnctl.search import lag_seconds, make_task, velocity_lag_seconds

    task = make_task(load_bundled("walk"), "RightKnee.z")  # 1.27 s: short enough to bias a naive estimator
    ref, t = task.reference, task.t
    assert lag_seconds(ref, ref, task.dt) == 0.0 and velocity_lag_seconds(ref, ref, task.dt) == 0.0
    for delay in (-0.04, 0.015, 0.1):
        late = np.interp(t - delay, t, ref)
        assert lag_seconds(ref, late, task.dt) == pytest.approx(delay, abs=2e-3)
        assert velocity_lag_seconds(ref, late, task.dt) == pytest.approx(delay, abs=2e-3)
    assert lag_seconds(ref, np.full_like(ref, 0.3), task.dt) == 0.0  # a track that does not vary has no lag


def test_the_lag_is_the_best_correlation_over_the_overlap():
    from snnctl.search import lag_seconds

    rng = np.random.default_rng(5)
    a, b = rng.normal(size=400).cumsum(), rng.normal(size=400).cumsum()
    best, arg = -np.inf, None  # the definition, one shift at a time
    for s in range(-30, 31):
        x, y = a[max(0, -s): 400 - max(0, s)], b[max(0, s): 400 - max(0, -s)]
        r = np.corrcoef(x, y)[0, 1]
        if r > best:
            best, arg = r, s
    assert lag_seconds(a, b, 0.01) == pytest.approx(arg * 0.01)
