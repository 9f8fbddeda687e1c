"""A hostile probe of the studio's API, kept as a catalogue: what a user or a hostile local page can send
(unusual names, huge or deeply nested JSON, wrong types, NaN and Infinity, out-of-range values, malformed
uploads, concurrent requests) ends in a 4xx with the message listed here, never a 5xx, and changes nothing.
Download names go through RFC 6266 (an ASCII ``filename=`` and a UTF-8 ``filename*=``)."""

import dataclasses
import json
import re
import threading
from urllib.parse import unquote

import pytest

from conftest import authed
from snnctl.studio.app import create_app
from snnctl.studio.routes import MAX_FILENAME_CHARS

DOF = "RightKnee.z"
END = 1.266616
JSON = {"content-type": "application/json"}
WORD = "net theta_d -> theta { bus + { ff eN => syn MN[10] } bus - { ff eN => syn MN[10] } }"

# (method, url, request keywords, status, a part of the message it must give)
CATALOGUE = [
    # JSON the reader gives up on
    ("post", "/api/session/load", {"content": b"[" * 100_000 + b"]" * 100_000, "headers": JSON}, 400,
     "invalid request: the JSON body is nested too deeply"),
    ("put", f"/api/dofs/{DOF}/triggers", {"content": b'{"times":' + b"[" * 50_000 + b"]" * 50_000 + b"}",
                                          "headers": JSON}, 400, "invalid request: the JSON body is nested too deeply"),
    ("put", f"/api/dofs/{DOF}/triggers", {"content": b'{"times": [' + b"9" * 5000 + b"]}", "headers": JSON}, 400,
     "invalid request: the JSON body has a number of too many digits"),
    ("put", f"/api/dofs/{DOF}/word", {"content": b'{"text": "\xff"}', "headers": JSON}, 400,
     "invalid request: the JSON body is not UTF-8 text"),
    ("put", f"/api/dofs/{DOF}/triggers", {"content": b"{not json", "headers": JSON}, 422, "JSON decode error"),
    ("put", f"/api/dofs/{DOF}/triggers", {"json": {"times": [0.0] * 200_000}}, 422,
     "times: List should have at most 2000 items"),
    # NaN, Infinity, numbers out of range
    ("put", f"/api/dofs/{DOF}/triggers", {"content": b'{"times": [0, NaN, 1.266616]}', "headers": JSON}, 422,
     "times.1: Input should be a finite number"),
    ("put", f"/api/dofs/{DOF}/triggers", {"content": b'{"times": [0, Infinity]}', "headers": JSON}, 422,
     "times.1: Input should be a finite number"),
    ("put", f"/api/dofs/{DOF}/triggers", {"content": b'{"times": [0, 1e400]}', "headers": JSON}, 422,
     "times.1: Input should be a finite number"),
    ("put", f"/api/dofs/{DOF}/triggers", {"content": b'{"times": [0, 1.266616], "values": [-Infinity, 0]}',
                                          "headers": JSON}, 422, "values.0: Input should be a finite number"),
    ("put", f"/api/dofs/{DOF}/triggers", {"json": {"times": [0, END], "values": [1e308, -1e308]}}, 422,
     "values.0: Input should be less than or equal to 1000; values.1: Input should be greater than or equal to -1000"),
    ("put", f"/api/dofs/{DOF}/triggers", {"json": {"times": [0, END], "values": [0, 1000.001]}}, 422,
     "values.1: Input should be less than or equal to 1000"),
    ("put", f"/api/dofs/{DOF}/triggers", {"json": {"times": [0, 1e308, END]}}, 422,
     "RightKnee.z: trigger time 1e+308 s is outside the clip [0, 1.26662] s"),
    ("post", f"/api/dofs/{DOF}/retrain", {"content": b'{"eps": NaN}', "headers": JSON}, 422,
     "eps: Input should be a finite number"),
    ("post", f"/api/dofs/{DOF}/retrain", {"json": {"eps": 1.5}}, 422, "eps: Input should be less than or equal to 1"),
    ("post", f"/api/dofs/{DOF}/retrain", {"json": {"seconds": 0}}, 422, "seconds: Input should be greater than 0"),
    ("post", f"/api/dofs/{DOF}/retrain", {"json": {"seconds": 61}}, 422,
     "seconds: Input should be less than or equal to 60"),
    ("post", f"/api/dofs/{DOF}/retrain", {"json": {"seed": 10**30}}, 422,
     "seed: Input should be less than or equal to 2147483647"),
    ("post", f"/api/dofs/{DOF}/retrain", {"json": {"limit": 271}}, 422,
     "limit: Input should be less than or equal to 270"),
    ("post", "/api/fit-all", {"json": {"seed": -1}}, 422, "seed: Input should be greater than or equal to 0"),
    # wrong types: nothing is coerced
    ("post", f"/api/dofs/{DOF}/retrain", {"json": {"seed": "1"}}, 422, "seed: Input should be a valid integer"),
    ("post", f"/api/dofs/{DOF}/retrain", {"json": {"limit": True}}, 422, "limit: Input should be a valid integer"),
    ("post", f"/api/dofs/{DOF}/retrain", {"json": {"limit": 3.0}}, 422, "limit: Input should be a valid integer"),
    ("post", f"/api/dofs/{DOF}/retrain", {"json": [1]}, 422, "body: Input should be a valid dictionary"),
    ("post", "/api/fit-all", {"json": "x"}, 422, "body: Input should be a valid dictionary"),
    ("put", f"/api/dofs/{DOF}/triggers", {"json": {"times": [True, END]}}, 422,
     "times.0: Input should be a valid number"),
    ("put", f"/api/dofs/{DOF}/triggers", {"json": {"times": ["0", END]}}, 422,
     "times.0: Input should be a valid number"),
    ("put", f"/api/dofs/{DOF}/triggers", {"json": {"times": {"a": 1}}}, 422, "times: Input should be a valid list"),
    ("put", f"/api/dofs/{DOF}/triggers", {"json": {"times": [0, END], "values": [1, 2, 3]}}, 422,
     "values has 3 entries but times has 2; give one value per time"),
    ("put", f"/api/dofs/{DOF}/word", {"json": {"text": None}}, 422, "text: Input should be a valid string"),
    ("put", f"/api/dofs/{DOF}/word", {"json": {"text": 5}}, 422, "text: Input should be a valid string"),
    ("put", f"/api/dofs/{DOF}/word", {"content": b'{"text": "\\ud800"}', "headers": JSON}, 422,
     "text: Input should be a valid string"),
    ("post", "/api/session/save-as", {"json": {"name": 5}}, 422, "name: Input should be a valid string"),
    ("post", "/api/session/save-as", {"json": {"name": "ok.json", "overwrite": "yes"}}, 422,
     "overwrite: Input should be a valid boolean"),
    ("post", "/api/session/save-as", {"json": {"name": "ok.json", "overwrite": 1}}, 422,
     "overwrite: Input should be a valid boolean"),
    ("post", "/api/session/save-as", {"json": {}}, 422, "name: Field required"),
    ("post", "/api/session/load", {"json": "x"}, 422, "body: Input should be a valid dictionary"),
    ("post", "/api/session/load", {"content": b"", "headers": JSON}, 422, "body: Field required"),
    ("post", "/api/session/load", {"content": b"{}", "headers": {"content-type": "text/plain"}}, 422,
     "body: Input should be a valid dictionary"),
    # unusual names: unicode, control characters, very long
    ("get", "/api/dofs/%E4%B8%AD", {}, 404, "motion 'walk' has no DOF '中'"),
    ("get", "/api/dofs/%F0%9F%98%80", {}, 404, "motion 'walk' has no DOF '😀'"),
    ("get", "/api/dofs/a%0D%0Ab", {}, 404, "motion 'walk' has no DOF 'a\\r\\nb'"),
    ("get", "/api/dofs/a%00b", {}, 404, "motion 'walk' has no DOF 'a\\x00b'"),
    ("get", "/api/dofs/%FF%FE", {}, 404, "has no DOF"),
    ("get", "/api/dofs/rightknee.z", {}, 404, "close matches: RightKnee.z"),
    ("get", "/api/dofs/" + "x" * 201, {}, 422, "dof: String should have at most 200 characters"),
    ("put", f"/api/dofs/{DOF}/word", {"json": {"text": "\u202e\u0000\n" * 100}}, 422, "<word of RightKnee.z>:1:1:"),
    ("put", f"/api/dofs/{DOF}/word", {"json": {"text": "net theta_d -> theta {" + "(" * 5000}}, 422,
     "a Net has exactly two buses"),
    ("put", f"/api/dofs/{DOF}/word", {"json": {"text": "x" * 20_001}}, 422, "text: String should have at most 20000"),
    ("post", "/api/session/save-as", {"json": {"name": "wälk.json"}}, 422,
     "name: save as 'wälk.json': give a plain file name ending in .json, at most 125 characters (letters, digits, "
     "'.', '_', '-'; no folders)"),
    ("post", "/api/session/save-as", {"json": {"name": "a\r\nb.json"}}, 422, "save as 'a\\r\\nb.json': give a plain"),
    ("post", "/api/session/save-as", {"json": {"name": "a..b.json"}}, 422, "save as 'a..b.json': give a plain"),
    ("post", "/api/session/save-as", {"json": {"name": "x" * 122 + ".json"}}, 422, "at most 125 characters"),
    ("post", "/api/session/save-as", {"json": {"name": "x" * 300 + ".json"}}, 422,
     "name: String should have at most 200 characters"),
    ("post", "/api/session/load?name=" + "x" * 151, {"json": {}}, 422,
     "name: String should have at most 150 characters"),
    # routes and methods that do not exist
    ("get", "/api/nope", {}, 404, "Not Found"),
    ("delete", "/api/state", {}, 405, "Method Not Allowed"),
    ("patch", f"/api/dofs/{DOF}/triggers", {"json": {}}, 405, "Method Not Allowed"),
]


def _snapshot(app):
    st = app.state.studio
    return st.revision, len(st.undo_stack), dict(st.generation), dict(st.dofs), st.params, st.save_path


@pytest.mark.parametrize("method,url,kw,status,message", CATALOGUE,
                         ids=[f"{i}-{c[0]} {c[1][:40]}" for i, c in enumerate(CATALOGUE)])
def test_hostile_request_gets_a_4xx_with_its_message_and_changes_nothing(fake_client, tmp_path, method, url, kw,
                                                                         status, message):
    before = _snapshot(fake_client.app)
    r = getattr(fake_client, method)(url, **kw)
    assert r.status_code == status, r.text[:500]
    detail = r.json()["detail"]
    assert message in detail, detail[:500]
    assert "Traceback" not in r.text and "/tmp/" not in detail
    assert _snapshot(fake_client.app) == before
    assert list(tmp_path.iterdir()) == []  # nothing written


# ------------------------------------------------------------------------------ malformed controller uploads

def _doc(client):
    assert client.post(f"/api/dofs/{DOF}/retrain", json={"limit": 3}).status_code == 200
    doc = client.get("/api/session/controllers.json").json()
    assert client.post("/api/undo").status_code == 200  # back to an unfitted session
    return doc


def _set(doc, path, value):
    node = doc
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return doc


TRIG = ("dofs", DOF, "triggers")
UPLOADS = [
    (TRIG + ("values", 0), 1e308, "walk.json", "controller for RightKnee.z: triggers: RightKnee.z: trigger value "
     "1e+308 rad is out of range; values are angles from -1000 to 1000 rad"),
    (TRIG, {"times": [i * END / 2500 for i in range(2501)], "values": [0.0] * 2501}, "walk.json",
     "controller for RightKnee.z: triggers: RightKnee.z: give 1 to 2000 trigger times, got 2501"),
    (TRIG, {"times": [0.0, 5.0], "values": [0.0, 0.0]}, "walk.json",
     "RightKnee.z: trigger time 5 s is outside the clip [0, 1.26662] s"),
    (TRIG + ("values", 1), "NaN", "walk.json", "walk.json (upload): dofs['RightKnee.z'].triggers"),
    (("dofs", DOF, "word"), "net theta_d -> theta {", "walk.json", "walk.json (upload): dofs['RightKnee.z'].word:1:22"),
    (("format",), "other", "walk.json", "walk.json (upload): not a snnctl controller file"),
    (("format",), "other", None, "the uploaded controller file: not a snnctl controller file"),
    (("format",), "other", "my\nfile\u202e.json", "my?file?.json (upload): not a snnctl controller file"),
    (("dofs", "Tail\x00.z"), {}, "walk.json", "walk.json (upload): dofs['Tail\\x00.z']"),
]


@pytest.mark.parametrize("path,value,name,message", UPLOADS, ids=[f"{i}-{u[0][-1]}" for i, u in enumerate(UPLOADS)])
def test_malformed_upload_names_the_upload_and_changes_nothing(client, path, value, name, message):
    doc = _set(_doc(client), path, value)
    before = _snapshot(client.app)
    body = json.dumps(doc).replace('"NaN"', "NaN").encode()
    r = client.post("/api/session/load", params={} if name is None else {"name": name}, content=body, headers=JSON)
    assert 400 <= r.status_code < 500, r.text[:500]
    detail = r.json()["detail"]
    assert message in detail, detail
    assert "/tmp" not in detail and "snnctl-studio-" not in detail and "upload.controllers.json" not in detail
    assert _snapshot(client.app) == before


def test_a_refused_upload_leaves_the_sessions_model_parameters(client):
    """An upload with other model parameters whose entries are then refused leaves no trace, dt included."""
    doc = _doc(client)
    doc["dt"] = doc["params"]["dt"] = 0.002
    doc["dofs"][DOF]["triggers"]["values"][0] = 5000.0
    r = client.post("/api/session/load", params={"name": "fast.json"}, json=doc)
    assert r.status_code == 422 and "trigger value 5000 rad is out of range" in r.json()["detail"]
    assert client.get("/api/state").json()["dt"] == 0.001


# ------------------------------------------------------------------------------ download names (RFC 6266)

DISPOSITION = re.compile(r"attachment; filename=\"([A-Za-z0-9._-]+)\"; filename\*=UTF-8''([A-Za-z0-9._~%-]+)")
NAMES = [
    ("wälk", "wälk"),
    ("走る中", "走る中"),
    ("a\r\nSet-Cookie: x=1", "a__Set-Cookie: x=1"),
    ('a"; filename=evil.exe', 'a"; filename=evil.exe'),
    ("x;y=z", "x;y=z"),
    ("../../etc/passwd", "_.._etc_passwd"),
    ("\u202etxt.exe", "_txt.exe"),
    ("a\x00b\tc", "a_b_c"),
    ("", "motion"),
    ("...", "motion"),
]


@pytest.mark.parametrize("name,shown", NAMES + [("中" * 3000, None)], ids=lambda v: repr(v)[:20])
def test_downloads_name_any_motion_by_rfc_6266(walk, fake, name, shown):
    app = create_app(dataclasses.replace(walk, name=name), engine=fake, warm_up=False)
    with authed(app) as c:
        for url, suffix in (("/api/session/controllers.json", ".controllers.json"),
                            ("/api/export.bvh", ".reconstruction.bvh")):
            r = c.get(url)
            assert r.status_code == 200, r.text
            value = r.headers["content-disposition"]
            value.encode("ascii")  # nothing unencoded reaches the header
            m = DISPOSITION.fullmatch(value)
            assert m, value
            filename = unquote(m.group(2), errors="strict")
            assert filename.endswith(suffix) and len(filename) <= MAX_FILENAME_CHARS
            if shown is None:  # a very long name: shortened to fit
                assert filename == "中" * (MAX_FILENAME_CHARS - len(suffix)) + suffix
            else:
                assert filename == shown + suffix
            assert m.group(1).endswith(suffix) and len(m.group(1)) == len(filename)


# ------------------------------------------------------------------------------ concurrent requests

def test_concurrent_mixed_requests_never_fail_and_lose_nothing(fake_client, fake, tmp_path):
    """Edits, retrains, undos, saves, uploads and reads at once: only 200, 409 (superseded, nothing to undo,
    exists) or 429 (busy); afterwards the state is whole and saves a file that loads with what it shows."""
    fake.fit_delay = 0.01
    d = fake_client.get(f"/api/dofs/{DOF}").json()
    upload = {"format": "fake-controllers", "motion": "walk", "duration": d["times"][-1], "dt": 0.001, "entries": {}}
    requests = [
        ("put", f"/api/dofs/{DOF}/triggers", {"json": {"times": sorted(d["trigger_times"] + [0.3])}}),
        ("put", f"/api/dofs/{DOF}/word", {"json": {"text": WORD}}),
        ("post", f"/api/dofs/{DOF}/retrain", {"json": {}}),
        ("post", "/api/dofs/LeftKnee.z/retrain", {"json": {}}),
        ("post", "/api/undo", {}),
        ("post", "/api/session/save", {}),
        ("post", "/api/session/save-as", {"json": {"name": "same.json", "overwrite": True}}),
        ("post", "/api/session/load", {"json": upload}),
        ("get", "/api/state", {}),
        ("get", "/api/session/controllers.json", {}),
    ]
    answers, lock = [], threading.Lock()

    def worker(i):
        for k in range(6):
            method, url, kw = requests[(i + k) % len(requests)]
            r = getattr(fake_client, method)(url, **kw)
            with lock:
                answers.append((method, url, r.status_code, r.text[:200]))

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(10)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert len(answers) == 60
    assert {s for _, _, s, _ in answers} <= {200, 409, 429}, [a for a in answers if a[2] not in (200, 409, 429)]
    for _, _, s, text in answers:
        if s != 200:
            assert json.loads(text)["detail"]
    state = fake_client.get("/api/state").json()
    r = fake_client.post("/api/session/save")
    assert r.status_code == 200, r.text
    saved = json.loads(open(r.json()["path"], encoding="utf-8").read())
    assert sorted(saved["entries"]) == sorted(state["fitted"])
    assert fake_client.get("/api/session/controllers.json").json() == saved
