"""``snnctl studio``: arguments, errors, and a real start on a free port."""

import subprocess
import sys
import time
import urllib.error
import urllib.request

import pytest

from snnctl.cli import main
from snnctl.errors import InputFileNotFoundError
from snnctl.studio.app import find_node_modules


def test_help_lists_options(capsys):
    with pytest.raises(SystemExit):
        main(["studio", "--help"])
    out = capsys.readouterr().out
    for opt in ("--controllers", "--host", "--port", "MOTION"):
        assert opt in out.replace("motion", "MOTION")


def test_missing_three_js_says_run_npm_install(tmp_path, monkeypatch):
    monkeypatch.delenv("SNNCTL_NODE_MODULES", raising=False)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputFileNotFoundError, match="npm install"):
        find_node_modules(start=tmp_path)


def test_found_from_the_checkout():
    nm = find_node_modules()
    assert (nm / "three" / "build" / "three.module.js").is_file()


@pytest.mark.parametrize("argv,message", [
    (["studio", "no-such-file.bvh"], "no-such-file.bvh: no such file"),
    (["studio", "--port", "70000"], "--port 70000"),
    (["studio", "--max-retrains", "0"], "--max-retrains 0"),
    (["studio", "--host", "0.0.0.0", "--no-token"], "--host 0.0.0.0 makes the studio reachable from other machines "
                                                    "and requires the token"),
])
def test_bad_arguments_exit_2(argv, message, capsys):
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def _start(cwd, *args):
    proc = subprocess.Popen([sys.executable, "-m", "snnctl", "studio", "--port", "0", *args], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    assert line.startswith("snnctl studio: walk at http://127.0.0.1:"), (
        line, proc.stderr.read() if proc.poll() else "")
    return proc, line.split(" at ")[1].split()[0]


def _get(url, headers=None):
    deadline = time.time() + 10
    while True:
        try:
            with urllib.request.urlopen(urllib.request.Request(url, headers=headers or {}), timeout=2) as r:
                return r.read()
        except urllib.error.HTTPError:
            raise
        except OSError:
            if time.time() > deadline:
                raise
            time.sleep(0.2)


def test_starts_and_prints_its_address_with_a_token(tmp_path):
    """The token is in the address's fragment, which no browser sends to a server; the API takes it in a header."""
    proc, url = _start(tmp_path)
    try:
        base, _, fragment = url.partition("#")
        assert base.endswith("/") and "?" not in base
        assert fragment.startswith("token=") and len(fragment) > 30
        token = fragment[len("token="):]
        assert b"importmap" in _get(base)  # the page shell, without the token
        assert b'"motion":"walk"' in _get(base + "api/health", {"X-Snnctl-Token": token})
        for query in ("", "?token=" + token):
            with pytest.raises(urllib.error.HTTPError) as e:
                _get(base + "api/health" + query)
            assert e.value.code == 403
        with pytest.raises(urllib.error.HTTPError) as e:
            _get(base + "api/health", {"X-Snnctl-Token": token, "Host": "evil.example"})
        assert e.value.code == 403
        assert "walk.controllers.json" in proc.stdout.readline()
    finally:
        proc.terminate()
        proc.wait(10)


def test_starts_from_the_demo_controllers_and_says_so(tmp_path):
    """`make demo` writes out/walk_controllers.json; a plain `snnctl studio` in that folder starts from it."""
    from snnctl.search import load_controllers
    from snnctl.studio import engine
    from snnctl.studio._motion import load_default_motion

    walk = load_default_motion()
    (tmp_path / "out").mkdir()
    entries = [dict(dof="RightKnee.z", genome=(0, 0, 0, 0, 0, 10, 10), word=None, error=0.1,
                    trigger_times=[0.0, walk.duration], trigger_values=[0.0, 0.0], seed=0, n_evaluated=1)]
    from snnctl.lang import format_word, genome_to_word
    from snnctl.sim import DEFAULT_PARAMS

    entries[0]["word"] = format_word(genome_to_word(entries[0]["genome"]))
    engine.save_session(tmp_path / "out" / "walk_controllers.json", walk, entries, params=DEFAULT_PARAMS)
    assert list(load_controllers(tmp_path / "out" / "walk_controllers.json").entries) == ["RightKnee.z"]
    proc, url = _start(tmp_path)
    try:
        note = proc.stdout.readline()
        assert "started from out/walk_controllers.json (written by `make demo`): 1 controllers" in note, note
        assert "Save writes walk.controllers.json" in note
        base, _, fragment = url.partition("#token=")
        assert b'"fitted":["RightKnee.z"]' in _get(base + "api/state", {"X-Snnctl-Token": fragment})
    finally:
        proc.terminate()
        proc.wait(10)


@pytest.mark.parametrize("field,value", [("seed", "zero"), ("word", 7), ("triggers", [1, 2])])
def test_controller_file_with_a_wrong_type_exits_2(tmp_path, capsys, field, value):
    import json

    from snnctl.lang import format_word, genome_to_word
    from snnctl.sim import DEFAULT_PARAMS
    from snnctl.studio import engine
    from snnctl.studio._motion import load_default_motion

    walk = load_default_motion()
    path = tmp_path / "c.json"
    engine.save_session(path, walk, [dict(dof="RightKnee.z", genome=(0, 0, 0, 0, 0, 10, 10),
                                          word=format_word(genome_to_word((0, 0, 0, 0, 0, 10, 10))), error=0.1,
                                          trigger_times=[0.0, walk.duration], trigger_values=[0.0, 0.0], seed=0,
                                          n_evaluated=1)], params=DEFAULT_PARAMS)
    doc = json.loads(path.read_text())
    doc["dofs"]["RightKnee.z"][field] = value
    path.write_text(json.dumps(doc))
    before = path.read_bytes()
    assert main(["studio", "--controllers", str(path), "--port", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("snnctl studio: error:") and "c.json" in err and "Traceback" not in err
    assert path.read_bytes() == before


@pytest.mark.parametrize("name,content,message", [
    ("cut.bvh", b"HIERARCHY\nROOT x\n{\nOFFSET 0 0\n", "cut.bvh:4: expected OFFSET of 'x', found end of file"),
    ("wide.bvh", b"\xff\xfe\x00H", "wide.bvh:1: the file is UTF-16 text; save it as UTF-8"),
    ("clip.txt", b'{"Frames": [[1e400]]}', "clip.txt: frame 0: expected a list of 44 numbers"),
])
def test_a_malformed_motion_exits_2_with_one_line(tmp_path, capsys, name, content, message):
    (tmp_path / name).write_bytes(content)
    assert main(["studio", str(tmp_path / name), "--port", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("snnctl studio: error: ") and message in err and err.count("\n") == 1, err
