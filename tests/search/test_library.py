"""The controller library: a controller per kind of joint, shipped, driving a new character's keys."""

import json

import numpy as np
import pytest

from snnctl.errors import ControllerFileError, MotionError
from snnctl.motion import load_bundled
from snnctl.search import SearchSettings, reconstruct
from snnctl.search.library import (
    FALLBACK,
    FORMAT,
    LIBRARY_PATH,
    TRAINING,
    build_library,
    joint_kind,
    joint_kinds,
    library_controllers,
    library_from_data,
    library_to_data,
    load_library,
    save_library,
)


@pytest.mark.parametrize("dof, kind", [
    # the DeepMimic humanoid
    ("RightKnee.z", "knee"), ("LeftHip.x", "hip"), ("Chest.y", "spine"), ("Neck.z", "neck"), ("Root.x", "root"),
    ("LeftAnkle.z", "ankle"), ("RightShoulder.x", "shoulder"), ("LeftElbow.z", "elbow"),
    # the CMU BVH
    ("LeftUpLeg.z", "hip"), ("RightLeg.x", "knee"), ("LeftFoot.y", "ankle"), ("RightToeBase.x", "toe"),
    ("Hips.z", "root"), ("LowerBack.x", "spine"), ("Spine1.y", "spine"), ("Neck1.x", "neck"), ("Head.z", "head"),
    ("LeftArm.z", "shoulder"), ("RightForeArm.x", "elbow"), ("LeftHand.z", "wrist"), ("RThumb.x", "finger"),
    ("LFingers.y", "finger"), ("LeftFingerBase.x", "finger"), ("LHipJoint.z", "hip"),
    # ASF, Mixamo and others
    ("lhumerus.x", "shoulder"), ("rradius.x", "elbow"), ("rfemur.z", "hip"), ("ltibia.x", "knee"),
    ("mixamorig:LeftForeArm.x", "elbow"), ("Left_Wrist.y", "wrist"), ("RightCollar.z", "clavicle"),
    ("Ab.x", "spine"), ("Tail.x", FALLBACK), ("Spike.z", FALLBACK),
])
def test_a_joint_kind_comes_from_its_name(dof, kind):
    assert joint_kind(dof) == kind


def test_a_shoulder_next_to_an_arm_is_the_collar_bone():
    names = ["LeftShoulder.z", "LeftArm.z", "RightShoulder.z"]
    assert joint_kinds(names) == {"LeftShoulder.z": "clavicle", "LeftArm.z": "shoulder", "RightShoulder.z": "shoulder"}


@pytest.fixture(scope="module")
def shipped():
    return load_library()


def test_the_shipped_library_covers_the_bundled_skeletons_and_has_a_fallback(shipped):
    assert shipped.trained_on == TRAINING and FALLBACK in shipped.kinds
    for name in ("walk", "cmu_01_01"):
        m = load_bundled(name)
        kinds = set(joint_kinds(m.dof_names).values())
        assert kinds - {"clavicle"} <= set(shipped.kinds)  # CMU's collar bones never move: no family
    for kind, spec in shipped.kinds.items():
        assert spec.scale == 1.0 and spec.drive == "ease" and len(spec.ease) == 6
        assert shipped.members[kind] and 0 < shipped.errors[kind] < 0.2
        assert all(m.split(":")[0] in TRAINING for m in shipped.members[kind])
    assert json.loads(LIBRARY_PATH.read_text())["format"] == FORMAT


def test_a_motion_gets_its_kinds_controllers_in_units_of_its_own_keys(shipped):
    m = load_bundled("turn_left0")
    cs = library_controllers(m, shipped)
    kinds = joint_kinds(m.dof_names)
    for dof, e in cs.entries.items():
        kind, spec = shipped.spec_for(dof, names=m.dof_names)
        assert kind == kinds[dof] and (e.word, e.genome, e.gain, e.speed, e.ease) == (
            spec.word, spec.genome, spec.gain, spec.speed, spec.ease)
        assert e.scale == pytest.approx(np.ptp(e.trigger_values))
    rec, rep = reconstruct(cs, m)
    assert set(rep["dofs"]) == set(cs.entries) and rep["summary"]["mean_snn"] < 0.2


def test_keys_scaled_by_k_give_in_betweens_scaled_by_k(shipped):
    """The controller works in units of the keys' range: the response has the same shape at any size."""
    from snnctl.search.synthesize import synthesize

    walk = load_bundled("walk")
    keys = {"RightKnee.z": (np.array([0.0, 0.3, 0.7, 1.1]), np.array([-0.2, -1.1, -0.1, -0.9])),
            "RightHip.z": (np.array([0.0, 0.5, 1.1]), np.array([0.1, -0.4, 0.3]))}
    a = synthesize(library_controllers(keys, shipped), keys, walk)[1]["tracks"]
    big = {d: (t, 2.5 * v) for d, (t, v) in keys.items()}
    b = synthesize(library_controllers(big, shipped), big, walk)[1]["tracks"]
    for d in keys:
        np.testing.assert_allclose(b[d]["snn"], 2.5 * a[d]["snn"], rtol=1e-9, atol=1e-9)


def test_building_is_reproducible_and_round_trips(tmp_path):
    walk = load_bundled("walk")
    settings = SearchSettings.preset("refine", limit=6, tune=False)
    a = build_library([walk], settings, seed=1)
    b = build_library([walk], settings, seed=1)
    save_library(tmp_path / "a.json", a)
    save_library(tmp_path / "b.json", b)
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()
    back = load_library(tmp_path / "a.json")
    assert library_to_data(back) == library_to_data(a)
    kinds = joint_kinds(walk.dof_names)
    assert FALLBACK in a.kinds and set(a.kinds) <= set(kinds.values()) | {FALLBACK}
    for kind, members in a.members.items():  # every moving DOF of the clip is a member of its kind's family
        assert members and all(kind in (FALLBACK, kinds[m.split(":", 1)[1]]) for m in members)
    assert sum(len(v) for k, v in a.members.items() if k != FALLBACK) + len(a.skipped) == len(kinds)


@pytest.mark.slow
def test_the_shipped_library_is_what_make_library_fits(tmp_path):
    lib = build_library()
    save_library(tmp_path / "library.json", lib)
    assert (tmp_path / "library.json").read_bytes() == LIBRARY_PATH.read_bytes()


@pytest.mark.parametrize("change, words", [
    (lambda d: d.update(format="snnctl-controllers"), ["not a controller library"]),
    (lambda d: d.update(schema=99), ["schema 99", "library schema 1"]),
    (lambda d: d.pop("kinds"), ["missing field 'kinds'"]),
    (lambda d: d.update(kinds={}), ["kinds is {}"]),
    (lambda d: d["kinds"]["knee"].pop("spec"), ["kinds['knee']", "spec, error and members"]),
    (lambda d: d["kinds"]["knee"]["spec"].update(gain=-1.0), ["kinds['knee'].spec", "gain"]),
    (lambda d: d["params"].update(k_in="x"), ["params", "k_in"]),
])
def test_a_bad_library_file_is_refused_naming_the_field(shipped, change, words):
    data = library_to_data(shipped)
    change(data)
    with pytest.raises(ControllerFileError) as exc:
        library_from_data(data, source="lib.json")
    assert all(w in str(exc.value) for w in words), str(exc.value)


def test_keys_that_do_not_move_are_not_driven(shipped):
    keys = {"RightKnee.z": (np.array([0.0, 1.0]), np.array([0.3, 0.3]))}
    with pytest.raises(MotionError, match="none has keys that move"):
        library_controllers(keys, shipped)


def test_cli_reconstruct_and_synthesize_with_the_library(tmp_path, capsys):
    from snnctl.cli import main
    from snnctl.search import load_controllers

    out = tmp_path / "t.bvh"
    assert main(["reconstruct", "--library", "turn_left0", "-o", str(out)]) == 0
    cs = load_controllers(tmp_path / "t.controllers.json")
    assert cs.entries and json.loads((tmp_path / "t.keys.json").read_text())["controllers"] == "t.controllers.json"
    keys = tmp_path / "k.csv"
    keys.write_text("time,dof,value\n0,RightKnee.z,-10\n0.4,RightKnee.z,-60\n0.8,RightKnee.z,-5\n")
    assert main(["synthesize", "--library", str(keys), "-o", str(tmp_path / "s.bvh"), "--skeleton", "walk"]) == 0
    assert (tmp_path / "s.bvh").exists()
    for argv, words in (
            (["reconstruct", "turn_left0", "-o", str(tmp_path / "x.bvh")],
             ["a controller file is needed", "--library"]),
            (["reconstruct", str(tmp_path / "t.controllers.json"), "turn_left0", "--library", "-o",
              str(tmp_path / "x.bvh")], ["not both"]),
            (["synthesize", "--library", str(keys), "-o", str(tmp_path / "x.bvh")], ["--library needs --skeleton"]),
            (["reconstruct", "--library", "turn_left0", "--library-file", str(keys), "-o", str(tmp_path / "x.bvh")],
             ["not valid JSON"])):
        capsys.readouterr()
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert all(w in err for w in words) and "Traceback" not in err, err
        assert not (tmp_path / "x.bvh").exists()


def test_a_family_fit_on_two_workers_or_resumed_gives_the_same_bytes(tmp_path):
    """The corpus fit of the library: 1 worker, the local pool of 2, and an interrupted fit resumed."""
    from snnctl.search import Execution

    motions = [load_bundled("walk"), load_bundled("turn_left0")]
    settings = SearchSettings.preset("refine", limit=6, tune=False)
    one = build_library(motions, settings, seed=2, out=tmp_path / "one.json")
    build_library(motions, settings, seed=2, execution=Execution(workers=2, progress=False), out=tmp_path / "two.json")
    assert not one.pending and (tmp_path / "one.json").read_bytes() == (tmp_path / "two.json").read_bytes()
    # a fit killed after some families: its file lists the rest as pending, and the same call finishes it
    data = library_to_data(one)
    kept = list(data["kinds"])[:3]
    data["pending"] = [k for k in data["kinds"] if k not in kept]
    data["kinds"] = {k: data["kinds"][k] for k in kept}
    (tmp_path / "resumed.json").write_text(json.dumps(data))
    with pytest.raises(ControllerFileError, match="not complete"):
        library_controllers(load_bundled("walk"), load_library(tmp_path / "resumed.json"))
    seen = []
    build_library(motions, settings, seed=2, out=tmp_path / "resumed.json", progress=lambda k, n: seen.append(k))
    assert sorted(seen) == sorted(data["pending"])  # only the missing families were fitted
    assert (tmp_path / "resumed.json").read_bytes() == (tmp_path / "one.json").read_bytes()
    # another seed does not resume a file of this one
    with pytest.raises(ControllerFileError, match="other settings, seed or clips"):
        build_library(motions, settings, seed=3, out=tmp_path / "one.json")


def test_the_library_command_exits_2_on_a_bad_scheduler(tmp_path, capsys):
    from snnctl.search.library import main

    assert main(["-o", str(tmp_path / "l.json"), "--scheduler", "tcp://127.0.0.1:1"]) == 2
    err = capsys.readouterr().err
    assert "snnctl library: error:" in err and "Traceback" not in err
    assert not (tmp_path / "l.json").exists()
