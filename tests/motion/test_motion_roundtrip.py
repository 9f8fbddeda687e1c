"""BVH -> Motion -> BVH keeps every angle within 1e-6 degrees; DeepMimic -> BVH keeps the poses."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from snnctl.motion import bundled_path, load_bundled, read_bvh, read_deepmimic, write_bvh

HELD_OUT_CMU = Path(__file__).resolve().parents[2] / "validation" / "data" / "cmu_01_01_test.bvh"


def _raw_frames(path):
    lines = Path(path).read_text().splitlines()
    k = lines.index("MOTION")
    return np.array([line.split() for line in lines[k + 3:] if line.strip()], dtype=float)


def _angle_diff_deg(a, b):
    # written angles are unwrapped (same rotation, may differ by 360 from the file's)
    return np.abs((a - b + 180.0) % 360.0 - 180.0)


@pytest.mark.parametrize("path", [bundled_path("cmu_01_01"), HELD_OUT_CMU], ids=["bundled", "held-out-8s"])
def test_bvh_round_trip_within_1e6_degrees(path, tmp_path):
    m = read_bvh(path)
    out = tmp_path / "rt.bvh"
    write_bvh(m, out)
    raw, back = _raw_frames(path), _raw_frames(out)
    assert raw.shape == back.shape
    pos = np.zeros(raw.shape[1], bool)
    pos[:3] = True  # the CMU root's X/Y/Zposition
    assert np.max(np.abs(raw[:, pos] - back[:, pos])) < 1e-6
    assert np.max(_angle_diff_deg(raw[:, ~pos], back[:, ~pos])) < 1e-6
    m2 = read_bvh(out)
    assert m2.skeleton == m.skeleton
    np.testing.assert_allclose(m2.angles, m.angles, atol=np.deg2rad(1e-6))
    assert m2.fps == pytest.approx(m.fps, rel=1e-12)


def _rotations(m, joint):
    order = m.rotation_orders[joint]
    cols = [m.dof(f"{joint}.{a.lower()}") for a in order]
    return Rotation.from_euler(order, np.stack(cols, axis=1)).as_matrix()


@pytest.mark.parametrize("name", ["walk", "run", "turn_left0"])
def test_deepmimic_to_bvh_keeps_poses(name, tmp_path):
    m = load_bundled(name)
    out = tmp_path / "dm.bvh"
    write_bvh(m, out)
    back = read_bvh(out)
    np.testing.assert_allclose(back.root_positions, m.root_positions, atol=1e-8)
    for joint in m.rotation_orders:
        np.testing.assert_allclose(_rotations(back, joint), _rotations(m, joint), atol=1e-8)


def test_deepmimic_euler_matches_quaternions():
    import json

    frames = np.array(json.loads(Path(bundled_path("walk")).read_text())["Frames"])
    m = read_deepmimic(bundled_path("walk"))
    q = frames[:, 12:16]  # neck (w, x, y, z)
    expected = Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix()
    np.testing.assert_allclose(_rotations(m, "Neck"), expected, atol=1e-10)
    np.testing.assert_allclose(m.dof("RightKnee.z"), frames[:, 20], atol=1e-12)
    np.testing.assert_allclose(np.diff(m.times), frames[:-1, 0])


def test_written_files_respect_the_umask(tmp_path):
    import os
    import stat

    old = os.umask(0o027)
    try:
        write_bvh(load_bundled("walk"), tmp_path / "a.bvh")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.bvh").stat().st_mode) == 0o640
    os.chmod(tmp_path / "a.bvh", 0o604)
    write_bvh(load_bundled("walk"), tmp_path / "a.bvh")  # an existing file keeps its permissions
    assert stat.S_IMODE((tmp_path / "a.bvh").stat().st_mode) == 0o604
