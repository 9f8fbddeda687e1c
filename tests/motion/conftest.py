"""Shared fixtures for the motion tests: the bundled clips, loaded once (``bpy_python`` is in tests/conftest.py)."""

import pytest

from snnctl.motion import load_bundled


@pytest.fixture(scope="session")
def cmu():
    return load_bundled("cmu_01_01")


@pytest.fixture(scope="session")
def walk():
    return load_bundled("walk")
