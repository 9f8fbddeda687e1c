"""Schemathesis: requests generated from the studio's OpenAPI schema never get a 5xx answer.

Two runs over the real engine: every operation on its own (60 examples each, over 1,000 in all), and a
stateful run that chains operations (edits, retrains, undo, save, load) the way a session does. Slow (a few
minutes): ``.ci/run`` runs it; ``pytest -m "not slow"`` does not.
"""

import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

schemathesis = pytest.importorskip("schemathesis")

from snnctl.studio import engine as real_engine  # noqa: E402
from snnctl.studio.app import create_app  # noqa: E402

pytestmark = pytest.mark.slow

_tmp = Path(tempfile.mkdtemp(prefix="snnctl-studio-schemathesis-"))
app = create_app(engine=real_engine, controllers_path=_tmp / "walk.controllers.json", retrain_seconds=0.05,
                 token="schemathesis-token")
HEADERS = {"X-Snnctl-Token": "schemathesis-token", "Host": "127.0.0.1:8765"}
schema = schemathesis.openapi.from_asgi("/openapi.json", app, headers=HEADERS)
N_OPERATIONS = sum(1 for _ in schema.get_all_operations())
EXAMPLES = 60


CALLS = {"stateless": 0, "stateful": 0}


def test_schema_covers_the_api():
    assert N_OPERATIONS * EXAMPLES >= 1000, N_OPERATIONS


@schema.parametrize()
@settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
          suppress_health_check=list(HealthCheck))
def test_no_server_error(case):
    response = case.call(headers=HEADERS)
    CALLS["stateless"] += 1
    assert response.status_code < 500, (case.method, case.formatted_path, case.body, response.text[:500])


class Session(schema.as_state_machine()):
    def get_call_kwargs(self, case):
        return {"headers": HEADERS}

    def validate_response(self, response, case, **kwargs):
        CALLS["stateful"] += 1
        assert response.status_code < 500, (case.method, case.formatted_path, case.body, response.text[:500])


def test_stateful_no_server_error():
    Session.run(settings=settings(max_examples=60, stateful_step_count=8, deadline=None, derandomize=True,
                                  database=None, suppress_health_check=list(HealthCheck)))


def test_over_1000_requests_in_all():
    """Runs last in this module (pytest keeps the file's order): the two runs above sent over 1,000 requests."""
    if not all(CALLS.values()):
        pytest.skip("run with the other tests of this module (not split across workers)")
    print(CALLS)
    assert sum(CALLS.values()) >= 1000, CALLS
