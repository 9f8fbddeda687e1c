"""End to end in headless Chromium: load the studio, select a joint, add a trigger, retrain, see the change.

Needs Debian's ``chromium`` at /usr/bin/chromium and playwright-python (CI installs both). Without the
browser the test is skipped with a loud reason; it never silently passes.
"""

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

if not CHROMIUM.exists():
    pytest.skip("!!! BROWSER TEST SKIPPED: /usr/bin/chromium is missing (apt-get install chromium); the studio's "
                "end-to-end test did NOT run !!!", allow_module_level=True)
sync_api = pytest.importorskip("playwright.sync_api", reason="playwright (python) is not installed")


@pytest.fixture
def server(walk, engine, tmp_path):
    import uvicorn

    from snnctl.studio.app import create_app

    app = create_app(walk, engine=engine, controllers_path=tmp_path / "walk.controllers.json")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    srv = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    th = threading.Thread(target=srv.run, daemon=True)
    th.start()
    for _ in range(200):
        if srv.started:
            break
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}"
    srv.should_exit = True
    th.join(10)


def _detail(page):
    return page.evaluate("() => window.studio.detail")


def test_select_joint_add_trigger_retrain(server, tmp_path):
    shots = tmp_path / "screenshots"
    shots.mkdir()
    requests, errors = [], []
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 850})
        page.on("request", lambda r: requests.append(r.url))
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(server + "/")
        page.wait_for_selector('body[data-ready="1"]', timeout=20_000)
        page.screenshot(path=str(shots / "1-loaded.png"))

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
        rec_before = page.evaluate("() => window.studio.state.angles.map(r => r[window.studio.motion.dof_names.indexOf('LeftKnee.z')])")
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
        rec_after = page.evaluate("() => window.studio.state.angles.map(r => r[window.studio.motion.dof_names.indexOf('LeftKnee.z')])")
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
    if os.environ.get("SNNCTL_UPDATE_SCREENSHOT"):  # refresh the README's picture on request only
        shutil.copyfile(shots / "3-retrained.png", DOCS_SHOT)
    print("screenshots in", shots)
