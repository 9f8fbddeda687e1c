import os
import re

import matplotlib
import pytest

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")

# A test that skips because a tool is missing (Chromium, three.js, playwright, Blender's bpy) says so in its
# reason. On CI (.ci/run installs every one of them) such a skip would hide a broken install step, so there it
# fails instead.
# runs inside Blender's Python only (it imports bpy), so the doctest collection must not import it
collect_ignore = ["blender/addon_session.py"]

_MISSING_TOOL = re.compile(r"is missing|not installed|is not set|are needed|could not import", re.IGNORECASE)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if report.skipped and os.environ.get("CI", "").lower() in ("1", "true", "yes"):
        reason = str(report.longrepr[2] if isinstance(report.longrepr, tuple) else report.longrepr)
        if _MISSING_TOOL.search(reason):
            report.outcome = "failed"
            report.longrepr = f"skipped on CI, where every tool is installed: {reason}"


@pytest.fixture
def bpy_python():
    """The Python of a venv with the bpy package (``SNNCTL_BPY_PYTHON``, which ``.ci/run`` sets)."""
    python = os.environ.get("SNNCTL_BPY_PYTHON")
    if not python:
        msg = ("SNNCTL_BPY_PYTHON is not set: point it at a Python with the bpy package "
               "(python3.11 -m venv .venv-bpy && .venv-bpy/bin/pip install -c constraints/bpy-py3.11.txt bpy)")
        if os.environ.get("CI"):
            pytest.fail(msg)
        pytest.skip(msg)
    return python
