"""The generalisation suite across takes (validation/carry.py): its pairs, its statistics, its data, its run."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import wilcoxon

VALIDATION = Path(__file__).resolve().parents[2] / "validation"
sys.path.insert(0, str(VALIDATION))

import carry as C  # noqa: E402
import run_all  # noqa: E402
from snnctl.motion import load_motion  # noqa: E402

TEST_TAKES = {"cmu_01_03_a", "cmu_01_03_b", "boxing_toes_a", "boxing_toes_b"}


def test_every_split_take_goes_both_ways_and_the_sets_are_marked():
    pairs = C.pairs()
    assert {p["set"] for p in pairs} == {"calibration", "test"}
    splits = {(p["sources"][0], p["target"]) for p in pairs if p["kind"] == "split"}
    assert splits == {(a, b) for a, b in splits} | {(b, a) for a, b in splits} and len(splits) == 6
    for p in pairs:
        clips = {*p["sources"], p["target"]}
        assert p["target"] not in p["sources"]
        # the test set is the new takes and nothing else; calibration pairs never touch them
        assert (p["set"] == "test") == bool(clips & TEST_TAKES) and (p["set"] == "test") == (clips <= TEST_TAKES)
        assert len({C.skeleton_of(c) for c in clips}) == 1  # the same skeleton
    loo = [p for p in pairs if p["kind"] == "leave_one_out"]
    assert sorted(p["target"] for p in loo) == sorted(C.WALKERS)
    assert all(sorted([*p["sources"], p["target"]]) == sorted(C.WALKERS) for p in loo)
    assert [p for p in pairs if p["kind"] == "excerpts"] == [
        {"name": "cmu_01_01 -> cmu_01_01_test", "set": "calibration", "kind": "excerpts",
         "sources": ["cmu_01_01"], "target": "cmu_01_01_test"}]
    quick = C.pairs(quick=True)
    assert {p["set"] for p in quick} == {"calibration", "test"} and all(p in pairs for p in quick)
    assert len({p["name"] for p in pairs}) == len(pairs)


def test_the_takes_are_disjoint_excerpts_of_one_skeleton():
    for first, second, fps in (("cmu_01_03_a", "cmu_01_03_b", 120.0), ("boxing_toes_a", "boxing_toes_b", 100.0)):
        a, b = load_motion(VALIDATION / "data" / f"{first}.bvh"), load_motion(VALIDATION / "data" / f"{second}.bvh")
        assert a.dof_names == b.dof_names and a.fps == pytest.approx(fps, rel=1e-5) == b.fps
        assert a.duration == pytest.approx(10.0, abs=0.02) and b.duration == pytest.approx(10.0, abs=0.02)
        assert not {f.tobytes() for f in a.angles} & {f.tobytes() for f in b.angles}  # no frame in both
    readme = (VALIDATION / "data" / "README.md").read_text()
    for name in TEST_TAKES:
        assert f"`{name}.bvh`" in readme


def _rows(rng, n, **shift):
    base = rng.uniform(0.02, 0.08, n)
    rows = []
    for i in range(n):
        r = {"dof": f"d{i}", "snn": base[i], "own_drive_alone": base[i] * 1.1}
        for m in C.COMPARED:
            r[m] = base[i] + shift.get(m, 0.0) + rng.normal(0, 0.004)
        for m in ("snn", *C.COMPARED):
            r[f"velocity_{m}"] = r[m] * 2
        rows.append(r)
    return rows


def test_compare_counts_wins_tests_pairs_and_names_the_worst():
    rng = np.random.default_rng(0)
    rows = _rows(rng, 40, linear=0.01, own=-0.02, drive_alone=0.0)
    s = C.compare(rows)
    snn = np.array([r["snn"] for r in rows])
    for m in C.COMPARED:
        other = np.array([r[m] for r in rows])
        assert s["transfer_beats"][m] == pytest.approx(np.mean(snn < other))
        w = wilcoxon(snn, other)
        assert s["wilcoxon"][m]["p_value"] == pytest.approx(w.pvalue)
        assert s["wilcoxon"][m]["median_difference"] == pytest.approx(np.median(snn - other))
        assert s["mean"][m] == pytest.approx(other.mean()) and s["median"][m] == pytest.approx(np.median(other))
    assert s["transfer_beats"]["linear"] > 0.9 and s["wilcoxon"]["linear"]["p_value"] < 1e-6
    assert s["transfer_beats"]["own"] < 0.1
    excess = sorted(((r["snn"] - r["linear"], r["dof"]) for r in rows), reverse=True)[:C.N_WORST]
    assert [w["dof"] for w in s["worst_vs_linear"]] == [d for _, d in excess]
    assert s["velocity"]["transfer_beats"]["linear"] == s["transfer_beats"]["linear"]  # velocity = 2 × ERR here
    own = np.array([r["own"] for r in rows])
    assert s["own_fit"]["beats"]["drive_alone"] == pytest.approx(np.mean(own < [r["own_drive_alone"] for r in rows]))
    assert s["own_fit"]["beats"]["pchip"] == pytest.approx(np.mean(own < [r["pchip"] for r in rows]))
    assert "training" in s["own_fit"]["what"]


def test_identical_tracks_give_no_test_and_no_wins():
    rows = [{"dof": "a", "snn": 0.05, "own_drive_alone": 0.05, **{m: 0.05 for m in C.COMPARED},
             **{f"velocity_{m}": 0.1 for m in ("snn", *C.COMPARED)}}] * 3
    s = C.compare(rows)
    assert s["wilcoxon"]["linear"] == {"n": 3, "median_difference": 0.0, "statistic": None, "p_value": None}
    assert s["transfer_beats"]["linear"] == 0.0 and C.compare([]) == {"n_dofs": 0}


def test_the_criteria_are_at_least_the_targets():
    rows = _rows(np.random.default_rng(1), 20)
    s = C.compare(rows)
    for m, v in C.TARGETS.items():
        s["transfer_beats"][m] = v
    for m, v in C.OWN_TARGETS.items():
        s["own_fit"]["beats"][m] = v
    s["velocity"]["transfer_beats"]["linear"] = C.VELOCITY_TARGET
    assert all(C.holds(s).values())
    s["transfer_beats"]["linear"] = C.TARGETS["linear"] - 1e-9
    assert C.holds(s)["transfer_beats_linear"] is False
    assert set(C.holds(s)) == ({f"transfer_beats_{m}" for m in C.TARGETS} | {f"own_beats_{m}" for m in C.OWN_TARGETS}
                               | {"velocity_beats_linear"})


def test_pair_rows_take_the_transfer_from_one_report_and_the_own_fit_from_the_other():
    def row(v):
        r = {m: v for m in ("snn", *C.COMPARED[:-1])}
        r.update({f"velocity_rms_error_{m}": 2 * v for m in ("snn", *C.COMPARED[:-1])}, n_triggers=5)
        return r

    transfer = {"dofs": {"a": row(0.3), "b": row(0.2)}}
    own = {"dofs": {"b": row(0.1), "c": row(0.1)}}
    (r,) = C.pair_rows(transfer, own)
    assert r["dof"] == "b" and r["snn"] == 0.2 and r["own"] == 0.1 and r["own_drive_alone"] == 0.1
    assert r["linear"] == 0.2 and r["velocity_snn"] == 0.4 and r["velocity_own"] == 0.2


@pytest.mark.slow
def test_carry_quick_through_run_all(tmp_path):
    p = subprocess.run([sys.executable, str(VALIDATION / "run_all.py"), "--quick", "--out", str(tmp_path), "--only",
                        "carry"], capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stdout + p.stderr
    data = json.loads((tmp_path / "carry.json").read_text())
    assert set(data["pools"]) == {"calibration", "test"} and data["targets"]["judged_on"] == "test"
    assert set(data["holds"]) == set(data["holds_calibration"]) and data["settings"]["quick"] is True
    for pair in data["pairs"].values():
        assert pair["stats"]["n_dofs"] == 3 and pair["max_linear_difference_own_vs_transfer"] == 0.0
    assert data["pools"]["test"]["n_dofs"] == 6 and data["code_version"] != "unknown"
    assert (tmp_path / "carry.png").stat().st_size > 1000
    table = (tmp_path / "RESULTS.md").read_text()
    for claim, *_ in run_all.rows_carry(data):
        assert claim in table
    assert "not understood" not in table
    # the fits are cached and reused
    p = subprocess.run([sys.executable, str(VALIDATION / "carry.py"), "--quick", "--out", str(tmp_path),
                        "--workers", "1"], capture_output=True, text=True, timeout=900)
    assert p.returncode == 0 and "fitted" not in p.stdout and "reused" in p.stdout
