"""``snnctl studio``: arguments, errors, and a real start on a free port."""

import subprocess
import sys
import time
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
])
def test_bad_arguments_exit_2(argv, message, capsys):
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_starts_and_prints_its_address(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "snnctl", "studio", "--port", "0"], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        assert line.startswith("snnctl studio: walk at http://127.0.0.1:"), (line, proc.stderr.read() if proc.poll() else "")
        url = line.split(" at ")[1].split()[0]
        deadline = time.time() + 10
        while True:
            try:
                with urllib.request.urlopen(url + "api/health", timeout=2) as r:
                    assert b'"motion":"walk"' in r.read()
                break
            except OSError:
                if time.time() > deadline:
                    raise
                time.sleep(0.2)
        assert "walk.controllers.json" in proc.stdout.readline()
    finally:
        proc.terminate()
        proc.wait(10)
