"""The user guides a report points to are there without a checkout (a wheel ships them), and the wheel's build
step prints no setuptools warning. ``.ci/check_wheel.py`` builds the real wheel and follows the link of the demo's
report inside the installed package."""

import sys
import urllib.parse
from pathlib import Path

import snnctl._docs as docs
from snnctl.motion import load_bundled
from snnctl.search import Execution, SearchSettings, fit_character, reconstruct, write_report

ROOT = Path(__file__).resolve().parents[1]


def _linked_guide(md_text):
    link = next(w for w in md_text.split() if w.startswith("file://") and "motion.md" in w)
    return Path(urllib.parse.unquote(urllib.parse.urlparse(link.rstrip("),.")).path))


def test_the_report_links_the_motion_guide_by_a_file_that_exists(tmp_path):
    walk = load_bundled("walk")
    cs = fit_character(walk, SearchSettings.preset("refine", limit=5), dofs=["RightKnee.z"],
                       execution=Execution(workers=1, progress=False))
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


#: Run in a fresh interpreter: setuptools' commands import its vendored packages through a sys.path entry that
#: setuptools adds when first imported, which a long test session's worker does not always still have.
BUILD_CHECK = r"""
import json, runpy, sys
from pathlib import Path
from setuptools.dist import Distribution

root, dest = Path(sys.argv[1]), Path(sys.argv[2])
step = runpy.run_path(str(root / "setup.py"), run_name="snnctl_build_step")  # defines, does not build
out = {"guides": step["guide_files"]()}
step["copy_guides"](dest)
out["copied"] = sorted(p.name for p in dest.iterdir())
sys.dont_write_bytecode = True  # as under PYTHONDONTWRITEBYTECODE
for name in ("BuildPy", "InstallLib"):
    cmd = step[name](Distribution({"name": "snnctl"}))
    warned = []
    cmd.warn = warned.append
    cmd.compile, cmd.optimize = 0, 0  # what bdist_wheel asks for: nothing
    cmd.byte_compile([])
    cmd.compile = 1  # asked for, and impossible: then it says so
    cmd.byte_compile([])
    out[name] = warned
print(json.dumps(out))
"""


def test_the_build_step_ships_the_guides_and_does_not_warn_of_byte_compiling(tmp_path):
    import json
    import subprocess

    run = subprocess.run([sys.executable, "-c", BUILD_CHECK, str(ROOT), str(tmp_path / "docs")], capture_output=True,
                         text=True, timeout=120, cwd=tmp_path)
    assert run.returncode == 0, run.stderr[-3000:]
    out = json.loads(run.stdout.splitlines()[-1])
    assert {"motion.md", "model.md", "limits.md", "studio.md", "studio.png"} <= set(out["guides"])
    assert out["copied"] == out["guides"]
    assert "include docs/*.md docs/*.png" in (ROOT / "MANIFEST.in").read_text()  # the sdist has them to copy
    # bdist_wheel compiles nothing; with PYTHONDONTWRITEBYTECODE setuptools warned that it skipped that nothing
    assert out["BuildPy"] == out["InstallLib"] == ["byte-compiling is disabled, skipping."]
