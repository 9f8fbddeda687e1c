"""Every field of ControllerSpec, and of SearchSettings, travels through every place that carries a controller.

``CHANGED`` holds, per field, a value other than its default: a field added to the spec without an entry
here fails the first test, and once it has one, every round trip below checks that each place carries it (a
place that dropped it would give the default back).
"""

import copy
import dataclasses
import json

import numpy as np
import pytest
from fastapi.testclient import TestClient

from snnctl import Controller
from snnctl.errors import ControllerFileError, ParameterError
from snnctl.lang import format_word, genome_to_word, parse_word
from snnctl.search import SEARCH_PRESETS, ControllerEntry, ControllerSet, Execution, SearchSettings, fit_character
from snnctl.search.controllers import IMPLIED, controllers_from_data, controllers_to_data
from snnctl.spec import SPEC_FIELDS, ControllerSpec
from snnctl.studio._motion import load_default_motion

GENOME = (1, 0, 1, 1, 0, 15, 15)
WORD = format_word(genome_to_word(GENOME))
BASE = ControllerSpec(word=format_word(genome_to_word((0, 0, 0, 0, 0, 5, 5))), genome=(0, 0, 0, 0, 0, 5, 5),
                      drive="ease", lead=0.03, ease=(1.0, 1.0))
#: Per field, a value other than BASE's (a new field needs one here).
CHANGED = {"word": WORD, "genome": GENOME, "gain": 1.7, "speed": 0.6, "scale": 2.5, "seed": 12345,
           "drive": "pchip", "lead": 0.07, "ease": (0.4, 1.3, 0.2, 0.9)}


def _variant(name):
    """BASE with field ``name`` changed (and what the change needs to stay valid)."""
    if name in ("word", "genome"):
        return BASE.replace(word=WORD, genome=GENOME)
    if name == "drive":
        return BASE.replace(drive="pchip", ease=None)
    return BASE.replace(**{name: CHANGED[name]})


ALL = [*SPEC_FIELDS, "all"]


def _spec(name):
    if name == "all":
        return BASE.replace(**{k: v for k, v in CHANGED.items() if k != "drive"})
    return _variant(name)


def _same(a, b):
    """The same controller: every field equal, the word as a word (Controller and the studio lay it out their way)."""
    line = lambda s: s.replace(word=format_word(parse_word(s.word), layout="line"))  # noqa: E731
    return line(a) == line(b)


def test_every_field_has_a_changed_value_and_differs_from_the_base():
    assert set(CHANGED) == set(SPEC_FIELDS)
    for name in SPEC_FIELDS:
        assert getattr(_variant(name), name) != getattr(BASE, name), name


def _entry(spec, dof="RightKnee.z", duration=1.0):
    return ControllerEntry(dof, spec=spec, error=0.05, trigger_times=(0.0, 0.4, duration),
                           trigger_values=(0.1, 0.5, 0.2), n_evaluated=7)


@pytest.mark.parametrize("name", ALL)
def test_the_controller_file_carries_every_field(name):
    spec = _spec(name)
    cs = ControllerSet({"RightKnee.z": _entry(spec)}, motion="walk", duration=1.0)
    back = controllers_from_data(json.loads(json.dumps(controllers_to_data(cs))), source="c.json")
    assert back.entries["RightKnee.z"].spec == spec
    assert back.entries["RightKnee.z"] == cs.entries["RightKnee.z"]


@pytest.mark.parametrize("name", ALL)
def test_controller_carries_every_field(name):
    spec = _spec(name)
    ctl = Controller(spec, dof="RightKnee.z")
    assert _same(ctl.spec, spec) and all(getattr(ctl, k) == getattr(spec, k) for k in SPEC_FIELDS if k != "word")
    entry = _entry(spec)
    assert _same(Controller.from_entry(entry).to_entry().spec, spec)
    meta = ctl._meta()  # what the exports write about it
    assert all(k in meta for k in SPEC_FIELDS if getattr(spec, k) is not None)


@pytest.fixture(scope="module")
def walk():
    return load_default_motion()


def _studio(walk, tmp_path, controllers=None):
    from snnctl.studio import engine
    from snnctl.studio.app import create_app

    app = create_app(walk, controllers=controllers, engine=engine, controllers_path=tmp_path / "s.json",
                     warm_up=False)
    return TestClient(app, base_url="http://127.0.0.1:8765", headers={"X-Snnctl-Token": app.state.token})


@pytest.mark.parametrize("name", ALL)
def test_the_studio_wire_carries_every_field(name, walk, tmp_path):
    """A studio started from a file and one it is uploaded to (POST /api/session/load; a session keeps its drive,
    so only a file of its drive): the DOF it sends (GET /api/dofs/...) and the file it sends back."""
    spec = _spec(name)
    duration = float(walk.times[-1] - walk.times[0])
    entry = _entry(spec, duration=duration)
    cs = ControllerSet({entry.dof: entry}, motion=walk.name, duration=float(walk.duration),
                       search={"search": "refine"})
    path = tmp_path / "start.json"
    path.write_text(json.dumps(controllers_to_data(cs)))
    for started_from in (path, None):
        with _studio(walk, tmp_path, started_from) as c:
            if started_from is None:
                if spec.drive != SEARCH_PRESETS["refine"].drive:
                    continue
                r = c.post("/api/session/load", json=controllers_to_data(cs))
                assert r.status_code == 200, r.text
            detail = c.get(f"/api/dofs/{entry.dof}").json()
            assert _same(ControllerSpec(**{k: detail[k] for k in SPEC_FIELDS}), spec)
            back = controllers_from_data(c.get("/api/session/controllers.json").json(), source="download")
        assert _same(back.entries[entry.dof].spec, spec)


def test_a_spec_is_checked_where_it_is_made():
    with pytest.raises(ParameterError, match="controller: gain is 0"):
        BASE.replace(gain=0)
    with pytest.raises(ParameterError, match="controller 'Knee.z': seed is -1"):
        ControllerEntry("Knee.z", WORD, None, None, (0.0, 1.0), (0.0, 1.0), seed=-1)
    with pytest.raises(ParameterError, match="unknown field 'bias'"):
        ControllerEntry("Knee.z", WORD, None, None, (0.0, 1.0), (0.0, 1.0), bias=2.0)
    with pytest.raises(ControllerFileError, match=r"c.json: dofs\['K'\]: missing field 'ease'"):
        ControllerSpec.from_dict({k: v for k, v in BASE.to_dict().items() if k != "ease"}, source="c.json: dofs['K']")


def test_an_older_file_loads_with_the_values_its_schema_implied():
    cs = ControllerSet({"RightKnee.z": _entry(_spec("all").replace(drive="staircase", lead=0.0, ease=None))},
                       motion="walk", duration=1.0)
    data = controllers_to_data(cs)
    data["schema"] = 1
    for key in IMPLIED:
        del data["dofs"]["RightKnee.z"][key]
    spec = controllers_from_data(data, source="old.json").entries["RightKnee.z"].spec
    assert {k: getattr(spec, k) for k in IMPLIED} == {k: v for k, (_, v) in IMPLIED.items()}
    assert (spec.word, spec.genome, spec.seed) == (WORD, GENOME, 12345)


# ---------------------------------------------------------------------------------------------- settings

#: Per field of SearchSettings, a value other than the refine preset's.
SETTINGS_CHANGED = {"eps": 0.02, "limit": 31, "neighbourhood": "single", "units": "absolute", "tune": False,
                    "drive": "pchip", "lead": 0.05, "screen": False, "search": "paper", "ease": "directional"}


def test_every_setting_round_trips_through_the_record():
    fields = [f.name for f in dataclasses.fields(SearchSettings)]
    assert set(SETTINGS_CHANGED) == set(fields)
    for name, value in SETTINGS_CHANGED.items():
        s = SEARCH_PRESETS["refine"].replace(**{name: value})
        assert getattr(s, name) != getattr(SEARCH_PRESETS["refine"], name), name
        assert SearchSettings.from_dict(json.loads(json.dumps(s.to_dict()))) == s, name


def test_the_file_stores_the_settings_and_resume_compares_them(walk, tmp_path):
    settings = SEARCH_PRESETS["refine"].replace(limit=4, tune=False)
    out = tmp_path / "c.json"
    cs = fit_character(walk, settings, dofs=["RightKnee.z"], out=out, execution=Execution(workers=1, progress=False))
    assert SearchSettings.from_dict(cs.search) == settings
    # an equal value resumes, whatever its history (a copy, a replace back and forth)
    same = copy.deepcopy(settings).replace(limit=9).replace(limit=4)
    again = fit_character(walk, same, dofs=["RightKnee.z"], out=out, execution=Execution(workers=1, progress=False))
    assert again.entries == cs.entries
    with pytest.raises(Exception, match="search: neighbourhood file 'refine', now 'single'"):
        fit_character(walk, settings.replace(neighbourhood="single"), dofs=["RightKnee.z"], out=out,
                      execution=Execution(workers=1, progress=False))
    assert np.isfinite(cs.entries["RightKnee.z"].error)
