"""Only the app's own static files, the three.js files it needs and the loaded motion are served; bodies are bounded."""

import pytest

from snnctl.studio.models import MAX_BODY_BYTES

TRAVERSALS = [
    "/static/../app.py",
    "/static/..%2fapp.py",
    "/static/%2e%2e/%2e%2e/pyproject.toml",
    "/static/js/../../engine.py",
    "/static//etc/passwd",
    "/static/%2Fetc%2Fpasswd",
    "/static/..\\app.py",
    "/static/js/main.js%00.png",
    "/static/js/",
    "/vendor/three/package.json",
    "/vendor/three/build/../../../package.json",
    "/vendor/three/build/three.cjs",
    "/vendor/..%2f..%2fpyproject.toml",
    "/vendor/%2e%2e/%2e%2e/snnctl/errors.py",
    "/node_modules/three/build/three.module.js",
    "/snnctl/studio/app.py",
    "/../../../../etc/passwd",
    "/api/dofs/..%2f..%2fetc%2fpasswd",
    "/api/dofs/../../etc/passwd",
]


@pytest.mark.parametrize("url", TRAVERSALS)
def test_path_traversal_is_refused(fake_client, url):
    r = fake_client.get(url)
    assert r.status_code in (404, 405, 422), (url, r.status_code)
    for secret in ("root:x:", "[build-system]", "def create_app", "SnnctlError", '"name": "three"'):
        assert secret not in r.text


def test_raw_traversal_below_the_http_client(walk, fake):
    """Send un-normalised paths straight to the ASGI app (httpx would tidy them)."""
    import asyncio

    from snnctl.studio.app import create_app

    app = create_app(walk, engine=fake)

    async def get(path):
        sent = []

        async def receive():
            return {"type": "http.request", "body": b"", "more_body": False}

        async def send(msg):
            sent.append(msg)

        scope = {"type": "http", "method": "GET", "path": path, "raw_path": path.encode(), "query_string": b"",
                 "headers": [(b"host", b"127.0.0.1:8765")], "http_version": "1.1", "scheme": "http",
                 "server": ("t", 80), "client": ("t", 1), "root_path": ""}
        await app(scope, receive, send)
        status = next(m["status"] for m in sent if m["type"] == "http.response.start")
        body = b"".join(m.get("body", b"") for m in sent if m["type"] == "http.response.body")
        return status, body

    for path in ("/static/../app.py", "/static/../../../pyproject.toml", "/vendor/three/../../package.json",
                 "/static/js/../../__init__.py"):
        status, body = asyncio.run(get(path))
        assert status == 404, path
        assert b"import" not in body and b"[project]" not in body


def test_no_endpoint_takes_a_path(fake_client):
    """The only parameters: a DOF name, and the name of an uploaded file (a label for messages)."""
    schema = fake_client.get("/openapi.json").json()
    assert "path" not in {p.split("/")[-1] for p in schema["paths"]}
    for url, route in schema["paths"].items():
        for op in route.values():
            for param in op.get("parameters", []):
                assert param["name"] == "dof" or (url, param["name"]) == ("/api/session/load", "name"), param


def test_session_load_cannot_name_a_file(fake_client, tmp_path):
    for name in ("/etc/passwd", "../../../../etc/passwd", str(tmp_path / "x.json")):
        (tmp_path / "x.json").write_text('{"format": "fake-controllers"}')
        r = fake_client.post("/api/session/load", params={"name": name}, json={"format": "nope"})
        assert r.status_code == 422 and r.json()["detail"].startswith(f"{name} (upload): not a controller file")
        assert "root:x:" not in r.text
    r = fake_client.post("/api/session/load", json={"path": "/etc/passwd"})
    assert 400 <= r.status_code < 500
    assert "root:x:" not in r.text


def test_oversize_body_by_content_length(fake_client):
    r = fake_client.post("/api/session/load", content=b" " * (MAX_BODY_BYTES + 1),
                         headers={"content-type": "application/json"})
    assert r.status_code == 413 and "too large" in r.json()["detail"]


def test_oversize_body_streamed_without_length(fake_client):
    def chunks():
        for _ in range(40):
            yield b" " * 100_000

    r = fake_client.put("/api/dofs/RightKnee.z/word", content=chunks(), headers={"content-type": "application/json"})
    assert r.status_code == 413


def test_too_many_triggers(fake_client):
    r = fake_client.put("/api/dofs/RightKnee.z/triggers", json={"times": [0.0] * 5000})
    assert r.status_code == 422 and "at most 2000" in r.text


def test_binds_loopback_by_default():
    from snnctl.cli import build_parser

    args = build_parser().parse_args(["studio"])
    assert args.host == "127.0.0.1" and args.port == 8765 and args.motion is None
