"""Rotation-faithful DOFs: on spins, rolls and flips made from the bundled walk (two full turns of the root
about each axis), no Euler DOF jumps by more than the joint's true rotation change; the reconstruction reports
the geodesic error per joint."""

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from snnctl.motion import bundled_path, read_bvh, read_deepmimic, write_bvh
from snnctl.motion.deepmimic import choose_euler_order
from snnctl.motion.kinematics import forward_kinematics, local_rotations, position_error, rotation_error_deg
from snnctl.search import Execution, SearchSettings


def _turned(tmp_path, axis, turns=2.0):
    doc = json.loads(Path(bundled_path("walk")).read_text())
    frames = np.array(doc["Frames"])
    phi = np.linspace(0.0, turns * 2 * np.pi, len(frames))[:, None]
    root = Rotation.from_euler(axis, phi) * Rotation.from_quat(frames[:, [5, 6, 7, 4]])
    frames[:, 4:8] = root.as_quat()[:, [3, 0, 1, 2]]
    path = tmp_path / f"turn_{axis}.txt"
    path.write_text(json.dumps({"Loop": "none", "Frames": frames.tolist()}))
    return path, root


def _worst_excess_deg(m):
    """Largest amount (degrees) by which one Euler DOF's frame-to-frame change exceeds its joint's rotation change."""
    worst = 0.0
    for joint, rot in local_rotations(m).items():
        order = m.rotation_orders.get(joint, "")
        if len(order) < 3:
            continue
        change = np.degrees((rot[:-1].inv() * rot[1:]).magnitude())
        for a in order.lower():
            jump = np.degrees(np.abs(np.diff(m.dof(f"{joint}.{a}"))))
            worst = max(worst, float((jump - change).max()))
    return worst


@pytest.mark.parametrize("axis", ["x", "y", "z"], ids=["roll", "spin", "flip"])
def test_no_euler_jump_above_the_rotation_change(tmp_path, axis):
    path, root = _turned(tmp_path, axis)
    m = read_deepmimic(path)
    assert _worst_excess_deg(m) < 0.5  # measured: 0.23° (roll), 0.03° (spin, flip)
    got = local_rotations(m)["Root"]
    assert np.all((got.inv() * root).magnitude() < 1e-9)  # the whole rotation is kept


def test_fixed_order_shows_the_artefact_the_choice_avoids(tmp_path):
    path, _ = _turned(tmp_path, "y")
    fixed = read_deepmimic(path, euler="ZYX")
    assert _worst_excess_deg(fixed) > 45  # measured: 101° (gimbal lock of ZYX in a spin about y)
    auto = read_deepmimic(path)
    assert auto.rotation_orders["Root"] != "ZYX"
    assert max(rotation_error_deg(fixed, auto).values()) < 1e-6  # same rotations, other angles


def test_chosen_orders_survive_bvh(tmp_path):
    path, _ = _turned(tmp_path, "y")
    m = read_deepmimic(path)
    write_bvh(m, tmp_path / "spin.bvh")
    back = read_bvh(tmp_path / "spin.bvh")
    assert back.rotation_orders["Root"] == m.rotation_orders["Root"]
    assert max(rotation_error_deg(m, back.select(m.dof_names)).values()) < 1e-5
    assert position_error(m, back.select(m.dof_names)) < 1e-8
    assert forward_kinematics(m).shape == (m.n_frames, len(m.skeleton.joints), 3)


def test_choose_euler_order_keeps_the_default_when_safe():
    r = Rotation.from_euler("ZYX", np.column_stack([np.linspace(0, 2, 30), np.full(30, 0.5), np.zeros(30)]))
    assert choose_euler_order(r) == "ZYX"
    assert choose_euler_order(Rotation.from_euler("ZYX", [[0.0, 1.4, 0.0]] * 3)) != "ZYX"


def test_reconstruction_reports_joint_rotation_error(tmp_path):
    from snnctl.search import fit_character, reconstruct, write_report

    path, _ = _turned(tmp_path, "y")
    m = read_deepmimic(path)
    dofs = [d for d in m.dof_names if d.startswith("Root.")]
    cs = fit_character(m, SearchSettings.preset("refine", limit=3), dofs=dofs,
                       execution=Execution(workers=1, progress=False))
    rec, report = reconstruct(cs, m)
    err = report["joints"]["Root"]["rotation_error_deg"]
    assert err == pytest.approx(rotation_error_deg(m, rec)["Root"]) and 0 < err < 180
    write_report(report, tmp_path / "r")
    assert "joint rot" in (tmp_path / "r" / "report.md").read_text()
    assert json.loads((tmp_path / "r" / "report.json").read_text())["summary"]["mean_rotation_error_deg"] == err
