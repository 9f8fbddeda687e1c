"""The studio refuses what another web page or another machine could send (as Jupyter's server does):
a foreign Host header (DNS rebinding), a cross-site change (no preflight needed for text/plain), a request
without the launch token. The page's own requests pass."""

import pytest
from fastapi.testclient import TestClient

from snnctl.studio.app import create_app

DOF = "RightKnee.z"
CHANGES = [("post", "/api/session/save"), ("post", "/api/undo"), ("post", f"/api/dofs/{DOF}/retrain"),
           ("put", f"/api/dofs/{DOF}/triggers"), ("put", f"/api/dofs/{DOF}/word"), ("post", "/api/session/load"),
           ("post", "/api/fit-all"), ("post", "/api/session/save-as")]


@pytest.fixture
def app(walk, fake, tmp_path):
    return create_app(walk, engine=fake, controllers_path=tmp_path / "walk.controllers.json", token="t0ken-abc")


@pytest.fixture
def raw(app):
    with TestClient(app, base_url="http://127.0.0.1:8765") as c:
        yield c


def _undo_depth(app):
    return len(app.state.studio.undo_stack), app.state.studio.revision


@pytest.mark.parametrize("method,url", CHANGES)
def test_cross_site_text_plain_post_is_refused(raw, app, tmp_path, method, url):
    """What a form or fetch(..., {mode: 'no-cors'}) on another site sends: text/plain, no preflight."""
    raw.cookies.set("snnctl_studio_token_8765", "t0ken-abc")  # even with the cookie (SameSite=Strict would drop it)
    before = _undo_depth(app)
    for headers in ({"Origin": "https://evil.example", "Sec-Fetch-Site": "cross-site"},
                    {"Origin": "https://evil.example"}, {"Sec-Fetch-Site": "cross-site"},
                    {"Sec-Fetch-Site": "same-site"}, {"Origin": "null"},
                    {"Origin": "http://127.0.0.1:9999"}, {"Origin": "http://localhost:8765"}):
        r = getattr(raw, method)(url, content=b'{"times": [0]}', headers={"Content-Type": "text/plain", **headers})
        assert r.status_code == 403, (headers, r.status_code, r.text)
        assert "refused" in r.json()["detail"]
    assert _undo_depth(app) == before
    assert not (tmp_path / "walk.controllers.json").exists()


def test_same_origin_change_passes(raw):
    r = raw.post("/api/undo", headers={"X-Snnctl-Token": "t0ken-abc", "Origin": "http://127.0.0.1:8765",
                                       "Sec-Fetch-Site": "same-origin"})
    assert r.status_code == 409 and r.json()["detail"] == "nothing to undo"  # reached the app


@pytest.mark.parametrize("host", ["evil.example", "evil.example:8765", "127.0.0.1.nip.io", "192.168.1.20:8765",
                                  "localhost.evil.example", ""])
def test_foreign_host_header_is_refused(raw, host):
    """DNS rebinding: the attacker's name resolves to 127.0.0.1, the browser sends that name as Host."""
    for url in ("/", "/api/state", "/api/motion", "/static/js/main.js"):
        r = raw.get(url, headers={"Host": host, "X-Snnctl-Token": "t0ken-abc"})
        assert r.status_code == 403, (host, url)
        assert "Host" in r.json()["detail"] and "Root" not in r.text


@pytest.mark.parametrize("host", ["127.0.0.1:8765", "localhost:8765", "[::1]:8765", "127.0.0.1"])
def test_local_host_names_pass(raw, host):
    assert raw.get("/api/revision", headers={"Host": host, "X-Snnctl-Token": "t0ken-abc"}).status_code == 200


@pytest.mark.parametrize("url", ["/", "/api/state", "/api/motion", "/api/dofs/RightKnee.z", "/api/export.bvh",
                                 "/api/session/controllers.json", "/openapi.json", "/api/health"])
def test_token_is_required(raw, url):
    for headers in ({}, {"X-Snnctl-Token": "wrong"}, {"Authorization": "token wrong"},
                    {"Cookie": "snnctl_studio_token_8765=x"}, {"Cookie": "snnctl_studio_token_9999=t0ken-abc"}):
        r = raw.get(url, headers=headers)
        assert r.status_code == 403, (url, headers)
        assert "token" in r.json()["detail"]
    assert raw.get(url, headers={"X-Snnctl-Token": "t0ken-abc"}).status_code == 200
    assert raw.get(url, headers={"Authorization": "token t0ken-abc"}).status_code == 200


def test_changes_without_token_are_refused(raw, app):
    before = _undo_depth(app)
    for method, url in CHANGES:
        r = getattr(raw, method)(url, json={})
        assert r.status_code == 403, url
    assert _undo_depth(app) == before


def test_printed_address_sets_the_cookie_the_page_uses(raw):
    r = raw.get("/?token=t0ken-abc")
    assert r.status_code == 200 and "importmap" in r.text
    cookie = r.headers["set-cookie"]
    assert "snnctl_studio_token_8765=t0ken-abc" in cookie and "HttpOnly" in cookie and "SameSite=strict" in cookie
    # the page's later requests carry only the cookie
    assert raw.get("/api/state").status_code == 200
    assert raw.post("/api/undo", headers={"Origin": "http://127.0.0.1:8765"}).status_code == 409


def test_static_files_need_no_token(raw):
    assert raw.get("/static/js/main.js").status_code == 200
    assert raw.get("/vendor/three/build/three.module.js").status_code == 200


def test_a_new_token_each_launch(walk, fake):
    a, b = create_app(walk, engine=fake), create_app(walk, engine=fake)
    assert a.state.token and b.state.token and a.state.token != b.state.token and len(a.state.token) >= 32


def test_any_host_when_bound_to_every_interface_still_needs_the_token(walk, fake):
    app = create_app(walk, engine=fake, token="tok", allowed_hosts=None)
    with TestClient(app, base_url="http://studio.lab.example:8765") as c:
        assert c.get("/api/state").status_code == 403
        assert c.get("/api/state", headers={"X-Snnctl-Token": "tok"}).status_code == 200
