"""Schemathesis: requests generated from the OpenAPI schema never get a 5xx answer."""

import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

schemathesis = pytest.importorskip("schemathesis")

from conftest import REAL_OK  # noqa: E402
import studio_fake_engine  # noqa: E402

from snnctl.studio import engine as real_engine  # noqa: E402
from snnctl.studio.app import create_app  # noqa: E402

_tmp = Path(tempfile.mkdtemp(prefix="snnctl-studio-schemathesis-"))
app = create_app(engine=real_engine if REAL_OK else studio_fake_engine,
                 controllers_path=_tmp / "walk.controllers.json")
schema = schemathesis.openapi.from_asgi("/openapi.json", app)


@schema.parametrize()
@settings(max_examples=25, deadline=None, derandomize=True, database=None,
          suppress_health_check=list(HealthCheck))
def test_no_server_error(case):
    response = case.call()
    assert response.status_code < 500, (case.method, case.formatted_path, case.body, response.text[:500])
