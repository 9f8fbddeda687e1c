"""End to end in headless Chromium: load the studio, select a joint, add a trigger, retrain, see the change;
open a demo-like fit with every DOF reconstructed; other sites' pages cannot drive the studio.

Needs Debian's ``chromium`` at /usr/bin/chromium and playwright-python (CI installs both). Without the
browser the test is skipped with a loud reason; it never silently passes.
"""

import contextlib
import json
import os
import shutil
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run"]
DOCS_SHOT = Path(__file__).resolve().parents[2] / "docs" / "studio.png"
#: The reconstructed LeftKnee.z track as the page holds it.
KNEE_TRACK_JS = ("() => window.studio.state.angles.map("
                 "r => r[window.studio.motion.dof_names.indexOf('LeftKnee.z')])")

if not CHROMIUM.exists():
    pytest.skip("!!! BROWSER TEST SKIPPED: /usr/bin/chromium is missing (apt-get install chromium); the studio's "
                "end-to-end test did NOT run !!!", allow_module_level=True)
sync_api = pytest.importorskip("playwright.sync_api", reason="playwright (python) is not installed")


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def _serve(app, port=None):
    import uvicorn

    port = port or _free_port()
    srv = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    th = threading.Thread(target=srv.run, daemon=True)
    th.start()
    for _ in range(400):
        if srv.started:
            break
        time.sleep(0.05)
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        srv.should_exit = True
        th.join(10)


@pytest.fixture
def studio_app(walk, engine, tmp_path):
    from snnctl.studio.app import create_app

    return create_app(walk, engine=engine, controllers_path=tmp_path / "walk.controllers.json")


@pytest.fixture
def server(studio_app):
    with _serve(studio_app) as url:
        yield url


def _detail(page):
    return page.evaluate("() => window.studio.detail")


def test_select_joint_add_trigger_retrain(server, studio_app, tmp_path):
    shots = tmp_path / "screenshots"
    shots.mkdir()
    requests, errors = [], []
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 850})
        page.on("request", lambda r: requests.append(r.url))
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(server + "/#token=" + studio_app.state.token)
        page.wait_for_selector('body[data-ready="1"]', timeout=20_000)
        assert "token" not in page.url  # dropped from the address bar; the page keeps it in sessionStorage
        page.screenshot(path=str(shots / "1-loaded.png"))
        _check_layout(page)

        # C: click a bone on the 3D character (the reference's right forearm) to select its joint
        page.click("#play")  # pause, so the pose does not move between projecting and clicking
        page.wait_for_timeout(200)
        pt = page.evaluate("() => window.studio.screenPointOf('RightElbow')")
        page.mouse.click(pt["x"], pt["y"])
        page.wait_for_function("() => window.studio.detail && window.studio.detail.dof === 'RightElbow.z'",
                               timeout=5_000)
        page.click("#play")

        # C: select a joint in the tree; the plot shows its first DOF and both characters highlight it
        page.click('#joint-tree .joint[data-joint="LeftKnee"]')
        page.wait_for_function("() => window.studio.detail && window.studio.detail.dof === 'LeftKnee.z'")
        assert page.inner_text("#dof-name") == "LeftKnee.z"
        assert "selected" in page.get_attribute('#joint-tree .joint[data-joint="LeftKnee"]', "class")

        # a first fit, as the baseline reconstruction
        page.click("#retrain")
        page.wait_for_function("() => window.studio.detail.word !== null && !window.studio.busy", timeout=20_000)
        before = _detail(page)
        rec_before = page.evaluate(KNEE_TRACK_JS)
        assert np.allclose(rec_before, before["theta"])
        page.screenshot(path=str(shots / "2-fitted.png"))

        # D: add a trigger with the mouse, in the middle of the widest gap between triggers
        tt = before["trigger_times"]
        k = int(np.argmax(np.diff(tt)))
        t_new = (tt[k] + tt[k + 1]) / 2
        v = float(np.interp(t_new, before["times"], before["reference"]))
        pt = page.evaluate(f"() => window.studio.plot.clientPoint({t_new}, {v})")
        page.mouse.click(pt["x"], pt["y"] - 30)  # off the curve: the value still follows the reference
        page.wait_for_function(f"() => window.studio.detail.trigger_times.length === {len(tt) + 1}")
        assert _detail(page)["stale"]

        # retrain with the edited triggers: the plot and the character update without a reload
        page.click("#retrain")
        page.wait_for_function("() => !window.studio.detail.stale && !window.studio.busy", timeout=20_000)
        after = _detail(page)
        assert len(after["trigger_times"]) == len(tt) + 1
        assert not np.allclose(after["theta"], before["theta"]), "the reconstruction did not change"
        rec_after = page.evaluate(KNEE_TRACK_JS)
        assert np.allclose(rec_after, after["theta"]) and not np.allclose(rec_after, rec_before)
        page.click("#play")  # pause on a telling pose for the screenshot
        page.evaluate("() => { window.studio.t = 0.45; }")
        page.wait_for_timeout(400)
        page.screenshot(path=str(shots / "3-retrained.png"))

        # a malformed word shows its line and column; undo restores the trigger edit's state
        page.fill("#word", "net theta_d -> theta {\n    bus + {\n        ff eN => sin\n")
        page.wait_for_selector("#word-error:not([hidden])", timeout=5_000)
        assert "line 3, column" in page.inner_text("#word-error")
        page.click("#undo")
        page.wait_for_function("() => window.studio.detail.stale === true", timeout=5_000)
        browser.close()

    assert not errors, errors
    outside = [u for u in requests if not u.startswith(server)]
    assert not outside, f"the page loaded something from the network: {outside}"
    assert any("/vendor/three/build/three.module.js" in u for u in requests)
    print("screenshots in", shots)


def _check_layout(page):
    """The figures are whole in view, every joint name is readable, the plot's ticks are round and inside."""
    ext = page.evaluate("() => window.studio.viewExtent()")
    assert -1 <= ext["minX"] and ext["maxX"] <= 1 and -1 <= ext["minY"] and ext["maxY"] <= 1, ext
    clipped = page.evaluate("""() => { const t = document.getElementById('joint-tree').getBoundingClientRect();
        return [...document.querySelectorAll('#joint-tree .joint')].filter(s => {
          const r = s.getBoundingClientRect(); return r.right > t.right + 0.5 || r.left < t.left - 0.5; })
          .map(s => s.dataset.joint); }""")
    assert not clipped, f"joint names cut off in the tree: {clipped}"
    ticks = page.evaluate("() => window.studio.plot.ticks()")
    assert ticks["x"] and ticks["x"][-1]["right"] <= ticks["width"] and ticks["x"][0]["left"] >= 0
    x_ticks = [x["t"] for x in ticks["x"]]
    for t in x_ticks + ticks["y"]:
        step = abs(x_ticks[1] - x_ticks[0]) if t in x_ticks else abs(ticks["y"][1] - ticks["y"][0])
        assert abs(t / step - round(t / step)) < 1e-6, (t, step)
    for step in (abs(ticks["x"][1]["t"] - ticks["x"][0]["t"]), abs(ticks["y"][1] - ticks["y"][0])):
        mant = step / 10 ** np.floor(np.log10(step))
        assert min(abs(mant - m) for m in (1, 2, 5, 10)) < 1e-6, step


@pytest.mark.slow
def test_opens_a_demo_like_fit_with_every_dof_reconstructed(walk, tmp_path):
    """After `snnctl fit walk` (what `make demo` runs), the studio starts from its controllers: all DOFs shown."""
    from snnctl.cli import main
    from snnctl.studio.app import create_app

    ctl = tmp_path / "walk_controllers.json"
    assert main(["fit", "walk", "-o", str(ctl), "--workers", "1"]) == 0
    doc = json.loads(ctl.read_text())
    n_fitted = len(doc["dofs"])
    assert n_fitted + len(doc.get("skipped", {})) == walk.n_dofs
    app = create_app(walk, controllers=ctl, controllers_path=tmp_path / "walk.controllers.json")
    with _serve(app) as url, sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 850})
        page.goto(url + "/#token=" + app.state.token)
        page.wait_for_selector('body[data-ready="1"]', timeout=20_000)
        assert page.evaluate("() => window.studio.state.fitted.length") == n_fitted
        note = page.inner_text("#fitted-note")
        assert note.startswith(f"{n_fitted}/{walk.n_dofs} DOFs reconstructed"), note
        assert "started from" in page.inner_text("#status")
        fitted_joints = page.evaluate("() => [...document.querySelectorAll('#joint-tree .joint.fitted')].length")
        assert fitted_joints >= 10
        page.click("#play")  # pause on a telling pose for the screenshot
        page.evaluate("() => { window.studio.t = 0.45; }")
        page.wait_for_timeout(400)
        page.screenshot(path=str(tmp_path / "demo.png"))
        browser.close()
    if os.environ.get("SNNCTL_UPDATE_SCREENSHOT"):  # refresh the docs' picture on request only
        shutil.copyfile(tmp_path / "demo.png", DOCS_SHOT)


@pytest.mark.slow
def test_cmu_skeleton_is_framed_and_its_tree_readable(tmp_path):
    """The 31-joint CMU skeleton: head and feet in view, long joint names (RightFingerBase) not cut off."""
    from snnctl.motion import load_bundled
    from snnctl.studio.app import create_app

    app = create_app(load_bundled("cmu_01_01"), controllers_path=tmp_path / "c.json")
    with _serve(app) as url, sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 850})
        page.goto(url + "/#token=" + app.state.token)
        page.wait_for_selector('body[data-ready="1"]', timeout=30_000)
        _check_layout(page)
        browser.close()


def test_other_sites_cannot_drive_the_studio(studio_app, server, tmp_path):
    """A page on another site posts text/plain (no preflight) and submits a form; a rebinding name reaches the
    studio's port. Nothing changes and nothing is saved; without the token even the studio's own page is refused."""
    import http.server

    port = int(server.rsplit(":", 1)[1])
    evil = f"""<html><body><form id=f method=post enctype=text/plain action="{server}/api/session/save">
        <input name=x value=y></form><script>
        Promise.all([
          fetch("{server}/api/undo", {{method: "POST", mode: "no-cors", credentials: "include",
                headers: {{"Content-Type": "text/plain"}}, body: "x"}}),
          fetch("{server}/api/dofs/RightKnee.z/retrain", {{method: "POST", mode: "no-cors", credentials: "include",
                headers: {{"Content-Type": "text/plain"}}, body: "{{}}"}}),
        ]).finally(() => {{ document.title = "sent"; }});
        </script></body></html>""".encode()

    class Evil(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.end_headers()
            self.wfile.write(evil)

        def log_message(self, *a):
            pass

    evil_srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Evil)
    threading.Thread(target=evil_srv.serve_forever, daemon=True).start()
    state = studio_app.state.studio
    seen = []
    try:
        with sync_api.sync_playwright() as p:
            browser = p.chromium.launch(executable_path=str(CHROMIUM),
                                        args=ARGS + ["--host-resolver-rules=MAP rebind.test 127.0.0.1"])
            ctx = browser.new_context()
            page = ctx.new_page()
            page.goto(server + "/#token=" + studio_app.state.token)  # the user has the studio open
            page.wait_for_selector('body[data-ready="1"]', timeout=20_000)
            page.on("response", lambda r: seen.append((r.url, r.status)))
            before = (state.revision, len(state.undo_stack), dict(state.generation))
            attacker = ctx.new_page()
            attacker.on("response", lambda r: seen.append((r.url, r.status)))
            # the studio's answers carry Cross-Origin-Resource-Policy: same-origin, so the browser does not even
            # hand a no-cors answer to the other site's page: the request fails there, after the studio answered
            attacker.on("requestfailed", lambda r: seen.append((r.url, r.failure)))
            attacker.goto(f"http://localhost:{evil_srv.server_port}/")
            attacker.wait_for_function("() => document.title === 'sent'", timeout=10_000)
            with attacker.expect_navigation() as nav:
                attacker.evaluate("() => document.getElementById('f').submit()")
            assert nav.value.status == 403 and "refused" in attacker.content()
            assert (state.revision, len(state.undo_stack), dict(state.generation)) == before
            assert not (tmp_path / "walk.controllers.json").exists()
            # DNS rebinding: another name for 127.0.0.1 reaches the port, with the Host it was asked for
            r = attacker.goto(f"http://rebind.test:{port}/api/state")
            assert r.status == 403 and "Host" in r.text()
            # no token, no studio: the public page shell loads, its API calls are refused, and it says why
            fresh = browser.new_context().new_page()
            answers = []
            fresh.on("response", lambda r: answers.append((r.url.split("/api/")[-1], r.status)) if "/api/" in r.url
                     else None)
            r = fresh.goto(server + "/")
            assert r.status == 200
            fresh.wait_for_function("() => document.getElementById('status').textContent.includes('token')",
                                    timeout=10_000)
            assert "open the address snnctl studio printed (http://…/#token=…)" in fresh.inner_text("#status")
            assert answers and all(s == 403 for _, s in answers), answers
            browser.close()
    finally:
        evil_srv.shutdown()
    answered = {u.rsplit("/api/", 1)[-1]: s for u, s in seen if "/api/" in u}
    for path in ("undo", "dofs/RightKnee.z/retrain"):
        assert answered.get(path) in (403, "net::ERR_BLOCKED_BY_RESPONSE.NotSameOrigin"), seen


@pytest.mark.slow
def test_fit_all_dofs_button_shows_progress_and_reconstructs_every_dof(studio_app, server, walk):
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 850})
        page.goto(server + "/#token=" + studio_app.state.token)
        page.wait_for_selector('body[data-ready="1"]', timeout=20_000)
        page.click("#fit-all")
        page.wait_for_selector("#fit-all-progress:not([hidden])", timeout=10_000)
        assert page.inner_text("#fit-all") == "Cancel fit"
        assert "fitting every DOF:" in page.inner_text("#status")
        page.wait_for_function("() => window.studio.fitAll && !window.studio.fitAll.running", timeout=300_000)
        fa = page.evaluate("() => window.studio.fitAll")
        assert fa["stopped"] == "done" and len(fa["fitted"]) + len(fa["skipped"]) == walk.n_dofs
        page.wait_for_function(f"() => window.studio.state.fitted.length === {len(fa['fitted'])}", timeout=10_000)
        assert page.inner_text("#fitted-note").startswith(f"{len(fa['fitted'])}/{walk.n_dofs} DOFs reconstructed")
        assert page.inner_text("#fit-all") == "Fit all DOFs" and page.is_hidden("#fit-all-progress")
        assert f"fitted {len(fa['fitted'])} DOFs" in page.inner_text("#status")
        browser.close()


def test_another_local_server_receives_nothing_of_the_token(walk, engine, tmp_path):
    """The studio's page is opened from its printed address and used (a retrain, both downloads); then the same
    browser visits another server on 127.0.0.1 (other port) and on localhost, from a new tab and from the
    studio's own tab. That server sees no token: not in a cookie, a header, a URL or a Referer, and its page
    cannot read one. The downloads carry the token in a header and name the files after the motion, non-Latin-1
    characters, quotes and semicolons included."""
    import dataclasses
    import http.server

    from snnctl.studio.app import create_app

    name = 'wälk "中"; x=1 <img src=x onerror="window.pwned=1">'
    app = create_app(dataclasses.replace(walk, name=name), engine=engine, controllers_path=tmp_path / "c.json")
    token = app.state.token
    seen = []  # every request the other server received: request line, headers, body

    class Other(http.server.BaseHTTPRequestHandler):
        def _record(self, body=b""):
            seen.append({"line": self.requestline, "headers": dict(self.headers.items()), "body": body.decode()})

        def do_GET(self):
            self._record()
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.send_header("Set-Cookie", "other=1; Path=/")
            self.end_headers()
            # what a hostile local page would look for, reported back to its own server
            self.wfile.write(f"""<html><body><script>
              const report = {{cookie: document.cookie, session: JSON.stringify(sessionStorage),
                               local: JSON.stringify(localStorage), href: location.href,
                               referrer: document.referrer}};
              fetch("{studio}/api/state", {{credentials: "include"}}).catch(() => null).finally(() =>
                fetch("/report", {{method: "POST", body: JSON.stringify(report)}})
                  .then(() => {{ document.title = "reported"; }}));
            </script></body></html>""".encode())

        def do_POST(self):
            self._record(self.rfile.read(int(self.headers.get("Content-Length", 0))))
            self.send_response(204)
            self.end_headers()

        def log_message(self, *a):
            pass

    other = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Other)
    threading.Thread(target=other.serve_forever, daemon=True).start()
    studio_requests = []
    try:
        with _serve(app) as studio, sync_api.sync_playwright() as p:
            Other.studio = studio
            browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
            ctx = browser.new_context(accept_downloads=True)
            page = ctx.new_page()
            page.on("request", lambda r: studio_requests.append((r.url, r.headers)) if r.frame.url.startswith(studio)
                    else None)
            page.goto(f"{studio}/#token={token}")
            page.wait_for_selector('body[data-ready="1"]', timeout=20_000)
            assert "token" not in page.url
            assert page.inner_text("#motion-name").startswith(name)  # shown as text, never as markup
            assert page.evaluate("() => window.pwned === undefined && !document.querySelector('#motion-name img')")
            page.click("#retrain")
            page.wait_for_function("() => window.studio.detail.word !== null && !window.studio.busy", timeout=20_000)
            downloads = {}
            for button, suffix in (("#download", ".controllers.json"), ("#export", ".reconstruction.bvh")):
                with page.expect_download() as dl:
                    page.click(button)
                downloads[suffix] = (dl.value.suggested_filename, Path(dl.value.path()).read_text(encoding="utf-8"))
            assert ctx.cookies() == []  # the studio set none

            for url in (f"http://127.0.0.1:{other.server_port}/tab", f"http://localhost:{other.server_port}/tab"):
                tab = ctx.new_page()
                tab.goto(url)
                tab.wait_for_function("() => document.title === 'reported'", timeout=10_000)
                tab.close()
            # the studio's own tab follows a link to the other server (a Referer would name the studio's page)
            page.evaluate(f"() => {{ location.href = 'http://127.0.0.1:{other.server_port}/from-studio'; }}")
            page.wait_for_function("() => document.title === 'reported'", timeout=10_000)
            # ...and comes back without the fragment: the tab still has its token, in sessionStorage
            page.goto(f"{studio}/")
            page.wait_for_selector('body[data-ready="1"]', timeout=20_000)
            browser.close()
    finally:
        other.shutdown()

    assert len([r for r in seen if r["line"].startswith("GET")]) >= 3 and any("/report" in r["line"] for r in seen)
    for r in seen:
        everything = r["line"] + repr(r["headers"]) + r["body"]
        assert token not in everything, r
        assert "snnctl" not in (r["headers"].get("Cookie", "") + r["headers"].get("Referer", "")), r
    for r in seen:  # the other server's page could read nothing of the studio's
        if "/report" in r["line"]:
            report = json.loads(r["body"])
            assert token not in report["session"] + report["local"] + report["cookie"]
            assert "token" not in report["referrer"] and "token" not in report["href"]
    from_studio = [r for r in seen if "/from-studio" in r["line"]]
    assert from_studio and "Referer" not in from_studio[0]["headers"]  # Referrer-Policy: no-referrer

    # the studio's page sent the token in a header only, never in a URL
    api = [(u, h) for u, h in studio_requests if "/api/" in u]
    assert api and all(h.get("x-snnctl-token") == token for u, h in api), [u for u, h in api]
    assert not [u for u, _ in studio_requests if token in u]

    # both downloads came through fetch with the header, named after the motion (RFC 6266 filename*)
    for suffix, (filename, _) in downloads.items():
        assert filename.startswith("wälk") and "中" in filename and filename.endswith(suffix), filename
    assert json.loads(downloads[".controllers.json"][1])["motion"] == name
    assert downloads[".reconstruction.bvh"][1].startswith("HIERARCHY")


KEY_TIMES = 7  #: keys shared by every DOF (as keyframes are): a pose key at each of these times


@pytest.fixture(scope="module")
def keyed_controllers(tmp_path_factory):
    """A controller for every moving DOF of the walk, fitted through keys at the same times in every DOF."""
    from snnctl.motion.clean import still_dofs
    from snnctl.search.settings import SearchSettings
    from snnctl.sim import DEFAULT_PARAMS
    from snnctl.studio import _motion
    from snnctl.studio import engine as real_engine

    walk = _motion.load_default_motion()
    times = np.linspace(0.0, float(walk.times[-1] - walk.times[0]), KEY_TIMES)
    settings = SearchSettings.preset("refine", limit=40)
    entries = []
    for dof in walk.dof_names:
        if dof in still_dofs(walk):
            continue
        values = _motion.reference_at(walk, dof, times)
        out = real_engine.fit(walk, dof, times, values, settings, params=DEFAULT_PARAMS, seed=0,
                              should_stop=lambda: False)
        entries.append(dict(dof=dof, error=out.error, trigger_times=list(times), trigger_values=list(values),
                            n_evaluated=out.n_evaluated, **out.spec.to_dict()))
    path = tmp_path_factory.mktemp("keyed") / "walk.keyed.controllers.json"
    real_engine.save_session(path, walk, entries, params=DEFAULT_PARAMS)
    return path, [e["dof"] for e in entries]


def _drag_key(page, t, v, t_new, v_new):
    """Drag the plot's key at (t, v) to (t_new, v_new), shift held so its value follows the mouse."""
    a = page.evaluate(f"() => window.studio.plot.clientPoint({t}, {v})")
    b = page.evaluate(f"() => window.studio.plot.clientPoint({t_new}, {v_new})")
    page.keyboard.down("Shift")
    page.mouse.move(a["x"], a["y"])
    page.mouse.down()
    page.mouse.move(b["x"], b["y"], steps=6)
    page.mouse.up()
    page.keyboard.up("Shift")


def _move_and_measure(page, k, dt, dv):
    """Drag key ``k`` of the shown DOF by (dt, dv); wait for the new curve on screen; return what the page saw."""
    d = _detail(page)
    t, v = d["trigger_times"][k], d["trigger_values"][k]
    rev = page.evaluate("() => window.studio.revision")
    _drag_key(page, t, v, t + dt, v + dv)
    page.wait_for_function(f"() => window.studio.lastKeyMove && window.studio.lastKeyMove.revision > {rev}",
                           timeout=10_000)
    return d, _detail(page), page.evaluate("() => window.studio.lastKeyMove")


def _passes_through(d, k):
    """How far the reconstruction is from key ``k`` of ``d``, and the DOF's range."""
    t, v = d["trigger_times"][k], d["trigger_values"][k]
    return abs(float(np.interp(t, d["times"], d["theta"])) - v), float(np.ptp(d["reference"]))


def test_a_moved_key_redraws_the_in_betweens_of_the_whole_character(keyed_controllers, tmp_path):
    """Moving a key re-simulates the fitted controllers through it (no refit): the plot's curve and character B
    show the new in-betweens, for one DOF and, with "move keys in all DOFs", for the whole character at once.
    The page measures the time from the edit to the frame that shows it (printed; validation/bench_studio.py
    records the figures)."""
    from snnctl.studio._motion import load_default_motion
    from snnctl.studio.app import create_app

    path, fitted = keyed_controllers
    walk = load_default_motion()
    app = create_app(walk, controllers=path, controllers_path=tmp_path / "edited.controllers.json")
    errors = []
    with _serve(app) as url, sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 850})
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(url + "/#token=" + app.state.token)
        page.wait_for_selector('body[data-ready="1"]', timeout=20_000)
        # the warm-up's state is on the page until the engine is ready
        page.wait_for_selector('#engine-note[data-state="ready"]', timeout=120_000)
        assert page.inner_text("#engine-note").startswith("engine ready")
        page.click("#play")  # pause: the plot's playhead does not matter, but the figures stay put
        page.click('#joint-tree .joint[data-joint="LeftKnee"]')
        page.wait_for_function("() => window.studio.detail && window.studio.detail.dof === 'LeftKnee.z'")
        angles_before = np.array(page.evaluate("() => window.studio.state.angles"))
        names = list(walk.dof_names)

        # one DOF: its key moved later and up; its curve now passes through the key, the other DOFs stay
        # (in the knee's slow stretch, where the controller can follow the new drive: it is speed-limited)
        before, after, one = _move_and_measure(page, 4, 0.04, 0.2)
        assert one["regenerated"] and one["n_dofs"] == 1
        assert after["trigger_times"][4] > before["trigger_times"][4] + 0.02
        assert after["trigger_values"][4] > before["trigger_values"][4] + 0.1
        miss, span = _passes_through(after, 4)
        old_miss = abs(float(np.interp(after["trigger_times"][4], before["times"], before["theta"]))
                       - after["trigger_values"][4])
        assert miss < 0.1 * span and miss < 0.5 * old_miss, (miss, old_miss, span)
        angles = np.array(page.evaluate("() => window.studio.state.angles"))
        col = names.index("LeftKnee.z")
        assert np.allclose(angles[:, col], after["theta"]) and not np.allclose(angles[:, col], angles_before[:, col])
        others = [names.index(d) for d in names if d != "LeftKnee.z"]
        assert np.allclose(angles[:, others], angles_before[:, others])

        # the whole character: the pose key at that time moves in every fitted DOF (one edit)
        page.check("#keys-all")
        t_key = after["trigger_times"][3]
        before, after, whole = _move_and_measure(page, 3, -0.05, 0.0)
        assert whole["regenerated"] and whole["n_dofs"] == len(fitted)
        state = page.evaluate("() => window.studio.state")
        moved = {s["dof"]: s["trigger_times"][3] for s in state["dofs"] if s["dof"] in fitted}
        assert all(abs(t - (t_key - 0.05)) < 0.02 for t in moved.values()), moved
        angles2 = np.array(state["angles"])
        changed = [d for d in fitted if not np.allclose(angles2[:, names.index(d)], angles[:, names.index(d)])]
        assert changed == fitted  # every fitted DOF's in-betweens were regenerated
        miss, span = _passes_through(after, 3)
        assert miss < 0.1 * span, (miss, span)
        assert page.evaluate("() => window.studio.state.can_undo")
        browser.close()
    assert not errors, errors
    for what, m in (("one DOF", one), (f"whole character ({whole['n_dofs']} DOFs)", whole)):
        print(f"key moved, {what}: answer {m['answer_ms']:.0f} ms (engine {m['server_ms']:.0f} ms), the new curve "
              f"on screen {m['curve_ms']:.0f} ms, character B's new pose on screen {m['ms']:.0f} ms")
