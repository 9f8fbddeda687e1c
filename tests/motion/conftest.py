"""Shared fixtures for the motion tests: the bundled clips, loaded once; the Python that has Blender's bpy."""

import os

import pytest

from snnctl.motion import load_bundled


@pytest.fixture(scope="session")
def cmu():
    return load_bundled("cmu_01_01")


@pytest.fixture(scope="session")
def walk():
    return load_bundled("walk")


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
