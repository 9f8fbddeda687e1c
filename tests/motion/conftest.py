"""Shared fixtures for the motion tests: the bundled clips, loaded once."""

import pytest

from snnctl.motion import load_bundled


@pytest.fixture(scope="session")
def cmu():
    return load_bundled("cmu_01_01")


@pytest.fixture(scope="session")
def walk():
    return load_bundled("walk")
