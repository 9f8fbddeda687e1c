"""Fixtures of the studio tests: an app over the bundled walking clip with the real engine (snnctl.search),
and — only for the tests that ask for it by name (``fake``, ``fake_client``) — a small deterministic stand-in
where a test needs control over timing (superseding, limits)."""

import sys
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

sys.path.insert(0, str(Path(__file__).parent))

import studio_fake_engine  # noqa: E402
from snnctl.studio import engine as real_engine  # noqa: E402  (a broken search layer fails here, loudly)
from snnctl.studio._motion import load_default_motion  # noqa: E402
from snnctl.studio.app import create_app  # noqa: E402

BASE = "http://127.0.0.1:8765"


def authed(app, **kw):
    """A TestClient that talks to ``app`` as the studio's own page does: its Host, its token."""
    return TestClient(app, base_url=BASE, headers={"X-Snnctl-Token": app.state.token}, **kw)


@pytest.fixture(scope="session")
def walk():
    return load_default_motion()


@pytest.fixture(scope="session")
def engine():
    """The real engine (snnctl.search)."""
    return real_engine


@pytest.fixture
def client(walk, engine, tmp_path):
    # no start-up warm-up per test (one process compiles once); test_studio_startup.py tests the warm-up
    app = create_app(walk, engine=engine, controllers_path=tmp_path / "walk.controllers.json", warm_up=False)
    with authed(app) as c:
        yield c


@pytest.fixture
def fake():
    studio_fake_engine.fit_delay = studio_fake_engine.warm_delay = 0.0
    yield studio_fake_engine
    studio_fake_engine.fit_delay = studio_fake_engine.warm_delay = 0.0


@pytest.fixture
def fake_client(walk, fake, tmp_path):
    app = create_app(walk, engine=fake, controllers_path=tmp_path / "walk.controllers.json", max_retrains=2)
    with authed(app) as c:
        yield c
