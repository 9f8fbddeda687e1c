"""The session's controller file of Fig. 2 words (see export_fixtures)."""

import pytest
from export_fixtures import fig2_controllers

from snnctl.search import save_controllers


@pytest.fixture(scope="session")
def controller_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("ctl") / "walk_fig2.json"
    save_controllers(path, fig2_controllers())
    return path
