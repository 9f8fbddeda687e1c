"""Decisions made from the signal: trigger detector, DOFs that do not move, rest frames; transfer never aborts."""

import json

import numpy as np
import pytest

from snnctl.cli import main
from snnctl.errors import MotionError, ParameterError
from snnctl.motion import (
    AUTO_ROBUST_RATIO,
    Joint,
    Motion,
    Skeleton,
    choose_trigger_mode,
    detect_triggers,
    find_triggers,
    find_triggers_robust,
    load_bundled,
    write_bvh,
)
from snnctl.motion.clean import drop_rest_frames, rest_frames, still_dofs, still_tolerance
from snnctl.motion.triggers import trigger_noise_ratio
from snnctl.search import Execution, SearchSettings


def _synthetic(noise_deg=0.0, seed=0):
    t = np.linspace(0.0, 2.0, 241)
    sk = Skeleton((Joint("A", None, (0, 0, 0), ("Zrotation", "Xrotation", "Yrotation")),
                   Joint("B", "A", (0, 1, 0), ("Zrotation",))))
    ang = np.stack([0.3 * np.sin(2 * np.pi * t), np.clip(np.sin(3 * np.pi * t), -0.5, 0.5),
                    0.2 * np.cos(np.pi * t), 0.5 * np.sin(4 * np.pi * t) ** 2], axis=1)
    ang = ang + np.random.default_rng(seed).normal(0.0, np.deg2rad(noise_deg), ang.shape)
    return Motion("syn", sk, sk.dof_names, ang, t, 120.0)


def _modes(m):
    return [choose_trigger_mode(m.times, m.dof(d)) for d in m.dof_names if d not in still_dofs(m)]


def test_clean_synthetic_gets_exact_and_noisy_gets_robust():
    assert set(_modes(_synthetic())) == {"exact"}
    noisy = [choose_trigger_mode(m.times, m.dof("A.z")) for m in (_synthetic(0.2, s) for s in range(3))]
    assert noisy == ["robust"] * 3


def test_cmu_mocap_mostly_robust_deepmimic_mostly_exact(cmu, walk):
    cmu_modes, walk_modes = _modes(cmu), _modes(walk)
    # measured: 65 % of the bundled CMU DOFs robust, 0-6 % of the DeepMimic ones
    assert cmu_modes.count("robust") / len(cmu_modes) > 0.5
    assert walk_modes.count("exact") / len(walk_modes) > 0.9


@pytest.mark.parametrize("name", ["walk", "run"])
def test_decision_does_not_flip_on_fps(name):
    m = load_bundled(name)
    for d in m.dof_names:
        if d in still_dofs(m):
            continue
        v = m.dof(d)
        t60 = np.arange(m.n_frames) / 60.0
        assert choose_trigger_mode(t60, v) == choose_trigger_mode(t60 * 60.0 / 60.0024, v), d


def test_detect_triggers_modes(walk):
    v = walk.dof("RightKnee.z")
    assert np.array_equal(detect_triggers(walk.times, v, mode="exact").indices,
                          find_triggers(walk.times, v).indices)
    assert np.array_equal(detect_triggers(walk.times, v, mode="robust").indices,
                          find_triggers_robust(walk.times, v).indices)
    auto = detect_triggers(walk.times, v)
    assert trigger_noise_ratio(walk.times, v) <= AUTO_ROBUST_RATIO
    assert np.array_equal(auto.indices, find_triggers(walk.times, v).indices)
    with pytest.raises(MotionError, match="allowed: exact, robust, auto"):
        detect_triggers(walk.times, v, mode="fast")


def test_make_task_records_the_detector(cmu, walk):
    from snnctl.search.task import make_task

    assert make_task(walk, "RightKnee.z").trigger_mode == "exact"
    robust = [d for d in cmu.dof_names[:20] if d not in still_dofs(cmu)
              and choose_trigger_mode(cmu.times, cmu.dof(d)) == "robust"]
    assert make_task(cmu, robust[0]).trigger_mode == "robust"
    assert make_task(cmu, robust[0], trigger_mode="exact").trigger_mode == "exact"
    with pytest.raises(ParameterError, match="allowed"):
        make_task(walk, "RightKnee.z", trigger_mode="fast")


def test_noise_dofs_do_not_move(walk):
    from snnctl.search.task import make_task

    angles = walk.angles.copy()
    i = walk.dof_index("RightElbow.z")
    # the residue an axis conversion leaves on a fixed joint: 3e-5 degrees
    angles[:, i] = 0.2 + np.deg2rad(3e-5) * np.sin(np.linspace(0, 6, walk.n_frames))
    m = walk.with_angles(angles)
    assert "RightElbow.z" in still_dofs(m) and "RightKnee.z" not in still_dofs(m)
    assert still_tolerance(m) == pytest.approx(1e-3 * np.ptp(walk.angles, axis=0).max())
    with pytest.raises(MotionError, match="does not move"):
        make_task(m, "RightElbow.z")


def test_rest_frames(cmu):
    posed = cmu.with_angles(np.vstack([np.zeros((1, cmu.n_dofs)), cmu.angles[1:]]))
    assert rest_frames(posed) == 1
    cut = drop_rest_frames(posed)
    assert cut.n_frames == cmu.n_frames - 1 and cut.times[0] == cmu.times[1]
    assert np.array_equal(cut.root_positions, cmu.root_positions[1:])
    assert rest_frames(cmu) == 0
    assert rest_frames(_synthetic()) == 0  # starts at zero on A.z but moves smoothly out of it


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    from snnctl.search import fit_character

    out = tmp_path_factory.mktemp("fit") / "c.json"
    cs = fit_character(load_bundled("walk"), SearchSettings.preset("refine", limit=3),
                       dofs=["RightKnee.z", "RightElbow.z"], out=out, execution=Execution(workers=1, progress=False))
    return cs, out


def test_transfer_skips_still_dofs_and_reports_uncontrolled(fitted, walk):
    from snnctl.search import format_table, reconstruct

    cs, _ = fitted
    angles = walk.angles.copy()
    angles[:, walk.dof_index("RightElbow.z")] = 0.4
    target = Motion("still_elbow", walk.skeleton, walk.dof_names, angles, walk.times, walk.fps,
                    walk.root_positions, length_unit_m=walk.length_unit_m)
    rec, report = reconstruct(cs, target, trigger_mode="exact")
    assert list(report["dofs"]) == ["RightKnee.z"] and report["dofs"]["RightKnee.z"]["triggers"] == "exact"
    assert "does not move" in report["skipped"]["RightElbow.z"]
    assert "LeftKnee.z" in report["uncontrolled"] and "RightKnee.z" not in report["uncontrolled"]
    assert "Neck.z" not in report["uncontrolled"]  # it does not move in the walk
    assert np.array_equal(rec.dof("RightElbow.z"), target.dof("RightElbow.z"))
    assert report["joints"]["RightKnee"]["rotation_error_deg"] > 0
    assert report["summary"]["mean_position_error"] > 0
    assert report["summary"]["mean_position_error_cm"] == pytest.approx(100 * report["summary"]["mean_position_error"])
    table = format_table(report)
    assert "RightElbow.z             skipped: does not move" in table and "no controller" in table


def test_reconstruct_cli_triggers_and_rest_frames(fitted, walk, tmp_path, capsys):
    _, ctl = fitted
    posed = walk.with_angles(np.vstack([np.zeros((1, walk.n_dofs)), walk.angles[1:]]))
    src = tmp_path / "posed.bvh"
    write_bvh(posed, src)
    out = tmp_path / "rec.bvh"
    assert main(["reconstruct", str(ctl), str(src), "-o", str(out), "--json"]) == 0
    err = capsys.readouterr().err
    assert err.startswith("snnctl reconstruct: warning: ") and "rest (T-pose) frame" in err
    assert main(["reconstruct", str(ctl), str(src), "-o", str(out), "--json", "--triggers", "robust",
                 "--drop-rest-frames"]) == 0
    text = capsys.readouterr().out
    report = json.loads(text[text.index("{"):])
    assert "dropped 1 rest frame" in text
    assert report["dofs"]["RightKnee.z"]["triggers"] == "robust"
    # the BVH pads the knee with x and y channels at 0: they do not move, so they are not "without a controller"
    assert "RightKnee.x" not in report["uncontrolled"] and "LeftKnee.z" in report["uncontrolled"]
    glb = tmp_path / "rec.glb"
    assert main(["reconstruct", str(ctl), "walk", "-o", str(glb), "--report", str(tmp_path / "r")]) == 0
    from snnctl.motion import load_motion

    assert load_motion(glb).n_frames == walk.n_frames
    assert main(["reconstruct", str(ctl), "walk", "-o", str(tmp_path / "rec.fbx")]) == 2
    assert "can only write .bvh, .glb, .gltf" in capsys.readouterr().err


def test_motion_triggers_cli_names_the_detector(tmp_path, capsys):
    assert main(["motion", "triggers", "walk", "--dof", "RightKnee.z", "-o", str(tmp_path / "a.png")]) == 0
    assert "(exact)" in capsys.readouterr().out
    assert main(["motion", "triggers", "walk", "--dof", "RightKnee.z", "--triggers", "robust",
                 "-o", str(tmp_path / "b.png")]) == 0
    assert "(robust)" in capsys.readouterr().out
