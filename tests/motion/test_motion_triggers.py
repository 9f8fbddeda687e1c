import numpy as np
import pytest

from snnctl.errors import MotionError
from snnctl.motion import (
    Triggers,
    add_trigger,
    find_triggers,
    find_triggers_robust,
    load_bundled,
    move_trigger,
    remove_trigger,
    target_staircase,
)
from snnctl.motion.triggers import DEFAULT_MIN_EXCURSION, DEFAULT_MIN_EXCURSION_RAD


def test_exact_sign_changes_and_plateau():
    t = np.arange(7.0)
    v = np.array([0.0, 1.0, 1.0, 1.0, 0.0, -1.0, 0.0])
    tr = find_triggers(t, v)
    # plateau 1..3 gives triggers at its start and end; minimum at 5; start and end always
    assert tr.indices.tolist() == [0, 1, 3, 5, 6]
    np.testing.assert_array_equal(target_staircase(tr, t), [1, 1, 1, -1, -1, 0, 0])


def test_staircase_is_next_trigger_value():
    tr = Triggers([0.0, 1.0, 2.0], [5.0, 7.0, 3.0], [0, 10, 20])
    np.testing.assert_array_equal(target_staircase(tr, [-1.0, 0.0, 0.5, 1.0, 1.5, 2.0, 3.0]),
                                  [5, 7, 7, 3, 3, 3, 3])


def test_robust_reduces_cmu_noise(cmu):
    exact = [len(find_triggers(cmu.times, cmu.dof(d))) for d in cmu.dof_names]
    robust = [len(find_triggers_robust(cmu.times, cmu.dof(d))) for d in cmu.dof_names]
    # measured: median 17.5/s exact vs 2.8/s robust on this 4 s clip
    assert np.median(robust) / cmu.duration < 4.0 < np.median(exact) / cmu.duration


@pytest.mark.parametrize("name", ["walk", "run", "0walk_forward", "turn_left0", "turn_right1"])
def test_robust_keeps_real_extrema(name):
    m = load_bundled(name)
    for d in m.dof_names:
        v = m.dof(d)
        h = max(DEFAULT_MIN_EXCURSION * np.ptp(v), DEFAULT_MIN_EXCURSION_RAD)
        ex, rb = find_triggers(m.times, v), find_triggers_robust(m.times, v)
        for a, b, c in zip(ex.indices[:-2], ex.indices[1:-1], ex.indices[2:]):
            if min(abs(v[b] - v[a]), abs(v[b] - v[c])) >= 2 * h:
                assert np.any(np.abs(rb.indices - b) <= 1), (d, b)


def test_robust_values_are_raw_samples(walk):
    v = walk.dof("RightKnee.z")
    tr = find_triggers_robust(walk.times, v)
    np.testing.assert_array_equal(tr.values, v[tr.indices])
    assert tr.indices[0] == 0 and tr.indices[-1] == walk.n_frames - 1


def test_edit_triggers():
    t = np.linspace(0, 1, 11)
    v = t ** 2
    tr = find_triggers(t, v)
    assert len(tr) == 2
    tr2 = add_trigger(tr, 0.5, times=t, values=v)
    assert tr2.values.tolist() == [0.0, 0.25, 1.0] and tr2.indices.tolist() == [0, -1, 10]
    assert len(tr) == 2  # pure
    tr3 = move_trigger(tr2, 1, 0.6, 0.4)
    assert tr3.times[1] == 0.6 and tr3.values[1] == 0.4
    assert move_trigger(tr2, 0, value=2.0).values[0] == 2.0
    assert len(remove_trigger(tr3, 1)) == 2
    np.testing.assert_array_equal(target_staircase(tr3, [0.0, 0.7]), [0.4, 1.0])


@pytest.mark.parametrize("call, match", [
    (lambda tr: add_trigger(tr, 0.5), "value is required"),
    (lambda tr: add_trigger(tr, 1.5, 0.0), "strictly inside"),
    (lambda tr: add_trigger(tr, 0.25, 0.0), "already a trigger"),
    (lambda tr: move_trigger(tr, 1, 0.9, 0.0), "strictly between"),
    (lambda tr: move_trigger(tr, 0, 0.1), "start"),
    (lambda tr: move_trigger(tr, 5, 0.1), "out of range"),
    (lambda tr: remove_trigger(tr, -1), "end"),
    (lambda tr: remove_trigger(tr, 0), "start"),
])
def test_edit_errors(call, match):
    tr = Triggers([0.0, 0.25, 0.75, 1.0], [0, 1, 0, 1], [0, 1, 2, 3])
    with pytest.raises(MotionError, match=match):
        call(tr)


def test_triggers_validation():
    with pytest.raises(MotionError, match="strictly increasing"):
        Triggers([0.0, 0.0], [1, 2], [0, 1])
    with pytest.raises(MotionError, match="at least"):
        find_triggers([0.0], [1.0])
