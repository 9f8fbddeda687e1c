"""The controller file's schema, field by field: a catalogue of damaged files (each field missing, of the wrong
type, NaN, out of range, and an extra key at every level), every older schema the reader accepts (loaded as the
model it was, and round-tripped), the checks of entries, sets and Controllers made in memory, and the lock."""

import copy
import dataclasses
import json
import math
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from snnctl import Controller
from snnctl.errors import ControllerFileError, ParameterError, SnnctlError
from snnctl.lang import format_word, genome_to_word
from snnctl.search import SEARCH_PRESETS
from snnctl.search.controllers import (
    DOF_FIELDS,
    FILE_FIELDS,
    IMPLIED,
    SCHEMA,
    SEARCH_FIELDS,
    ControllerEntry,
    ControllerSet,
    controllers_from_data,
    controllers_to_data,
    load_controllers,
    merge_controllers,
    save_controllers,
)
from snnctl.sim import DEFAULT_PARAMS, Params

KNEE, HIP = "RightKnee.z", "LeftHip.z"
TWO_PATHS = ("net theta_d -> theta { bus + { ff eN => syn fac ff eN => syn adapt fb dN => syn MN[7] } "
             "bus - { ff eN => syn MN[3] } }")
SRC = "c.json"


def _set(**changes):
    knee = ControllerEntry(KNEE, format_word(genome_to_word([1, 0, 1, 1, 0, 15, 15]), layout="line"),
                           (1, 0, 1, 1, 0, 15, 15), 0.043, (0.0, 0.4, 0.9), (0.1, 0.6, 0.2), seed=3, n_evaluated=181,
                           gain=1.19, speed=0.84, scale=2.09, drive="ease", lead=0.03, ease=(0.42, 1.37, 0.3, 0.9))
    hip = ControllerEntry(HIP, TWO_PATHS, None, None, (0.0, 1.0), (0.0, -0.3), seed=3, n_evaluated=12, gain=0.5,
                          speed=2.0, scale=0.7, drive="pchip", lead=0.02)
    search = SEARCH_PRESETS["refine"].replace(ease="directional").to_dict()
    kw = dict(entries={KNEE: knee, HIP: hip}, motion="walk", duration=1.27, dt=0.001,
              params=DEFAULT_PARAMS.replace(k_in=5.5).to_dict(), backend="reference", search=search,
              skipped={"Hips.Xposition": "never moves"}, snnctl_version="0.1.0")
    return ControllerSet(**{**kw, **changes})


BASE = controllers_to_data(_set())


def at(*path):
    def get(data):
        for k in path:
            data = data[k]
        return data
    return get


def put(path, value):
    def f(data):
        at(*path[:-1])(data)[path[-1]] = value
    return f


def drop(path):
    def f(data):
        del at(*path[:-1])(data)[path[-1]]
    return f


NAN = float("nan")
K = ("dofs", KNEE)
T = (*K, "triggers")


def _range_cases():
    out = []
    for f in dataclasses.fields(Params):
        m, name = f.metadata, f.name
        bad = m["hi"] + 1 if math.isfinite(m["hi"]) else m["lo"] - 1
        out += [
            (f"params-{name}-missing", drop(("params", name)),
             ["params: missing field", repr(name), "refit: snnctl fit walk -o NEW.json"]),
            (f"params-{name}-nan", put(("params", name), NAN), ["params", f"Params.{name} = nan", "out of range"]),
            (f"params-{name}-text", put(("params", name), "x"), ["params", f"Params.{name} = 'x' is not a number"]),
            (f"params-{name}-out-of-range", put(("params", name), bad),
             ["params", f"Params.{name} = {float(bad)!r} is out of range", "allowed"]),
        ]
    return out


def _dof_missing_cases():
    return [(f"dof-{key}-missing", drop((*K, key)),
             [f"dofs['{KNEE}']: missing field {key!r}", f"schema {SCHEMA} entries hold",
              f"refit this DOF: snnctl fit walk --dofs {KNEE} -o NEW.json"]) for key in DOF_FIELDS[SCHEMA]]


def _file_missing_cases():
    return [(f"file-{key}-missing", drop((key,)), [f"{SRC}: missing field {key!r}"])
            for key in FILE_FIELDS if key not in ("format", "schema")]


# (id, mutation of the decoded file, key words of the message)
CASES = _file_missing_cases() + _dof_missing_cases() + _range_cases() + [
    # --- the file
    ("file-extra-key", put(("comment",), "x"), ["unknown field 'comment'", "allowed: format, schema"]),
    ("motion-number", put(("motion",), 1), ["motion is 1", "a string"]),
    ("duration-text", put(("duration",), "long"), ["duration is 'long'", "positive finite number"]),
    ("duration-nan", put(("duration",), NAN), ["duration is nan"]),
    ("duration-zero", put(("duration",), 0), ["duration is 0"]),
    ("duration-negative", put(("duration",), -1.27), ["duration is -1.27"]),
    ("dt-null", put(("dt",), None), ["dt is None"]),
    ("dt-nan", put(("dt",), NAN), ["dt is nan"]),
    ("dt-zero", put(("dt",), 0.0), ["dt is 0.0"]),
    ("dt-not-the-models", put(("dt",), 0.002), ["dt 0.002 differs from the model's params.dt 0.001"]),
    ("backend-number", put(("backend",), 7), ["backend is 7", "a string"]),
    ("version-list", put(("snnctl_version",), [0, 1]), ["snnctl_version is [0, 1]"]),
    ("search-list", put(("search",), [1]), ["search is [1]", "an object"]),
    ("params-list", put(("params",), [1]), ["params is [1]", "an object"]),
    ("params-extra-key", put(("params", "bogus"), 1), ["params: unknown field 'bogus'", "allowed: dt, du_eN"]),
    ("dofs-list", put(("dofs",), [1]), ["dofs is [1]", "an object"]),
    ("skipped-list", put(("skipped",), ["Neck.x"]), ["skipped is ['Neck.x']", "an object"]),
    ("skipped-reason-number", put(("skipped", "Neck.x"), 3), ["skipped['Neck.x'] is 3", "a string"]),
    # --- the search record
    ("search-extra-key", put(("search", "bogus"), 1), ["search: unknown field 'bogus'", "allowed: search, eps"]),
    ("search-name", put(("search", "search"), "astar"), ["search.search is 'astar'", "one of refine, paper"]),
    ("search-eps-text", put(("search", "eps"), "small"), ["search.eps is 'small'", "from 0 to 1"]),
    ("search-eps-nan", put(("search", "eps"), NAN), ["search.eps is nan"]),
    ("search-eps-large", put(("search", "eps"), 2.0), ["search.eps is 2.0"]),
    ("search-limit-float", put(("search", "limit"), 2.5), ["search.limit is 2.5", "1 to 1568"]),
    ("search-limit-zero", put(("search", "limit"), 0), ["search.limit is 0"]),
    ("search-neighbourhood", put(("search", "neighbourhood"), 1), ["search.neighbourhood is 1"]),
    ("search-units", put(("search", "units"), "rad"), ["search.units is 'rad'", "absolute, range"]),
    ("search-tune", put(("search", "tune"), "yes"), ["search.tune is 'yes'", "true or false"]),
    ("search-drive", put(("search", "drive"), "cubic"), ["search.drive is 'cubic'", "staircase"]),
    ("search-lead", put(("search", "lead"), -1.0), ["search.lead", "0 to 0.5"]),
    ("search-screen", put(("search", "screen"), 1), ["search.screen is 1", "true, false or null"]),
    ("search-ease", put(("search", "ease"), [0.5]), ["search.ease", "two numbers"]),
    ("search-error", put(("search", "error"), 3), ["search.error is 3"]),
    ("search-tool", put(("search", "tool"), None), ["search.tool is None"]),
    # --- an entry
    ("dof-not-object", put(K, 3), [f"dofs['{KNEE}'] is 3", "an object"]),
    ("dof-empty-name", lambda d: d["dofs"].update({"": d["dofs"][KNEE]}), ["a DOF name is empty"]),
    ("dof-extra-key", put((*K, "note"), "x"), [f"dofs['{KNEE}']: unknown field 'note'", "allowed: genome, word",
                                               f"(schema {SCHEMA})"]),
    ("word-number", put((*K, "word"), 12), ["word is 12", "a string"]),
    ("word-syntax", put((*K, "word"), "net theta_d"), [f"dofs['{KNEE}'].word"]),
    ("genome-text", put((*K, "genome"), "1,0,1"), ["genome is '1,0,1'", "list of 7 whole numbers"]),
    ("genome-floats", put((*K, "genome"), [1.0, 0, 1, 1, 0, 15, 15]), ["genome is [1.0, 0"]),
    ("genome-nan", put((*K, "genome"), [NAN, 0, 1, 1, 0, 15, 15]), ["genome is [nan"]),
    ("genome-pool", put((*K, "genome"), [1, 0, 1, 1, 0, 15, 16]), ["genome: gene 7 (n-) is 16",
                                                                   "allowed pool sizes"]),
    ("genome-mismatch", put((*K, "genome"), [0, 0, 0, 0, 0, 1, 1]), ["does not match its word"]),
    ("error-text", put((*K, "error"), "low"), ["error is 'low'", "null or a finite number >= 0"]),
    ("error-nan", put((*K, "error"), NAN), ["error is nan"]),
    ("error-negative", put((*K, "error"), -0.5), ["error is -0.5"]),
    ("seed-text", put((*K, "seed"), "zero"), ["seed is 'zero'", "whole number >= 0"]),
    ("seed-float", put((*K, "seed"), 1.5), ["seed is 1.5"]),
    ("seed-bool", put((*K, "seed"), True), ["seed is True"]),
    ("seed-negative", put((*K, "seed"), -1), ["seed is -1"]),
    ("seed-huge", put((*K, "seed"), 2**63), ["seed is 9223372036854775808", "below 2**63"]),
    ("n-evaluated-negative", put((*K, "n_evaluated"), -3), ["n_evaluated is -3"]),
    ("n-evaluated-nan", put((*K, "n_evaluated"), NAN), ["n_evaluated is nan"]),
    *[(f"{g}-{what}", put((*K, g), v), [f"{g} is {v!r}", "positive finite number"])
      for g in ("gain", "speed", "scale") for what, v in (("text", "1"), ("nan", NAN), ("zero", 0.0),
                                                          ("negative", -1.0), ("infinite", math.inf))],
    ("drive-unknown", put((*K, "drive"), "cubic"), [f"dofs['{KNEE}']: drive 'cubic' is unknown", "pchip"]),
    ("drive-number", put((*K, "drive"), 3), ["drive 3 is unknown"]),
    ("lead-nan", put((*K, "lead"), NAN), ["lead nan is out of range", "0 to 0.5"]),
    ("lead-large", put((*K, "lead"), 0.6), ["lead 0.6 is out of range"]),
    ("lead-text", put((*K, "lead"), "30 ms"), ["lead '30 ms'"]),
    ("ease-nan", put((*K, "ease"), [NAN, 1.0]), ["ease", "each from 0 to 3"]),
    ("ease-out-of-range", put((*K, "ease"), [0.5, 4.0]), ["ease", "0 to 3"]),
    ("ease-three", put((*K, "ease"), [0.5, 1.0, 1.0]), ["ease", "two numbers"]),
    ("ease-on-pchip", put(("dofs", HIP, "ease"), [1.0, 1.0]), [f"dofs['{HIP}'].ease", "'ease' drive only"]),
    ("ease-null-on-ease", put((*K, "ease"), None), ["ease", "two numbers"]),
    # --- triggers
    ("triggers-list", put(T, [1, 2]), ["triggers is [1, 2]", "an object"]),
    ("triggers-extra-key", put((*T, "note"), 1), ["triggers: unknown field 'note'", "allowed: times, values"]),
    ("triggers-times-missing", drop((*T, "times")), ["triggers: missing field 'times'"]),
    ("triggers-values-missing", drop((*T, "values")), ["triggers: missing field 'values'"]),
    ("triggers-times-text", put((*T, "times"), "0,1"), ["triggers: times and values must be lists"]),
    ("triggers-times-nan", put((*T, "times"), [0.0, NAN, 0.9]), ["triggers: times and values"]),
    ("triggers-values-inf", put((*T, "values"), [0.0, math.inf, 0.9]), ["triggers: times and values"]),
    ("triggers-short", put(T, {"times": [0.0], "values": [0.1]}), ["at least 2"]),
    ("triggers-unequal", put((*T, "values"), [0.1, 0.2]), ["of the same length"]),
    ("triggers-decreasing", put((*T, "times"), [0.0, 0.9, 0.4]), ["triggers.times must be strictly increasing"]),
    # --- the schema
    ("schema-newer", put(("schema",), SCHEMA + 1), ["newer than this snnctl", "upgrade"]),
    ("schema-zero", put(("schema",), 0), ["schema 0 is not a valid schema number"]),
    ("schema-text", put(("schema",), "5"), ["field 'schema' is '5'"]),
    ("format-other", put(("format",), "bvh"), ["not a snnctl controller file"]),
]
IDS = [c[0] for c in CASES]


@pytest.mark.parametrize("id", IDS)
def test_a_damaged_file_is_refused_naming_the_field(id):
    _, mutate, words = CASES[IDS.index(id)]
    data = copy.deepcopy(BASE)
    mutate(data)
    data = json.loads(json.dumps(data))  # what a file holds (NaN and infinity as JSON reads them)
    with pytest.raises(ControllerFileError) as exc:
        controllers_from_data(data, source=SRC)
    msg = str(exc.value)
    assert msg.startswith(f"{SRC}: "), msg
    for w in words:
        assert w in msg, f"{w!r} not in {msg!r}"


def test_the_catalogue_covers_every_field():
    assert len(set(IDS)) == len(IDS)
    assert {f"file-{k}-missing" for k in FILE_FIELDS} - set(IDS) == {"file-format-missing", "file-schema-missing"}
    assert all(f"dof-{k}-missing" in IDS for k in DOF_FIELDS[SCHEMA])
    for k in [*DOF_FIELDS[SCHEMA], *FILE_FIELDS, *SEARCH_FIELDS]:
        assert any(i.startswith((k.replace("_", "-"), f"search-{k}", f"dof-{k}", f"file-{k}")) for i in IDS), k


def test_the_base_file_loads_to_its_controllers(tmp_path):
    assert controllers_from_data(copy.deepcopy(BASE)) == _set()
    save_controllers(tmp_path / "c.json", _set())
    assert load_controllers(tmp_path / "c.json") == _set()


def test_every_search_setting_a_fit_records_is_known():
    for preset in SEARCH_PRESETS.values():
        assert set(preset.to_dict()) | {"search", "ease", "error", "tool"} <= set(SEARCH_FIELDS)


# ---------------------------------------------------------------------------------------------- older schemas

def _schema(n):
    """BASE as a file of schema ``n``: the fields that schema defines, with values it can hold."""
    data = copy.deepcopy(BASE)
    data["schema"] = n
    for d in data["dofs"].values():
        if n < 4:
            d["drive"] = "pchip" if d["drive"] == "ease" else d["drive"]
        if n == 4 and d["ease"] is not None:
            d["ease"] = d["ease"][:2]
        for key in list(d):
            if key not in DOF_FIELDS[n]:
                del d[key]
    if n < 3:
        data["search"] = {"eps": 0.08, "limit": 270, "neighbourhood": "paper"}
    return data


@pytest.mark.parametrize("n", range(1, SCHEMA + 1))
def test_an_older_schema_loads_as_the_model_it_was_and_round_trips(n, tmp_path):
    data = _schema(n)
    cs = controllers_from_data(copy.deepcopy(data), source=SRC)
    for dof, e in cs.entries.items():
        d = data["dofs"][dof]
        for key, (since, implied) in IMPLIED.items():
            have = getattr(e, key)
            want = implied if n < since else (tuple(d[key]) if isinstance(d[key], list) else d[key])
            assert have == want, (dof, key)
        assert (e.trigger_times, e.seed, e.n_evaluated) == (tuple(d["triggers"]["times"]), d["seed"],
                                                            d["n_evaluated"])
    assert cs.model_params() == DEFAULT_PARAMS.replace(k_in=5.5)
    p = tmp_path / "c.json"
    save_controllers(p, cs)
    saved = json.loads(p.read_text())
    assert saved["schema"] == SCHEMA
    assert load_controllers(p) == cs
    save_controllers(tmp_path / "again.json", load_controllers(p))
    assert (tmp_path / "again.json").read_bytes() == p.read_bytes()


@pytest.mark.parametrize("n", range(1, SCHEMA + 1))
def test_a_schema_refuses_a_field_of_a_later_one_and_a_missing_one(n):
    for later in (k for k in DOF_FIELDS[SCHEMA] if k not in DOF_FIELDS[n]):
        data = _schema(n)
        data["dofs"][HIP][later] = BASE["dofs"][HIP][later]
        with pytest.raises(ControllerFileError, match=rf"unknown field '{later}' \(it belongs to schema \d and "
                                                      rf"later\).*\(schema {n}\)"):
            controllers_from_data(data, source=SRC)
    data = _schema(n)
    del data["dofs"][HIP]["seed"]
    with pytest.raises(ControllerFileError, match=rf"missing field 'seed' \(schema {n} entries hold"):
        controllers_from_data(data, source=SRC)
    data = _schema(n)
    del data["params"]["k_in"]
    with pytest.raises(ControllerFileError, match="params: missing field 'k_in'"):
        controllers_from_data(data, source=SRC)


def test_a_schema_3_file_cannot_hold_the_eased_drive():
    data = _schema(3)
    data["dofs"][KNEE]["drive"] = "ease"
    with pytest.raises(ControllerFileError, match="drive 'ease' needs schema 4"):
        controllers_from_data(data, source=SRC)


# ---------------------------------------------------------------------------------------------- made in memory

def _entry(**changes):
    kw = dict(dof="Knee.z", word=TWO_PATHS, genome=None, error=0.1, trigger_times=(0.0, 1.0),
              trigger_values=(0.0, 0.5))
    return ControllerEntry(**{**kw, **changes})


@pytest.mark.parametrize("changes, words", [
    (dict(dof=""), ["dof is ''", "non-empty string"]),
    (dict(word=3), ["controller 'Knee.z': word is 3"]),
    (dict(genome=[1, 2]), ["controller 'Knee.z': genome: a genome has 7 numbers"]),
    (dict(error=NAN), ["error is nan"]),
    (dict(error=-1.0), ["error is -1.0"]),
    (dict(trigger_times=(1.0, 0.0)), ["triggers.times must be strictly increasing"]),
    (dict(trigger_values=(0.0, NAN)), ["triggers: times and values must be lists"]),
    (dict(trigger_times=(0.0,), trigger_values=(0.0,)), ["at least 2"]),
    (dict(seed=1.5), ["seed is 1.5", "whole number >= 0"]),
    (dict(seed=-1), ["seed is -1"]),
    (dict(n_evaluated=-1), ["n_evaluated is -1"]),
    (dict(gain="2"), ["gain is '2'", "positive finite"]),
    (dict(speed=NAN), ["speed is nan"]),
    (dict(scale=0.0), ["scale is 0.0"]),
    (dict(drive="cubic"), ["drive 'cubic' is unknown"]),
    (dict(lead=1.0), ["lead 1.0 is out of range"]),
    (dict(drive="ease"), ["ease None is not allowed"]),
    (dict(drive="pchip", ease=(1.0, 1.0)), ["'ease' drive only"]),
])
def test_an_entry_checks_every_field_where_it_is_made(changes, words):
    with pytest.raises(ParameterError) as exc:
        _entry(**changes)
    assert all(w in str(exc.value) for w in words), str(exc.value)


def test_an_entry_normalises_what_it_keeps():
    e = _entry(genome=None, trigger_times=np.array([0.0, 1.0]), trigger_values=[0, 1], seed=np.int64(2),
               gain=np.float64(2.0), error=np.float64(0.25))
    assert e.trigger_times == (0.0, 1.0) and e.trigger_values == (0.0, 1.0)
    assert type(e.seed) is int and type(e.gain) is float and type(e.error) is float


@pytest.mark.parametrize("changes, words", [
    (dict(params={k: v for k, v in DEFAULT_PARAMS.to_dict().items() if k != "k_in"}),
     ["ControllerSet.params: missing field 'k_in'"]),
    (dict(params={**DEFAULT_PARAMS.to_dict(), "bogus": 1.0}), ["ControllerSet.params: unknown field 'bogus'"]),
    (dict(params=DEFAULT_PARAMS), ["ControllerSet.params is Params("]),
    (dict(dt=0.002), ["ControllerSet.dt 0.002 differs from the model's params.dt 0.001"]),
    (dict(duration=0.0), ["ControllerSet.duration is 0.0"]),
    (dict(entries={"Other.z": _entry()}), ["ControllerSet.entries", "ControllerEntry of that DOF"]),
    (dict(entries={"Knee.z": "w"}), ["ControllerSet.entries"]),
    (dict(search={"bogus": 1}), ["ControllerSet.search: unknown field 'bogus'"]),
    (dict(search={"limit": 0}), ["ControllerSet.search.limit is 0"]),
    (dict(skipped={"Neck.x": None}), ["ControllerSet.skipped['Neck.x'] is None"]),
    (dict(motion=None), ["ControllerSet.motion is None"]),
])
def test_a_set_checks_what_it_would_write(changes, words):
    kw = dict(entries={"Knee.z": _entry()}, motion="walk", duration=1.0)
    with pytest.raises(ParameterError) as exc:
        ControllerSet(**{**kw, **changes})
    assert all(w in str(exc.value) for w in words), str(exc.value)


@pytest.mark.parametrize("kwargs, words", [
    (dict(seed=1.5), ["seed is 1.5", "whole number >= 0"]),
    (dict(seed="3"), ["seed is '3'"]),
    (dict(gain="2"), ["gain is '2'"]),
    (dict(speed=0.0), ["speed is 0.0"]),
    (dict(scale=NAN), ["scale is nan"]),
    (dict(error=-1.0), ["error is -1.0"]),
    (dict(triggers=([0.0, 1.0], [0.0])), ["of the same length"]),
    (dict(triggers=([0.0, 1.0],)), ["triggers = ([0.0, 1.0],)", "(times, values)"]),
    (dict(params=DEFAULT_PARAMS.to_dict()), ["params is a dict", "Params.from_dict"]),
    (dict(dof=""), ["dof = ''"]),
    (dict(drive="ease"), ["ease None is not allowed"]),
])
def test_a_controller_checks_the_values_it_is_given(kwargs, words):
    with pytest.raises(ParameterError) as exc:
        Controller(TWO_PATHS, **kwargs)
    assert all(w in str(exc.value) for w in words), str(exc.value)
    with pytest.raises(ParameterError, match="word is a int"):
        Controller(3)


def test_a_controller_and_its_entry_agree():
    c = Controller(TWO_PATHS, seed=np.int64(4), gain=np.float64(1.5), triggers=(np.array([0.0, 1.0]), [0, 1]),
                   dof="Knee.z")
    e = c.to_entry()
    assert (c.seed, c.gain, c.triggers) == (4, 1.5, ((0.0, 1.0), (0.0, 1.0)))
    assert Controller.from_entry(e).to_entry() == e


# ---------------------------------------------------------------------------------------------- the lock

@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("SNNCTL_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache" / "locks"


def test_a_merge_leaves_nothing_but_its_output_beside_it(tmp_path, cache):
    out = tmp_path / "out" / "c.json"
    merge_controllers(out, _set())
    merge_controllers(out, _set())
    assert sorted(p.name for p in out.parent.iterdir()) == ["c.json"]
    locks = list(cache.iterdir())
    assert len(locks) == 1 and locks[0].suffix == ".lock" and locks[0].stat().st_size == 0
    assert load_controllers(out) == _set()


def test_every_spelling_of_one_output_takes_the_same_lock(tmp_path, cache, monkeypatch):
    from snnctl.search.controllers import _lock_file

    (tmp_path / "out").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "out")
    monkeypatch.chdir(tmp_path)
    one = _lock_file(tmp_path / "out" / "c.json")
    assert _lock_file("out/c.json") == one == _lock_file(tmp_path / "link" / ".." / "out" / "c.json") \
        == _lock_file(tmp_path / "link" / "c.json")
    assert _lock_file(tmp_path / "out" / "d.json") != one and one.parent == cache


def test_a_held_lock_makes_a_merge_wait_then_give_up(tmp_path, cache):
    from snnctl.search.controllers import _lock

    out = tmp_path / "c.json"
    held = _lock(out, 1.0)
    try:
        with pytest.raises(ControllerFileError, match="another snnctl process holds its lock for over 0.2 s"):
            merge_controllers(out, _set(), timeout=0.2)
        assert not out.exists()
    finally:
        held.release()
    merge_controllers(out, _set(), timeout=0.2)
    assert out.exists()


def test_no_writable_cache_or_home_does_not_break_a_merge(tmp_path, monkeypatch):
    import tempfile

    blocker = tmp_path / "a_file"
    blocker.write_text("")
    monkeypatch.setenv("SNNCTL_CACHE", str(blocker / "cache"))   # a folder inside a file: never creatable
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker / "xdg"))
    monkeypatch.setenv("HOME", str(blocker / "home"))
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    out = tmp_path / "out" / "c.json"
    merge_controllers(out, _set())
    assert sorted(p.name for p in out.parent.iterdir()) == ["c.json"]
    assert len(list((tmp_path / "tmp").rglob("*.lock"))) == 1
    # not even a temporary folder: the lock goes beside the output, the merge still works
    monkeypatch.setattr(tempfile, "tempdir", str(blocker / "tmp"))
    out2 = tmp_path / "out2" / "c.json"
    merge_controllers(out2, _set())
    assert load_controllers(out2) == _set() and (out2.parent / ".c.json.lock").exists()


_WORKER = textwrap.dedent("""
    import pathlib, sys, time
    from snnctl.search.controllers import ControllerEntry, ControllerSet, merge_controllers

    out, tag, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
    word = "net theta_d -> theta { bus + { ff eN => syn MN[5] } bus - { ff eN => syn MN[5] } }"
    go = pathlib.Path(out).with_name("go")
    pathlib.Path(out).with_name(f"ready{tag}").touch()
    while not go.exists():  # every worker imported: merge at the same time
        time.sleep(0.01)
    for i in range(n):
        e = ControllerEntry(f"{tag}{i}.z", word, (0, 0, 0, 0, 0, 5, 5), 0.1, (0.0, 1.0), (0.0, 0.5))
        merge_controllers(out, ControllerSet({e.dof: e}, motion="walk", duration=1.0))
""")


def test_parallel_merges_of_one_file_keep_every_dof(tmp_path, cache):
    out = tmp_path / "c.json"
    env = {**os.environ, "SNNCTL_CACHE": str(cache.parent)}
    procs = [subprocess.Popen([sys.executable, "-c", _WORKER, str(out), tag, "12"], env=env,
                              stderr=subprocess.PIPE) for tag in "AB"]
    deadline = time.monotonic() + 120
    while not all((tmp_path / f"ready{t}").exists() for t in "AB") and time.monotonic() < deadline:
        if any(p.poll() is not None for p in procs):
            break
        time.sleep(0.02)
    (tmp_path / "go").touch()
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err.decode()[-2000:]
    cs = load_controllers(out)
    assert sorted(cs.entries) == sorted(f"{t}{i}.z" for t in "AB" for i in range(12))
    assert sorted(q.name for q in tmp_path.iterdir()) == ["c.json", "cache", "go", "readyA", "readyB"]


def test_a_refused_file_is_a_snnctl_error_whatever_is_wrong(tmp_path):
    # every case of the catalogue through the file reader, as a user meets it
    for id, mutate, _ in CASES:
        data = copy.deepcopy(BASE)
        mutate(data)
        p = tmp_path / f"{id}.json"
        p.write_text(json.dumps(data))
        with pytest.raises(SnnctlError):
            load_controllers(p)
    assert Path(tmp_path / "seed-text.json").exists()
