"""The eased drive (snnctl.motion.drive, "ease"): exact tiny cases of the interpolant and its fit, then how the
ease travels: task, family, controller file (schema 4 and the schemas before it), transfer and export."""

import json

import numpy as np
import pytest

from snnctl.errors import ControllerFileError, ParameterError
from snnctl.lang import parse_word
from snnctl.motion import Triggers, drive_signal, load_bundled
from snnctl.motion.drive import EASE_LINEAR, EASE_RANGE, check_ease, ease_interpolant, fit_ease
from snnctl.search import (
    ControllerEntry,
    Execution,
    SearchSettings,
    fit_character,
    load_controllers,
    make_family_task,
    make_task,
    reconstruct,
    save_controllers,
    simulate_controller,
)
from snnctl.search.controllers import SCHEMA, controllers_from_data, controllers_to_data

TR = Triggers(np.array([0.0, 0.2, 0.5, 1.0]), np.array([0.0, 1.0, -0.5, 0.25]), np.array([0, 2, 5, 10]))
T = np.linspace(0.0, 1.0, 1001)


# ---------------------------------------------------------------- the interpolant, exactly
def test_linear_and_smoothstep_are_the_two_corners():
    np.testing.assert_allclose(ease_interpolant(TR, T, EASE_LINEAR), np.interp(T, TR.times, TR.values), atol=1e-12)
    k = np.clip(np.searchsorted(TR.times, T, side="right") - 1, 0, 2)
    tau = (T - TR.times[k]) / np.diff(TR.times)[k]
    smooth = TR.values[k] + np.diff(TR.values)[k] * (3 * tau ** 2 - 2 * tau ** 3)
    np.testing.assert_allclose(ease_interpolant(TR, T, (0.0, 0.0)), smooth, atol=1e-12)


@pytest.mark.parametrize("ease", [(0.0, 3.0), (2.5, 0.4), (1.0, 1.0)])
def test_the_tangents_are_the_speeds_at_the_keys_in_units_of_the_mean_speed(ease):
    h = 1e-7
    for k in range(len(TR.times) - 1):
        t0, t1 = TR.times[k], TR.times[k + 1]
        mean = (TR.values[k + 1] - TR.values[k]) / (t1 - t0)
        leave = (ease_interpolant(TR, [t0 + h], ease)[0] - TR.values[k]) / h
        arrive = (TR.values[k + 1] - ease_interpolant(TR, [t1 - h], ease)[0]) / h
        assert leave == pytest.approx(ease[0] * mean, rel=1e-5, abs=1e-5)
        assert arrive == pytest.approx(ease[1] * mean, rel=1e-5, abs=1e-5)


def test_it_passes_through_the_keys_holds_the_ends_and_every_segment_is_monotone():
    rng = np.random.default_rng(3)
    for ease in rng.uniform(*EASE_RANGE, size=(50, 2)):
        x = ease_interpolant(TR, T, tuple(ease))
        np.testing.assert_allclose(ease_interpolant(TR, TR.times, tuple(ease)), TR.values, atol=1e-12)
        for k in range(3):
            seg = x[(T >= TR.times[k]) & (T <= TR.times[k + 1])]
            d = np.diff(seg) * np.sign(TR.values[k + 1] - TR.values[k])
            assert d.min() >= -1e-12
    assert ease_interpolant(TR, [-1.0, 2.0], (0.5, 0.5)).tolist() == [TR.values[0], TR.values[-1]]
    # the drive reads it lead seconds ahead
    np.testing.assert_array_equal(drive_signal(TR, T, "ease", 0.05, (0.5, 2.0)),
                                  ease_interpolant(TR, T + 0.05, (0.5, 2.0)))


# ---------------------------------------------------------------- the fit, exactly
def test_the_fit_recovers_the_tangents_of_an_eased_track():
    for ease in [(0.0, 0.0), (0.3, 2.2), (3.0, 1.0), EASE_LINEAR]:
        m = fit_ease([(TR, T, ease_interpolant(TR, T, ease))])
        assert m == pytest.approx(ease, abs=1e-9)
        # a pair per direction finds the same pair twice
        m = fit_ease([(TR, T, ease_interpolant(TR, T, ease))], directional=True)
        assert m == pytest.approx((*ease, *ease), abs=1e-9)
    for ease in [(0.3, 2.2, 1.0, 0.0), (3.0, 1.0, 0.0, 0.5)]:  # TR rises, falls, rises: both pairs are seen
        assert fit_ease([(TR, T, ease_interpolant(TR, T, ease))], directional=True) == pytest.approx(ease, abs=1e-9)


def test_four_numbers_ease_the_rising_segments_with_the_first_pair_and_the_falling_with_the_second():
    four = ease_interpolant(TR, T, (0.3, 2.2, 1.0, 0.0))
    rising = ease_interpolant(TR, T, (0.3, 2.2))
    falling = ease_interpolant(TR, T, (1.0, 0.0))
    up = ((T >= 0.0) & (T <= 0.2)) | (T >= 0.5)  # TR: 0 -> 1 (rises), 1 -> -0.5 (falls), -0.5 -> 0.25 (rises)
    np.testing.assert_allclose(four[up], rising[up], atol=1e-12)
    np.testing.assert_allclose(four[~up], falling[~up], atol=1e-12)
    np.testing.assert_array_equal(ease_interpolant(TR, T, (0.3, 2.2, 0.3, 2.2)), rising)


def test_a_direction_without_segments_takes_the_other_directions_pair():
    up = Triggers(np.array([0.0, 0.4, 1.0]), np.array([0.0, 0.2, 1.0]), np.array([0, 4, 10]))
    m = fit_ease([(up, T, ease_interpolant(up, T, (0.4, 1.7)))], directional=True)
    assert m == pytest.approx((0.4, 1.7, 0.4, 1.7), abs=1e-9)


def test_the_fit_pools_tracks_and_stays_inside_the_monotone_bounds():
    tr2 = Triggers(np.array([0.0, 0.4, 1.0]), np.array([0.2, -0.3, 0.6]), np.array([0, 4, 10]))
    both = fit_ease([(TR, T, ease_interpolant(TR, T, (0.5, 1.5))), (tr2, T, ease_interpolant(tr2, T, (0.5, 1.5)))])
    assert both == pytest.approx((0.5, 1.5), abs=1e-9)
    # two tracks with different eases: the pooled one lies between them
    mixed = fit_ease([(TR, T, ease_interpolant(TR, T, (0.2, 0.2))), (TR, T, ease_interpolant(TR, T, (1.8, 1.8)))])
    assert all(0.2 < m < 1.8 for m in mixed)
    # a track that leaves every key backwards (an overshoot the bounds exclude) gets the nearest allowed ease
    k = np.clip(np.searchsorted(TR.times, T, side="right") - 1, 0, 2)
    tau = (T - TR.times[k]) / np.diff(TR.times)[k]
    back = TR.values[k] + np.diff(TR.values)[k] * (tau - 2.0 * tau * (1 - tau) ** 2)
    m = fit_ease([(TR, T, back)])
    assert m[0] == EASE_RANGE[0] and EASE_RANGE[0] <= m[1] <= EASE_RANGE[1]
    m = fit_ease([(TR, T, back)], directional=True)
    assert m[0] == m[2] == EASE_RANGE[0] and all(EASE_RANGE[0] <= x <= EASE_RANGE[1] for x in m)


def test_a_track_whose_keys_do_not_move_gets_the_linear_ease():
    flat = Triggers(np.array([0.0, 1.0]), np.array([0.3, 0.3]), np.array([0, 10]))
    assert fit_ease([(flat, T, np.full(T.shape, 0.3))]) == EASE_LINEAR
    assert fit_ease([]) == EASE_LINEAR
    assert fit_ease([(flat, T, np.full(T.shape, 0.3))], directional=True) == (*EASE_LINEAR, *EASE_LINEAR)


@pytest.mark.parametrize("drive, ease, words", [
    ("ease", None, ["ease None", "0 to 3"]),
    ("ease", (0.5,), ["two numbers"]),
    ("ease", (0.5, 1.0, 1.0), ["two numbers", "four (rising", "co-articulation gains"]),
    ("ease", (0.5, float("nan")), ["two numbers"]),
    ("ease", (0.5, 3.5), ["0 to 3"]),
    ("ease", (True, 1.0), ["two numbers"]),
    ("pchip", (1.0, 1.0), ["'ease' drive only", "pchip"]),
])
def test_bad_eases_are_refused(drive, ease, words):
    with pytest.raises(ParameterError) as exc:
        drive_signal(TR, [0.0], drive, 0.0, ease)
    assert all(w in str(exc.value) for w in words), str(exc.value)
    with pytest.raises(ParameterError):
        check_ease(drive, ease)


# ---------------------------------------------------------------- how the ease travels
@pytest.fixture(scope="module")
def walkers():
    return [load_bundled(n) for n in ("turn_left0", "turn_right0", "0walk_forward")]


def test_a_family_has_one_ease_fitted_on_all_its_members(walkers):
    fam = make_family_task(walkers[:2], "RightKnee.z")
    assert {m.ease for m in fam.members} == {fam.ease}
    assert fam.ease == fit_ease([(m.triggers, m.t, m.reference) for m in fam.members])
    for m in fam.members:
        np.testing.assert_array_equal(m.target, drive_signal(m.triggers, m.t, "ease", m.lead, fam.ease))
    own = [make_task(w, "RightKnee.z").ease for w in walkers[:2]]
    assert fam.ease not in own  # pooled, not any one member's


@pytest.fixture(scope="module")
def family_set(walkers):
    return fit_character(walkers[:2], SearchSettings.preset("refine", limit=20), dofs=["RightKnee.z", "LeftHip.z"],
                         execution=Execution(workers=1, progress=False))


def test_transfer_keeps_the_controllers_own_ease(family_set, walkers):
    target = walkers[2]
    _, rep = reconstruct(family_set, target)
    for dof, e in family_set.entries.items():
        assert e.drive == "ease" and e.ease is not None
        task = make_task(target, dof, scale=e.scale, lead=e.lead, ease=e.ease)
        theta = simulate_controller(parse_word(e.word), task.target, theta0=float(task.reference[0]), seed=e.seed,
                                    gain=e.gain, speed=e.speed, scale=e.scale)
        err = float(np.mean(np.abs(theta - task.reference)) / task.range)
        assert rep["dofs"][dof]["snn"] == pytest.approx(err, rel=1e-12)
        # refitting the ease to the new clip would be another reconstruction
        assert make_task(target, dof).ease != e.ease


def test_the_file_keeps_the_ease_and_older_schemas_keep_their_own_drive(family_set, tmp_path):
    save_controllers(tmp_path / "c.json", family_set)
    data = json.loads((tmp_path / "c.json").read_text())
    assert data["schema"] == SCHEMA
    for dof, e in family_set.entries.items():
        assert len(e.ease) == 6  # the default search's co-articulated ease
        assert data["dofs"][dof]["ease"] == list(e.ease)
    assert load_controllers(tmp_path / "c.json").entries == family_set.entries
    # a schema-3 file (before the eased drive) is the PCHIP-driven model it was fitted as
    old = controllers_to_data(family_set)
    old["schema"] = 3
    for d in old["dofs"].values():
        d["drive"] = "pchip"
        del d["ease"]
    cs = controllers_from_data(old)
    assert {(e.drive, e.ease) for e in cs.entries.values()} == {("pchip", None)}
    # a schema-3 file cannot hold the eased drive; a schema-4 one must say its ease
    bad = controllers_to_data(family_set)
    bad["schema"] = 3
    with pytest.raises(ControllerFileError, match="needs schema 4"):
        controllers_from_data(bad)
    bad = controllers_to_data(family_set)
    del bad["dofs"]["RightKnee.z"]["ease"]
    with pytest.raises(ControllerFileError, match=r"RightKnee.z.*missing field 'ease'"):
        controllers_from_data(bad)
    # a schema-4 file (one pair of tangents for every segment) is that model, not re-interpreted
    four = controllers_to_data(family_set)
    four["schema"] = 4
    for d in four["dofs"].values():
        d["ease"] = d["ease"][:2]
    cs = controllers_from_data(four)
    assert {e.ease for e in cs.entries.values()} == {tuple(e.ease[:2]) for e in family_set.entries.values()}
    four["dofs"]["RightKnee.z"]["ease"] = [0.5, 0.5, 0.5, 0.5]
    with pytest.raises(ControllerFileError, match=r"RightKnee.z'\].ease has 4 numbers.*schema 5"):
        controllers_from_data(four)
    # a schema-5 file holds two or four numbers; six (the co-articulation gains) need schema 6
    five = controllers_to_data(family_set)
    five["schema"] = 5
    for d in five["dofs"].values():
        d["ease"] = d["ease"][:4]
    assert {e.ease for e in controllers_from_data(five).entries.values()} == {
        tuple(e.ease[:4]) for e in family_set.entries.values()}
    five["dofs"]["RightKnee.z"]["ease"] = [1.0, 1.0, 1.0, 1.0, 0.2, 0.2]
    with pytest.raises(ControllerFileError, match=r"RightKnee.z'\].ease has 6 numbers.*schema 6"):
        controllers_from_data(five)
    six = controllers_to_data(family_set)
    six["dofs"]["RightKnee.z"]["ease"] = [1.0, 1.0, 1.0, 1.0, 0.2, 0.2]
    assert controllers_from_data(six).entries["RightKnee.z"].ease == (1.0, 1.0, 1.0, 1.0, 0.2, 0.2)
    six["dofs"]["RightKnee.z"]["ease"] = [1.0, 1.0, 1.0, 1.0, 0.2, 1.5]
    with pytest.raises(ControllerFileError, match=r"RightKnee.z.*ease.*gains from -1 to 1"):
        controllers_from_data(six)
    bad = controllers_to_data(family_set)
    bad["dofs"]["RightKnee.z"]["ease"] = [1.0, 9.0]
    with pytest.raises(ControllerFileError, match=r"RightKnee.z.*ease.*0 to 3"):
        controllers_from_data(bad)


def test_an_entry_checks_its_ease_where_it_is_made():
    with pytest.raises(ParameterError, match="ease"):
        ControllerEntry("Knee.z", "w", None, None, (0.0, 1.0), (0.0, 1.0), drive="ease")
    with pytest.raises(ParameterError, match="'ease' drive only"):
        ControllerEntry("Knee.z", "w", None, None, (0.0, 1.0), (0.0, 1.0), drive="pchip", ease=(1.0, 1.0))
    e = ControllerEntry("Knee.z", "w", None, None, (0.0, 1.0), (0.0, 1.0), drive="ease", ease=[0.5, 1])
    assert e.ease == (0.5, 1.0)


def test_exports_drive_the_script_with_the_ease(family_set):
    from snnctl.export import entry_target

    e = family_set.entries["RightKnee.z"]
    target, theta0 = entry_target(e, 0.001)
    tr = Triggers(np.array(e.trigger_times) - e.trigger_times[0], np.array(e.trigger_values), np.full(
        len(e.trigger_times), -1))
    np.testing.assert_array_equal(target, drive_signal(tr, np.arange(len(target)) * 0.001, "ease", e.lead, e.ease))


# ---------------------------------------------------------------- one ease for the whole character
def test_the_shared_ease_weighs_each_dof_by_its_range_not_its_radians():
    t = np.linspace(0.0, 1.0, 501)
    tr = Triggers(np.array([0.0, 0.5, 1.0]), np.array([0.0, 1.0, 0.0]), np.array([0, 250, 500]))
    small = make_task_from(tr, t, (0.0, 0.0), 0.01)  # smoothstep, 0.01 rad
    large = make_task_from(tr, t, (2.0, 2.0), 1.0)  # fast at the keys, 1 rad
    from snnctl.search.task import shared_ease

    m = shared_ease([small, large])
    assert m[0] == pytest.approx(m[1], abs=1e-9) and m[0] == pytest.approx(1.0, abs=1e-6)  # halfway, by ERR
    assert fit_ease([(small.triggers, small.t, small.reference), (large.triggers, large.t, large.reference)])[0] > 1.9


def make_task_from(tr, t, ease, amplitude):
    from snnctl.search import task_from_track

    scaled = Triggers(tr.times, tr.values * amplitude, tr.indices)
    return task_from_track("X.z", t, ease_interpolant(scaled, t, ease), triggers=scaled)


@pytest.fixture(scope="module")
def shared_set():
    walk = load_bundled("walk")
    return walk, fit_character(walk, SearchSettings.preset("refine", limit=20, ease="shared"),
                               dofs=["RightKnee.z", "RightHip.z", "LeftShoulder.z"], execution=Execution(workers=1,
                               progress=False))


def test_a_shared_ease_is_one_ease_for_every_dof_and_the_file_says_so(shared_set, tmp_path):
    from snnctl.search.task import shared_ease

    walk, cs = shared_set
    eases = {e.ease for e in cs.entries.values()}
    assert len(eases) == 1 and cs.search["ease"] == "shared"
    assert eases.pop() == shared_ease([make_task(walk, d) for d in cs.entries])
    save_controllers(tmp_path / "s.json", cs)
    assert load_controllers(tmp_path / "s.json").search["ease"] == "shared"


def test_an_extended_shared_fit_keeps_the_files_ease(shared_set, tmp_path):
    walk, cs = shared_set
    save_controllers(tmp_path / "s.json", cs)
    more = fit_character(walk, SearchSettings.preset("refine", limit=20, ease="shared"),
                         dofs=[*cs.entries, "LeftKnee.z"], out=tmp_path / "s.json", execution=Execution(workers=1,
                         progress=False))
    assert {e.ease for e in more.entries.values()} == {cs.entries["RightKnee.z"].ease}
    with pytest.raises(Exception, match="other settings"):  # an own-ease fit must not resume it
        fit_character(walk, SearchSettings.preset("refine", limit=20), dofs=["LeftHip.z"], out=tmp_path / "s.json",
                      execution=Execution(workers=1, progress=False))


def test_a_given_ease_drives_every_dof_with_it():
    walk = load_bundled("walk")
    cs = fit_character(walk, SearchSettings.preset("refine", limit=20, ease=(0, 0)), dofs=["RightKnee.z"],
                       execution=Execution(workers=1, progress=False))
    e = cs.entries["RightKnee.z"]
    assert e.ease == (0.0, 0.0) and cs.search["ease"] == [0.0, 0.0]
    task = make_task(walk, "RightKnee.z", lead=e.lead, ease=(0.0, 0.0))
    theta = simulate_controller(parse_word(e.word), task.target, theta0=float(task.reference[0]), seed=e.seed,
                                gain=e.gain, speed=e.speed, scale=e.scale)
    assert float(np.mean(np.abs(theta - task.reference)) / task.range) == pytest.approx(e.error, rel=1e-12)


@pytest.mark.parametrize("kwargs, words", [
    (dict(ease="sharde"), ["'sharde' is unknown", "own, directional, shared, coarticulated"]),
    (dict(ease=(0.5, 4.0)), ["0 to 3"]),
    (dict(ease="shared", drive="pchip"), ["'ease' drive only", "pchip"]),
])
def test_bad_ease_choices_are_refused_before_anything_is_fitted(kwargs, words, tmp_path):
    with pytest.raises(ParameterError) as exc:
        fit_character(load_bundled("walk"), SearchSettings.preset("refine", **kwargs), dofs=["RightKnee.z"],
                      out=tmp_path / "x.json", execution=Execution(workers=1, progress=False))
    assert all(w in str(exc.value) for w in words), str(exc.value)
    assert not (tmp_path / "x.json").exists()


def test_a_file_with_an_unknown_ease_choice_is_refused(shared_set):
    data = controllers_to_data(shared_set[1])
    data["search"]["ease"] = [0.5]
    with pytest.raises(ControllerFileError, match="search.ease"):
        controllers_from_data(data, source="s.json")


def test_cli_fit_takes_an_ease_choice(tmp_path, capsys):
    from snnctl.cli import main

    out = tmp_path / "w.json"
    assert main(["fit", "walk", "-o", str(out), "--dofs", "RightKnee.z,RightHip.z", "--workers", "1", "--limit",
                 "5", "--ease", "0.2, 1.5", "--no-progress"]) == 0
    data = json.loads(out.read_text())
    assert data["search"]["ease"] == [0.2, 1.5] and {tuple(e["ease"]) for e in data["dofs"].values()} == {(0.2, 1.5)}
    assert main(["fit", "walk", "-o", str(tmp_path / "w4.json"), "--dofs", "RightKnee.z", "--workers", "1", "--limit",
                 "5", "--ease", "0.2,1.5,0,1", "--no-progress"]) == 0
    assert json.loads((tmp_path / "w4.json").read_text())["dofs"]["RightKnee.z"]["ease"] == [0.2, 1.5, 0.0, 1.0]
    for bad, words in (("1", ["--ease", "own, directional, shared, coarticulated, or two, four or six numbers"]),
                       ("0,4", ["0 to 3"]), ("0,x", ["--ease", "not a number"])):
        capsys.readouterr()
        assert main(["fit", "walk", "-o", str(tmp_path / "x.json"), "--dofs", "RightKnee.z", "--ease", bad]) == 2
        err = capsys.readouterr().err
        assert all(w in err for w in words) and "Traceback" not in err, err
        assert not (tmp_path / "x.json").exists()


@pytest.mark.parametrize("policy, n", [("directional", 4), ("coarticulated", 6)])
def test_a_fitted_ease_policy_gives_each_dof_its_numbers_and_drives_another_motion_with_them(walkers, tmp_path,
                                                                                              policy, n):
    from snnctl.search import coarticulated_ease, directional_ease

    ease_of = {"directional": directional_ease, "coarticulated": coarticulated_ease}[policy]
    cs = fit_character(walkers[:2], SearchSettings.preset("refine", limit=20, ease=policy),
                       dofs=["RightKnee.z", "LeftHip.z"], execution=Execution(workers=1, progress=False))
    assert cs.search["ease"] == policy
    for dof, e in cs.entries.items():
        assert len(e.ease) == n and e.ease == ease_of(make_family_task(walkers[:2], dof))
    save_controllers(tmp_path / "c.json", cs)
    assert json.loads((tmp_path / "c.json").read_text())["schema"] == SCHEMA
    assert load_controllers(tmp_path / "c.json").entries == cs.entries
    _, rep = reconstruct(cs, walkers[2])
    assert set(rep["dofs"]) == set(cs.entries)
    for dof, e in cs.entries.items():  # the other motion is driven through its own keys with the file's numbers
        task = make_task(walkers[2], dof, scale=e.scale, lead=e.lead, ease=e.ease)
        theta = simulate_controller(parse_word(e.word), task.target, theta0=float(task.reference[0]), seed=e.seed,
                                    gain=e.gain, speed=e.speed, scale=e.scale)
        assert rep["dofs"][dof]["snn"] == pytest.approx(float(np.mean(np.abs(theta - task.reference)) / task.range),
                                                        rel=1e-12)


def test_cli_fit_takes_coarticulated_and_six_numbers(tmp_path):
    from snnctl.cli import main

    out = tmp_path / "c.json"
    assert main(["fit", "walk", "-o", str(out), "--dofs", "RightKnee.z", "--workers", "1", "--limit", "5",
                 "--ease", "1,1,0.5,0.5,0.25,-0.25", "--no-progress"]) == 0
    assert json.loads(out.read_text())["dofs"]["RightKnee.z"]["ease"] == [1.0, 1.0, 0.5, 0.5, 0.25, -0.25]
    assert main(["fit", "walk", "-o", str(tmp_path / "d.json"), "--dofs", "RightKnee.z", "--workers", "1",
                 "--limit", "5", "--ease", "coarticulated", "--no-progress"]) == 0
    assert len(json.loads((tmp_path / "d.json").read_text())["dofs"]["RightKnee.z"]["ease"]) == 6
