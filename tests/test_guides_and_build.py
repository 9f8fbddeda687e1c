"""The user guides a report points to are there without a checkout (a wheel ships them), and the wheel's build
step prints no setuptools warning. ``.ci/check_wheel.py`` builds the real wheel and follows the link of the demo's
report inside the installed package."""

import runpy
import sys
import urllib.parse
from pathlib import Path

import pytest

import snnctl._docs as docs
from snnctl.motion import load_bundled
from snnctl.search import fit_character, reconstruct, write_report

ROOT = Path(__file__).resolve().parents[1]


def _linked_guide(md_text):
    link = next(w for w in md_text.split() if w.startswith("file://") and "motion.md" in w)
    return Path(urllib.parse.unquote(urllib.parse.urlparse(link.rstrip("),.")).path))


def test_the_report_links_the_motion_guide_by_a_file_that_exists(tmp_path):
    walk = load_bundled("walk")
    cs = fit_character(walk, dofs=["RightKnee.z"], workers=1, limit=5, progress=False)
    write_report(reconstruct(cs, walk)[1], tmp_path)
    md = (tmp_path / "report.md").read_text()
    assert "See docs/motion.md." not in md  # a path a wheel user does not have
    guide = _linked_guide(md)
    assert guide.is_file() and "## Realism" in guide.read_text() and "section Realism" in md


def test_the_package_copy_of_a_guide_comes_first(tmp_path, monkeypatch):
    package = tmp_path / "site-packages" / "snnctl"
    (package / "docs").mkdir(parents=True)
    (package / "docs" / "motion.md").write_text("# Motion\n")
    monkeypatch.setattr(docs, "_PACKAGE", package)
    assert docs.guide("motion") == package / "docs" / "motion.md"
    assert docs.guide_reference("motion").endswith(f"{(package / 'docs' / 'motion.md').as_uri()})")
    assert docs.guide("model") is None
    assert docs.guide_reference("model") == "snnctl's model guide (docs/model.md in snnctl's source)"


@pytest.fixture(scope="module")
def build_step():
    return runpy.run_path(str(ROOT / "setup.py"), run_name="snnctl_build_step")  # defines, does not build


def test_the_build_step_ships_every_guide_and_its_pictures(build_step, tmp_path):
    names = build_step["guide_files"]()
    assert {"motion.md", "model.md", "limits.md", "studio.md", "studio.png"} <= set(names)
    build_step["copy_guides"](tmp_path / "snnctl" / "docs")
    assert sorted(p.name for p in (tmp_path / "snnctl" / "docs").iterdir()) == names
    assert "include docs/*.md docs/*.png" in (ROOT / "MANIFEST.in").read_text()  # the sdist has them to copy


@pytest.mark.parametrize("command", ["BuildPy", "InstallLib"])
def test_no_byte_compiling_warning_when_nothing_is_to_be_compiled(build_step, command, monkeypatch):
    """bdist_wheel compiles nothing; with PYTHONDONTWRITEBYTECODE setuptools warned it skipped that nothing."""
    from setuptools.dist import Distribution

    cmd = build_step[command](Distribution({"name": "snnctl"}))
    cmd.compile, cmd.optimize = 0, 0
    warned = []
    monkeypatch.setattr(cmd, "warn", warned.append)
    monkeypatch.setattr(sys, "dont_write_bytecode", True)
    cmd.byte_compile([])
    assert warned == []
    cmd.compile = 1  # asked for, and impossible: then it says so
    cmd.byte_compile([])
    assert warned == ["byte-compiling is disabled, skipping."]
