"""The two in-betweeners animators use: auto-clamped Bezier (Blender's F-curve handles) and minimum jerk."""

import json
import subprocess

import numpy as np
import pytest

from snnctl.errors import MotionError
from snnctl.motion.baselines import BASELINES, INBETWEENERS, auto_clamped_bezier, minimum_jerk
from snnctl.motion.triggers import Triggers

NEW = (auto_clamped_bezier, minimum_jerk)
H = 1e-6  # step of the one-sided difference quotients (the curves are evaluated in double precision)


def _keys(rng, n=7, monotone=False):
    times = np.cumsum(rng.uniform(0.05, 1.0, n))
    values = rng.normal(0.0, 1.0, n)
    return Triggers(times - times[0], np.sort(values) if monotone else values, np.arange(n))


def _slopes(fn, tr, at):
    """The one-sided slopes (left, right) of ``fn`` through ``tr`` at times ``at``."""
    at = np.asarray(at, dtype=float)
    x0 = fn(tr, at)
    return (x0 - fn(tr, at - H)) / H, (fn(tr, at + H) - x0) / H


def _extreme(values):
    """Keys that are not strictly between their neighbours' values (the two ends count as extremes)."""
    down, up = np.r_[0.0, values[:-1] - values[1:]], np.r_[values[1:] - values[:-1], 0.0]
    ext = ((down <= 0) & (up <= 0)) | ((down >= 0) & (up >= 0))
    ext[[0, -1]] = True
    return ext


@pytest.mark.parametrize("fn", NEW)
def test_passes_through_every_key_and_holds_the_ends(fn):
    rng = np.random.default_rng(1)
    for _ in range(20):
        tr = _keys(rng, int(rng.integers(2, 10)))
        assert fn(tr, tr.times) == pytest.approx(tr.values, abs=1e-12)
        outside = fn(tr, [tr.times[0] - 1.0, tr.times[-1] + 1.0])
        assert outside.tolist() == [tr.values[0], tr.values[-1]]


@pytest.mark.parametrize("fn", NEW)
def test_monotone_between_keys_where_the_keys_are(fn):
    rng = np.random.default_rng(2)
    for _ in range(20):
        tr = _keys(rng, int(rng.integers(2, 10)), monotone=True)
        x = fn(tr, np.linspace(tr.times[0], tr.times[-1], 4001))
        assert np.all(np.diff(x) >= -1e-12)


@pytest.mark.parametrize("fn", NEW)
def test_non_finite_times_are_refused(fn):
    tr = Triggers([0.0, 1.0], [0.0, 1.0], [0, 1])
    with pytest.raises(MotionError, match="finite"):
        fn(tr, [0.5, np.nan])


def test_bezier_is_flat_at_local_extremes_holds_and_ends():
    rng = np.random.default_rng(3)
    for _ in range(20):
        tr = _keys(rng, 8)
        values = tr.values.copy()
        values[4] = values[3]  # a hold: two equal keys
        tr = Triggers(tr.times, values, tr.indices)
        ext = _extreme(values)
        left, right = _slopes(auto_clamped_bezier, tr, tr.times)
        scale = np.max(np.abs(np.diff(values) / np.diff(tr.times)))
        assert np.all(np.abs(right[ext][:-1]) < 1e-4 * scale)  # after the last key the value holds anyway
        assert np.all(np.abs(left[ext][1:]) < 1e-4 * scale)


def test_bezier_is_c1_at_keys_between_their_neighbours():
    rng = np.random.default_rng(4)
    n_inner = 0
    for _ in range(30):
        tr = _keys(rng, 9)
        inner = ~_extreme(tr.values)
        left, right = _slopes(auto_clamped_bezier, tr, tr.times[inner])
        scale = np.max(np.abs(np.diff(tr.values) / np.diff(tr.times)))
        assert left == pytest.approx(right, abs=1e-4 * scale)
        assert np.all(np.sign(left) == np.sign(np.diff(tr.values)[np.flatnonzero(inner)]))  # it goes on
        n_inner += int(inner.sum())
    assert n_inner > 50


def test_bezier_is_blenders_auto_clamped_f_curve():
    # Made with Blender 4.5.18 LTS (the `bpy` wheel from PyPI) for each key set: act = bpy.data.actions.new("a");
    # fc = act.fcurves.new("location", index=0); fc.auto_smoothing = "NONE"; fc.keyframe_points.insert(x, y) for
    # each key; every key's handle_left_type = handle_right_type = "AUTO_CLAMPED", interpolation = "BEZIER";
    # fc.update(); then round(fc.evaluate(t), 6) at each t. The key sets hit every branch of the rule: a key
    # whose handles would pass a neighbour's value (left and right), a lopsided pair of intervals (12 : 1, 6 : 1),
    # a maximum, two holds, two keys only. Blender works in single precision: hence the tolerance.
    cases = [
        ([0, 1, 2, 14, 15, 20, 26], [0, 4, 4.2, 9, 1, 1, 3],
         [2.1, 4.1, 6.1, 8.1, 10.1, 12.1, 14.1, 16.1, 18.1, 20.1, 22.1, 24.1],
         [4.231397, 5.052282, 5.957849, 6.864424, 7.73735, 8.525337, 8.822645, 1.0, 1.0, 1.001218, 1.529826,
          2.561962]),
        ([0, 2, 3, 9, 10], [0, 0.5, 3, 3.2, 6],
         [0.8692, 1.6385, 2.4077, 3.1769, 3.9462, 4.7154, 5.4846, 6.2538, 7.0231, 7.7923, 8.5615, 9.3308],
         [0.03937, 0.291149, 1.474531, 3.017017, 3.068527, 3.092376, 3.09951, 3.100059, 3.103842, 3.120834,
          3.161634, 3.884351]),
        ([0, 5], [1, -2],
         [0.4846, 0.8692, 1.2538, 1.6385, 2.0231, 2.4077, 2.7923, 3.1769, 3.5615, 3.9462, 4.3308, 4.7154],
         [0.937544, 0.798392, 0.582662, 0.298477, -0.039219, -0.409215, -0.785703, -1.141904, -1.454008,
          -1.704042, -1.880594, -1.978554]),
    ]
    for x, y, t, blender in cases:
        tr = Triggers(np.array(x, float), np.array(y, float), np.arange(len(x)))
        assert auto_clamped_bezier(tr, t) == pytest.approx(blender, abs=1e-5)
        # the rule is the same in any unit of time and value (seconds here, frames in Blender)
        scaled = Triggers(tr.times / 30.0, tr.values * 0.01, tr.indices)
        assert auto_clamped_bezier(scaled, np.array(t) / 30.0) == pytest.approx(np.array(blender) * 0.01, abs=1e-7)


def test_minimum_jerk_has_zero_velocity_and_acceleration_at_every_key():
    rng = np.random.default_rng(5)
    tr = _keys(rng, 8)
    span = np.diff(tr.times)
    inside = tr.times[:-1] + 1e-3 * span  # just after each key, and just before the next
    before = tr.times[1:] - 1e-3 * span
    rise = np.diff(tr.values)
    # θ − θ_k grows as 10 Δ τ³ near τ = 0: velocity and acceleration vanish there
    assert minimum_jerk(tr, inside) - tr.values[:-1] == pytest.approx(10 * rise * 1e-9, rel=1e-2)
    assert tr.values[1:] - minimum_jerk(tr, before) == pytest.approx(10 * rise * 1e-9, rel=1e-2)
    mid = minimum_jerk(tr, tr.times[:-1] + 0.5 * span)
    assert mid == pytest.approx(0.5 * (tr.values[:-1] + tr.values[1:]), abs=1e-12)


def test_minimum_jerk_is_the_quintic_in_segment_time():
    tr = Triggers([0.0, 2.0, 3.0], [1.0, 3.0, 2.0], [0, 1, 2])
    tau = np.linspace(0, 1, 11)
    h = 10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5
    assert minimum_jerk(tr, 2.0 * tau) == pytest.approx(1.0 + 2.0 * h, abs=1e-12)
    assert minimum_jerk(tr, 2.0 + tau) == pytest.approx(3.0 - h, abs=1e-12)


def test_the_baselines_registry_is_unchanged_and_the_in_betweeners_extend_it():
    assert list(BASELINES) == ["cubic", "pchip", "linear"]
    assert list(INBETWEENERS) == [*BASELINES, "bezier", "min_jerk"]
    assert INBETWEENERS["bezier"] is auto_clamped_bezier and INBETWEENERS["min_jerk"] is minimum_jerk


BLENDER_FCURVES = r"""
import json, sys
import bpy
out = []
for case in json.load(open(sys.argv[-1])):
    fc = bpy.data.actions.new("a").fcurves.new("location", index=0)
    fc.auto_smoothing = "NONE"
    for x, y in zip(case["x"], case["y"]):
        fc.keyframe_points.insert(x, y)
    for k in fc.keyframe_points:
        k.handle_left_type = k.handle_right_type = "AUTO_CLAMPED"
        k.interpolation = "BEZIER"
    fc.update()
    out.append([fc.evaluate(t) for t in case["t"]])
print("RESULT" + json.dumps(out))
"""


@pytest.mark.slow
def test_bezier_matches_blender_on_random_keys(tmp_path, bpy_python):
    python = bpy_python
    rng = np.random.default_rng(11)
    cases = []
    for i in range(40):
        n = int(rng.integers(2, 10))
        # frames as Blender keys them; every third set has lopsided intervals (12 : 1), every fourth rises only
        steps = rng.choice([1.0, 3.0, 12.0], n) if i % 3 == 0 else rng.uniform(0.5, 20.0, n)
        x = np.round(np.cumsum(steps) - steps[0], 3)
        y = np.round(rng.normal(0.0, 3.0, n), 3)
        y = np.sort(y) if i % 4 == 1 else y
        cases.append({"x": x.tolist(), "y": y.tolist(), "t": np.linspace(x[0], x[-1], 57).tolist()})
    (tmp_path / "cases.json").write_text(json.dumps(cases))
    (tmp_path / "fcurves.py").write_text(BLENDER_FCURVES)
    run = subprocess.run([python, str(tmp_path / "fcurves.py"), str(tmp_path / "cases.json")], capture_output=True,
                         text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    line = next(x for x in run.stdout.splitlines() if x.startswith("RESULT"))
    for case, blender in zip(cases, json.loads(line[len("RESULT"):])):
        tr = Triggers(np.array(case["x"]), np.array(case["y"]), np.arange(len(case["x"])))
        scale = max(np.ptp(case["y"]), 1.0)
        assert auto_clamped_bezier(tr, case["t"]) == pytest.approx(blender, abs=1e-5 * scale), case
