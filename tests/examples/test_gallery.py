"""Every script of the ``examples/`` gallery runs to completion, writing only into its output folder."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SCRIPTS = sorted(EXAMPLES.glob("[0-9][0-9]_*.py"))
TIMEOUT_S = 180  # each runs in seconds alone; the slack is for a loaded 2-core machine


def test_gallery_is_complete():
    assert len(SCRIPTS) >= 8
    listed = (EXAMPLES / "README.md").read_text()
    for s in SCRIPTS:
        assert s.name in listed, f"{s.name} is not listed in examples/README.md"


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.stem for s in SCRIPTS])
def test_example_runs(script, tmp_path):
    doc = script.read_text().split('"""')[1].strip().splitlines()
    assert doc and doc[0].strip() and set(doc[1].strip()) == {"="}, "title docstring (sphinx-gallery style)"
    env = dict(os.environ, SNNCTL_EXAMPLES_OUT=str(tmp_path / "out"), MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
    before = {p for p in EXAMPLES.rglob("*") if "__pycache__" not in p.parts}
    # run as `python script.py` would (as __main__, its folder on sys.path), then count the figures it left
    # open: sphinx-gallery shows those under the example's code
    runner = ("import runpy, sys; import matplotlib.pyplot as plt; sys.path.insert(0, sys.argv[2]); "
              "runpy.run_path(sys.argv[1], run_name='__main__'); print('\\nfigures:', len(plt.get_fignums()))")
    p = subprocess.run([sys.executable, "-c", runner, str(script), str(EXAMPLES)], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=TIMEOUT_S)
    assert p.returncode == 0, f"{script.name} failed:\n{p.stdout[-2000:]}\n{p.stderr[-3000:]}"
    body, _, figures = p.stdout.rpartition("\nfigures:")
    assert body.strip(), f"{script.name} printed nothing"
    assert int(figures) >= 1, f"{script.name} draws no figure for the gallery"
    after = {p for p in EXAMPLES.rglob("*") if "__pycache__" not in p.parts}
    assert after == before, f"{script.name} wrote into the repository: {sorted(map(str, after - before))}"
