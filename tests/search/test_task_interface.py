"""The task interface (snnctl.search.task.Task) and the search's layering: the optimiser asks a task what it is
made of, never which kind it is, and imports nothing from the application modules above it."""

import ast
import re
from pathlib import Path

import numpy as np
import pytest

import snnctl.motion.metrics as metrics
import snnctl.motion.realism as realism
from snnctl.motion import load_bundled
from snnctl.search import evaluate, make_family_task, make_task, with_drive
from snnctl.search.screen import WindowedTask, screen_task
from snnctl.search.task import DofTask, FamilyTask, Task, is_clip

PACKAGE = Path(__file__).resolve().parents[2] / "snnctl"
SEARCH = PACKAGE / "search"
#: The optimiser: tasks, screening, evaluation, the search and its settings.
CORE = ("task", "screen", "evaluate", "astar", "settings")
#: The application modules built on it (reconstruction, reports, whole-character fits, files, synthesis).
APPLICATION = ("reconstruct", "report", "character", "controllers", "synthesize", "keys")


def _imports(path, source=None):
    """Every module ``path`` imports (at the top, in functions or under TYPE_CHECKING), as absolute names."""
    package = ".".join(["snnctl", *path.relative_to(PACKAGE).parent.parts])
    source = path.read_text(encoding="utf-8") if source is None else source
    out = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([base] if base else []))
            out.add(base)
            out.update(f"{base}.{a.name}" for a in node.names)  # `from snnctl.search import reconstruct`
    return out


def test_the_import_reader_sees_every_kind_of_import():
    source = ("import numpy\nfrom snnctl.search.task import is_clip\nif TYPE_CHECKING:\n"
              "    from snnctl.search.controllers import ControllerSet\n"
              "def f():\n    from .report import write_report\n    from . import keys\n")
    found = _imports(SEARCH / "example.py", source)
    assert {"numpy", "snnctl.search.task", "snnctl.search.controllers", "snnctl.search.report",
            "snnctl.search.keys"} <= found
    assert "snnctl.search.reconstruct" not in found


@pytest.mark.parametrize("name", CORE)
def test_the_optimiser_imports_nothing_from_the_application_modules(name):
    found = _imports(SEARCH / f"{name}.py")
    upward = {m for m in found if m == "snnctl.search"  # the package itself imports every application module
              or any(m == f"snnctl.search.{a}" or m.startswith(f"snnctl.search.{a}.") for a in APPLICATION)
              or m.split(".")[:2] in (["snnctl", "studio"], ["snnctl", "cli"], ["snnctl", "export"])}
    assert not upward, f"snnctl/search/{name}.py imports {sorted(upward)}"


@pytest.mark.parametrize("path", sorted(SEARCH.glob("*.py")), ids=lambda p: p.name)
def test_no_search_module_imports_the_studio_or_the_command_line(path):
    upward = {m for m in _imports(path) if m.split(".")[:2] in (["snnctl", "studio"], ["snnctl", "cli"])}
    assert not upward, f"{path.name} imports {sorted(upward)}"


def test_no_code_tells_task_kinds_apart_by_their_attributes():
    root = PACKAGE.parent
    files = [p for folder in ("snnctl", "tests", "validation", "examples")
             for p in sorted((root / folder).rglob("*.py"))]
    hits = [f"{p.relative_to(root)}:{i}" for p in files
            for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
            if re.search(r"hasattr\(\s*(task|m|member)\b", line)]
    assert len(files) > 100 and not hits, hits


@pytest.fixture(scope="module")
def kinds():
    walk = load_bundled("walk")
    clip = make_task(walk, "RightKnee.z")
    family = make_family_task([load_bundled("turn_left0"), load_bundled("turn_right0")], "RightKnee.z")
    windowed = screen_task(clip, seconds=0.2, n=2, burn_in=0.1)
    assert isinstance(windowed, WindowedTask)
    return clip, family, windowed


def test_every_kind_answers_the_whole_interface(kinds):
    wanted = {n for n in vars(Task) if not n.startswith("_")}
    assert {"members", "windows", "with_members", "dof", "scale"} <= wanted
    for task in kinds:
        assert wanted <= set(dir(task)), type(task).__name__
    assert {DofTask, FamilyTask, WindowedTask} == {type(t) for t in kinds}


def test_a_clip_is_a_family_of_one_and_a_family_is_not_a_clip(kinds):
    clip, family, windowed = kinds
    assert clip.members == (clip,) and clip.windows == () and is_clip(clip)
    assert windowed.members == (windowed,) and len(windowed.windows) == 2 and is_clip(windowed)
    assert len(family.members) == 2 and family.windows == () and not is_clip(family)
    one = make_family_task([load_bundled("walk")], "RightKnee.z")
    assert len(one.members) == 1 and not is_clip(one)  # a family of one member is still a family
    assert clip.with_members((clip,)) is clip and windowed.with_members((windowed,)) is windowed
    rebuilt = family.with_members(family.members[::-1])
    assert isinstance(rebuilt, FamilyTask) and rebuilt.members == family.members[::-1]
    assert rebuilt.scale == family.scale and rebuilt.dof == family.dof
    with pytest.raises(ValueError):
        clip.with_members(family.members)  # a clip has one member


def test_a_family_is_evaluated_on_each_member_and_a_clip_on_its_windows(kinds):
    clip, family, windowed = kinds
    cand = [((0, 0, 0, 0, 0, 1, 1), 1.0, 1.0)]
    err, theta = evaluate(cand, family)
    each = [evaluate(cand, m) for m in family.members]
    assert err[0] == np.mean([e[0] for e, _ in each]) and np.array_equal(theta, each[0][1])
    werr, _ = evaluate(cand, windowed)
    whole, _ = evaluate(cand, clip)
    assert werr[0] != whole[0]  # scored on the windows' samples, not the whole clip


def test_screening_and_the_drive_keep_the_kind(kinds):
    clip, family, _ = kinds
    screened = screen_task(family, seconds=0.2, n=2, burn_in=0.1)
    assert isinstance(screened, FamilyTask) and all(isinstance(m, WindowedTask) for m in screened.members)
    assert [m.full for m in screened.members] == list(family.members)
    paper = with_drive(family, "staircase", 0.0)
    assert isinstance(paper, FamilyTask) and {m.drive for m in paper.members} == {"staircase"}
    assert isinstance(with_drive(clip, "staircase", 0.0), DofTask)
    assert with_drive(clip, clip.drive, clip.lead) is clip  # nothing to remake


def test_the_metrics_have_one_home_and_keep_their_old_names():
    import importlib

    import snnctl.search as search
    from snnctl.motion import error

    reconstruct = importlib.import_module("snnctl.search.reconstruct")  # the module, not the function of its name

    for name in ("lag_seconds", "velocity_lag_seconds", "velocity_rms_error"):
        fn = getattr(metrics, name)
        assert fn.__module__ == "snnctl.motion.metrics"
        assert getattr(reconstruct, name) is fn
    assert search.lag_seconds is metrics.lag_seconds and search.velocity_lag_seconds is metrics.velocity_lag_seconds
    assert metrics.SEARCH_ERROR is error.SEARCH_ERROR is error.err_mean
    for name in ("velocity", "velocity_error", "dof_measures", "MEASURES", "smoothing_for_fps",
                 "PositionVelocityError"):
        assert getattr(metrics, name) is getattr(realism, name)
    assert set(metrics.__all__) <= set(dir(metrics))
