"""Corrupt controller files: every field of the wrong type or range, missing or unknown, is refused, by
``reconstruct`` and by a ``fit`` that would resume the file — which stays as it was."""

import copy
import json

import pytest
from bad_input_cases import Case, case_timeout, check, fitted_fixture, word_file_fixture  # noqa: F401 - fixtures

D = "RightKnee.z"


def _set(path, value):
    def mutate(data):
        *head, last = path
        obj = data
        for k in head:
            obj = obj[k]
        if value is DELETE:
            del obj[last]
        else:
            obj[last] = value
        return data
    return mutate


DELETE = object()
# (id, mutation of the decoded file, key words of the message)
MUTATIONS = [
    ("seed-text", _set(("dofs", D, "seed"), "zero"), ["seed", "'zero'", "whole number"]),
    ("seed-negative", _set(("dofs", D, "seed"), -1), ["seed", ">= 0"]),
    ("seed-float", _set(("dofs", D, "seed"), 1.5), ["seed"]),
    ("seed-bool", _set(("dofs", D, "seed"), True), ["seed"]),
    ("n-evaluated-text", _set(("dofs", D, "n_evaluated"), "many"), ["n_evaluated"]),
    ("n-evaluated-negative", _set(("dofs", D, "n_evaluated"), -3), ["n_evaluated"]),
    ("skipped-list", _set(("skipped",), ["Neck.x"]), ["skipped", "object"]),
    ("skipped-reason-number", _set(("skipped",), {"Neck.x": 3}), ["skipped", "string"]),
    ("search-list", _set(("search",), [0.08, 270]), ["search", "object"]),
    ("search-eps-text", _set(("search", "eps"), "small"), ["search.eps"]),
    ("search-limit-float", _set(("search", "limit"), 2.5), ["search.limit"]),
    ("search-neighbourhood-number", _set(("search", "neighbourhood"), 1), ["search.neighbourhood"]),
    ("backend-number", _set(("backend",), 7), ["backend", "string"]),
    ("version-list", _set(("snnctl_version",), [0, 1]), ["snnctl_version"]),
    ("motion-number", _set(("motion",), 1), ["motion"]),
    ("motion-missing", _set(("motion",), DELETE), ["missing field 'motion'"]),
    ("duration-text", _set(("duration",), "long"), ["duration"]),
    ("duration-negative", _set(("duration",), -1.0), ["duration"]),
    ("duration-zero", _set(("duration",), 0), ["duration"]),
    ("dt-zero", _set(("dt",), 0.0), ["dt"]),
    ("dt-null", _set(("dt",), None), ["dt"]),
    ("params-list", _set(("params",), [1, 2]), ["params"]),
    ("params-unknown-field", _set(("params", "bogus"), 1), ["params"]),
    ("params-text-value", _set(("params", "dt"), "fast"), ["params"]),
    ("dofs-list", _set(("dofs",), [1, 2]), ["dofs"]),
    ("dofs-missing", _set(("dofs",), DELETE), ["missing field 'dofs'"]),
    ("dof-entry-number", _set(("dofs", D), 3), [D, "object"]),
    ("dof-entry-list", _set(("dofs", D), []), [D]),
    ("word-missing", _set(("dofs", D, "word"), DELETE), ["missing field 'word'"]),
    ("word-number", _set(("dofs", D, "word"), 12), ["word"]),
    ("word-syntax", _set(("dofs", D, "word"), "net theta_d"), [D, "word"]),
    ("word-huge", _set(("dofs", D, "word"), "net " * 30_000), ["over the limit"]),
    ("word-pool-5000-digits", _set(("dofs", D, "word"), "net theta_d -> theta { bus + { ff eN => syn MN["
                                   + "9" * 5000 + "] } bus - { ff eN => syn MN[1] } }"), ["too large"]),
    ("genome-text", _set(("dofs", D, "genome"), "1,0,1"), ["genome"]),
    ("genome-short", _set(("dofs", D, "genome"), [1, 0, 1]), ["genome"]),
    ("genome-mismatch", _set(("dofs", D, "genome"), [0, 0, 0, 0, 0, 1, 1]), ["does not match"]),
    ("genome-floats", _set(("dofs", D, "genome"), [1.5, 0, 1, 1, 0, 15, 15]), ["genome"]),
    ("error-text", _set(("dofs", D, "error"), "low"), ["error"]),
    ("error-negative", _set(("dofs", D, "error"), -0.5), ["error"]),
    ("triggers-missing", _set(("dofs", D, "triggers"), DELETE), ["missing field 'triggers'"]),
    ("triggers-list", _set(("dofs", D, "triggers"), [1, 2]), ["triggers"]),
    ("trigger-times-text", _set(("dofs", D, "triggers", "times"), "0,1"), ["times"]),
    ("trigger-times-short", _set(("dofs", D, "triggers", "times"), [0.0]), ["triggers"]),
    ("trigger-times-nan", _set(("dofs", D, "triggers", "times"), [0.0, float("nan")]), ["triggers"]),
    ("trigger-times-decreasing", _set(("dofs", D, "triggers", "times"), [1.0, 0.0]), ["triggers"]),
    ("trigger-values-strings", _set(("dofs", D, "triggers", "values"), ["a", "b"]), ["triggers"]),
    ("drive-unknown", _set(("dofs", D, "drive"), "cubic"), [D, "drive", "pchip"]),
    ("drive-missing", _set(("dofs", D, "drive"), DELETE), [D, "missing field 'drive'"]),
    ("lead-negative", _set(("dofs", D, "lead"), -0.1), [D, "lead", "0 to 0.5"]),
    ("lead-text", _set(("dofs", D, "lead"), "30 ms"), [D, "lead"]),
    ("ease-missing", _set(("dofs", D, "ease"), DELETE), [D, "missing field 'ease'"]),
    ("ease-out-of-range", _set(("dofs", D, "ease"), [0.5, 4.0]), [D, "ease", "0 to 3"]),
    ("ease-text", _set(("dofs", D, "ease"), "gentle"), [D, "ease", "two numbers"]),
    ("ease-one-number", _set(("dofs", D, "ease"), [0.5]), [D, "ease", "two numbers"]),
    ("ease-null", _set(("dofs", D, "ease"), None), [D, "ease", "two numbers"]),
    ("ease-on-pchip", _set(("dofs", D, "drive"), "pchip"), [D, "ease", "'ease' drive only"]),
    ("schema-newer", _set(("schema",), 99), ["newer", "upgrade"]),
    ("schema-zero", _set(("schema",), 0), ["schema"]),
    ("schema-text", _set(("schema",), "1"), ["schema"]),
    ("format-other", _set(("format",), "bvh"), ["not a snnctl controller file"]),
    # every field is required and none unknown: a missing model parameter is never today's default
    ("params-missing-k_in", _set(("params", "k_in"), DELETE), ["params: missing field 'k_in'", "refit"]),
    ("params-nan", _set(("params", "k_in"), float("nan")), ["params", "k_in", "nan"]),
    ("params-out-of-range", _set(("params", "d_fac"), 1.5), ["params", "d_fac", "<= 1"]),
    ("file-unknown-field", _set(("comment",), "x"), ["unknown field 'comment'", "allowed: format"]),
    ("backend-missing", _set(("backend",), DELETE), ["missing field 'backend'"]),
    ("skipped-missing", _set(("skipped",), DELETE), ["missing field 'skipped'"]),
    ("search-unknown-field", _set(("search", "bogus"), 1), ["search: unknown field 'bogus'", "allowed"]),
    ("dof-unknown-field", _set(("dofs", D, "note"), "x"), [D, "unknown field 'note'", "allowed: genome"]),
    ("seed-missing", _set(("dofs", D, "seed"), DELETE), [D, "missing field 'seed'", "refit this DOF"]),
    ("gain-missing", _set(("dofs", D, "gain"), DELETE), [D, "missing field 'gain'", f"--dofs {D}"]),
    ("gain-nan", _set(("dofs", D, "gain"), float("nan")), [D, "gain is nan", "positive finite"]),
    ("speed-text", _set(("dofs", D, "speed"), "fast"), [D, "speed is 'fast'"]),
    ("scale-zero", _set(("dofs", D, "scale"), 0.0), [D, "scale is 0.0"]),
    ("error-nan", _set(("dofs", D, "error"), float("nan")), [D, "error is nan"]),
    ("triggers-unknown-field", _set(("dofs", D, "triggers", "note"), 1), ["triggers: unknown field 'note'"]),
    ("n-evaluated-missing", _set(("dofs", D, "n_evaluated"), DELETE), [D, "missing field 'n_evaluated'"]),
]
RAW = [
    ("not-json", "{ this is not json", ["corrupt JSON"]),
    ("empty", "", ["corrupt JSON"]),
    ("binary", b"\xff\xfe\x00\x01", ["not a text file"]),
    ("json-list", "[1, 2, 3]", ["not a snnctl controller file"]),
    ("json-number", "3", ["not a snnctl controller file"]),
    ("json-huge-int", '{"format": "snnctl-controllers", "schema": ' + "9" * 5000 + "}", ["JSON"]),
    ("truncated", None, ["corrupt JSON"]),
    ("deep-nesting", "[" * 100_000, ["JSON"]),
]


def _files(fitted):
    base = json.loads(fitted.read_text())
    for id, mutate, words in MUTATIONS:
        yield id, json.dumps(mutate(copy.deepcopy(base))), words
    for id, text, words in RAW:
        yield id, fitted.read_text()[:200] if text is None else text, words


@pytest.fixture(scope="module")
def bad_files(fitted):
    return {id: (text, words) for id, text, words in _files(fitted)}


IDS = [m[0] for m in MUTATIONS] + [r[0] for r in RAW]


@pytest.mark.parametrize("id", IDS)
def test_reconstruct_refuses(id, bad_files, tmp_path, capsys):
    text, words = bad_files[id]
    check(Case(id, ("reconstruct", "{tmp}/c.json", "walk", "-o", "{tmp}/r.bvh"), tuple(words),
               files={"c.json": text}), tmp_path, capsys)


@pytest.mark.parametrize("id", ["seed-text", "skipped-list", "search-list", "not-json", "schema-newer",
                                "params-text-value", "word-syntax", "dofs-list", "params-missing-k_in",
                                "dof-unknown-field"])
def test_fit_does_not_resume_or_overwrite(id, bad_files, tmp_path, capsys):
    text, words = bad_files[id]
    check(Case(id, ("fit", "walk", "--no-progress", "--workers", "1", "-o", "{tmp}/c.json"), tuple(words),
               files={"c.json": text}), tmp_path, capsys)


def test_load_controllers_raises_only_controller_errors(bad_files, tmp_path):
    from snnctl.errors import SnnctlError
    from snnctl.search import load_controllers

    for id, (text, _) in bad_files.items():
        p = tmp_path / f"{id}.json"
        (p.write_bytes if isinstance(text, bytes) else p.write_text)(text)
        with pytest.raises(SnnctlError):
            load_controllers(p)
