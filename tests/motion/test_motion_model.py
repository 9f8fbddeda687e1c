import numpy as np
import pytest

from snnctl.errors import MotionError, UnknownDOFError
from snnctl.motion import Joint, Motion, Skeleton, list_bundled, load_bundled


def _sk():
    return Skeleton((Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation")),
                     Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
                     Joint("Knee_End", "Knee", (0, -1, 0), (), end_site=True)))


def test_skeleton_helpers():
    sk = _sk()
    assert sk.dof_names == ("Hip.z", "Hip.x", "Knee.z")
    assert sk.children("Hip") == ("Knee",)
    assert sk.joint("Knee").rotation_order == "Z"
    np.testing.assert_allclose(sk.rest_pose()[-1], [0, -2, 0])
    with pytest.raises(MotionError, match="did you mean Knee"):
        sk.joint("Kne")


@pytest.mark.parametrize("joints, match", [
    ((Joint("A", "B", (0, 0, 0)),), "must come before"),
    ((Joint("A", None, (0, 0, 0)), Joint("A", "A", (0, 0, 0))), "twice"),
    ((Joint("A", None, (0, 0, 0)), Joint("E", "A", (0, 0, 0), end_site=True), Joint("B", "E", (0, 0, 0))),
     "is an end site"),
])
def test_bad_skeletons(joints, match):
    with pytest.raises(MotionError, match=match):
        Skeleton(joints)


def test_motion_validation():
    sk = _sk()
    t = np.array([0.0, 0.1, 0.2])
    m = Motion("m", sk, sk.dof_names, np.zeros((3, 3)), t, 10.0)
    assert m.n_frames == 3 and m.duration == pytest.approx(0.2)
    assert m.rotation_orders == {"Hip": "ZX", "Knee": "Z"}
    assert not m.angles.flags.writeable
    with pytest.raises(MotionError, match="shape"):
        Motion("m", sk, sk.dof_names, np.zeros((3, 2)), t, 10.0)
    with pytest.raises(MotionError, match="non-finite"):
        Motion("m", sk, sk.dof_names, np.full((3, 3), np.nan), t, 10.0)
    with pytest.raises(MotionError, match="strictly increasing"):
        Motion("m", sk, sk.dof_names, np.zeros((3, 3)), t[::-1], 10.0)
    with pytest.raises(MotionError, match="dof_names must match"):
        Motion("m", sk, ("a", "b", "c"), np.zeros((3, 3)), t, 10.0)
    with pytest.raises(MotionError, match="fps"):
        Motion("m", sk, sk.dof_names, np.zeros((3, 3)), t, 0.0)


def test_dof_lookup_lists_close_matches(walk):
    assert walk.dof("RightKnee.z").shape == (walk.n_frames,)
    with pytest.raises(UnknownDOFError, match="RightKnee.z") as exc:
        walk.dof("RightKnee.x")
    assert isinstance(exc.value, KeyError)
    lo, hi = walk.dof_range("RightKnee.z")
    assert lo < hi


def test_with_angles_and_select(walk):
    m2 = walk.with_angles(walk.angles * 0)
    assert m2.skeleton is walk.skeleton and np.all(m2.angles == 0)
    sel = walk.select(["LeftKnee.z", "RightHip.x"])
    assert sel.dof_names == ("RightHip.x", "LeftKnee.z")
    np.testing.assert_array_equal(sel.dof("LeftKnee.z"), walk.dof("LeftKnee.z"))


@pytest.mark.parametrize("name", list_bundled())
def test_bundled_tracks_are_unwrapped(name):
    m = load_bundled(name)
    assert m.name == name
    assert np.all(np.abs(np.diff(m.angles, axis=0)) < np.pi)


def test_bundled_clip_sizes():
    assert load_bundled("walk").n_frames == 39
    assert load_bundled("cmu_01_01").n_dofs == 93
    assert len(list_bundled()) == 11 and {"jump", "kick", "punch"} <= set(list_bundled())
    with pytest.raises(MotionError, match="did you mean walk"):
        load_bundled("wlk")
