"""The compiled loop is loaded from numba's on-disk cache, in the cache folder snnctl chooses, never compiled twice."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

_PROBE = ("import json\n{first}import snnctl.sim.kernel as K\n{run}"
          "st = K._compiled.stats\n"
          "print(json.dumps({{'path': st.cache_path, 'hits': sum(st.cache_hits.values()), "
          "'misses': sum(st.cache_misses.values())}}))")


def _probe(env, *, first="", run=""):
    p = subprocess.run([sys.executable, "-c", _PROBE.format(first=first, run=run)], capture_output=True, text=True,
                       timeout=600, env=env)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.splitlines()[-1])


@pytest.mark.parametrize("first", ["", "import numba\n"], ids=["kernel first", "numba imported first"])
def test_the_cache_goes_to_snnctls_cache_folder(tmp_path, first):
    # numba reads NUMBA_CACHE_DIR when it is imported: imported before snnctl's kernel, it must still use
    # snnctl's folder, not a __pycache__ beside the installed source
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    out = _probe(env, first=first)
    assert Path(out["path"]).is_relative_to(tmp_path / "snnctl" / "numba")


def test_a_second_process_loads_the_loop_instead_of_compiling():
    env = dict(os.environ)
    _probe(env, run="K.ensure_compiled()\n")  # compiles it if this machine's cache does not hold it yet
    out = _probe(env, run="K.ensure_compiled()\n")
    assert out["hits"] >= 1 and out["misses"] == 0
