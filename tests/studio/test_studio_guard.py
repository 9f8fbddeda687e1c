"""The studio refuses what another web page, another local server or another machine could send:
a foreign Host header (DNS rebinding), a cross-site change (no preflight needed for text/plain), a request
without the launch token in its header (a cookie or a ?token= in the URL is no credential). The page's own
requests pass; the page shell is public and holds no data."""

import pytest
from fastapi.testclient import TestClient

from snnctl.studio.app import STATIC_DIR, create_app
from snnctl.studio.security import SECURITY_HEADERS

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
    """What a form or fetch(..., {mode: 'no-cors'}) on another site sends: text/plain, no preflight.

    Such a request cannot carry the token header; it is sent here anyway, so the Origin check is shown to
    hold on its own (it is all there is with --no-token). Malformed Origins are refused too, not a 500."""
    before = _undo_depth(app)
    for headers in ({"Origin": "https://evil.example", "Sec-Fetch-Site": "cross-site"},
                    {"Origin": "https://evil.example"}, {"Sec-Fetch-Site": "cross-site"},
                    {"Sec-Fetch-Site": "same-site"}, {"Origin": "null"},
                    {"Origin": "http://127.0.0.1:9999"}, {"Origin": "http://localhost:8765"},
                    {"Origin": "http://127.0.0.1:99999"}, {"Origin": "http://[::1"}, {"Origin": "http://127.0.0.1:x"},
                    {"Origin": "http://127.0.0.1:8765@evil.example"}, {"Origin": ""}):
        r = getattr(raw, method)(url, content=b'{"times": [0]}', headers={"Content-Type": "text/plain",
                                                                          "X-Snnctl-Token": "t0ken-abc", **headers})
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


@pytest.mark.parametrize("url", ["/api/state", "/api/motion", "/api/dofs/RightKnee.z", "/api/export.bvh",
                                 "/api/session/controllers.json", "/openapi.json", "/api/health"])
def test_token_is_required(raw, url):
    for headers in ({}, {"X-Snnctl-Token": "wrong"}, {"Authorization": "token wrong"}, {"X-Snnctl-Token": ""},
                    {"X-Snnctl-Token": "t0ken-abc "}, {"X-Snnctl-Token": "t0ken-ab"},
                    {"Cookie": "snnctl_studio_token_8765=x"}, {"Cookie": "snnctl_studio_token_8765=t0ken-abc"},
                    {"Cookie": "snnctl_studio_token=t0ken-abc; token=t0ken-abc"}):
        r = raw.get(url, headers=headers)
        assert r.status_code == 403, (url, headers)
        assert r.json()["detail"] == ("refused: this studio needs its token; open the address snnctl studio printed "
                                      "(http://…/#token=…), or send the token in the X-Snnctl-Token header")
    assert raw.get(url, headers={"X-Snnctl-Token": "t0ken-abc"}).status_code == 200
    assert raw.get(url, headers={"Authorization": "token t0ken-abc"}).status_code == 200


@pytest.mark.parametrize("url", ["/api/state", "/api/session/controllers.json", "/openapi.json"])
def test_a_token_in_the_url_is_no_credential(raw, url):
    """?token= would end up in access logs, history and Referer headers: refused, saying to use the header."""
    for query in ("?token=t0ken-abc", "?x=1&token=t0ken-abc", "?token=t0ken-abc&token=t0ken-abc"):
        r = raw.get(url + query)
        assert r.status_code == 403, (url, query)
        assert "does not take its token in the URL" in r.json()["detail"]
        assert "X-Snnctl-Token header" in r.json()["detail"]
    r = raw.post("/api/undo?token=t0ken-abc")
    assert r.status_code == 403 and "in the URL" in r.json()["detail"]


def test_page_shell_is_public_holds_no_data_and_sets_no_cookie(raw, app):
    """The page is the package's static HTML, byte for byte, whatever the request carries; no cookie is set."""
    shell = (STATIC_DIR / "index.html").read_bytes()
    for url in ("/", "/?token=t0ken-abc", "/?token=wrong"):
        r = raw.get(url)
        assert r.status_code == 200 and r.content == shell, url
        assert "set-cookie" not in r.headers, url
        policy = r.headers["content-security-policy"]
        assert "default-src 'none'" in policy and "frame-ancestors 'none'" in policy and "'unsafe-inline'" not in policy
    assert app.state.studio.motion.name.encode() not in shell  # not even the clip's name
    for url in ("/api/state", "/api/health", "/api/session/controllers.json"):
        r = raw.get(url, headers={"X-Snnctl-Token": "t0ken-abc"})
        assert r.status_code == 200 and "set-cookie" not in r.headers, url


@pytest.mark.parametrize("url,auth", [("/", False), ("/static/js/main.js", False), ("/api/state", True),
                                      ("/api/state", False), ("/api/nope", True)])
def test_every_answer_carries_the_security_headers(raw, url, auth):
    r = raw.get(url, headers={"X-Snnctl-Token": "t0ken-abc"} if auth else {})
    for name, value in SECURITY_HEADERS:
        assert r.headers[name.decode()] == value.decode(), (url, name)
    assert r.headers["referrer-policy"] == "no-referrer"
    if url.startswith("/api/"):
        assert r.headers["cache-control"] == "no-store"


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
