"""Build snnctl's sdist and wheel, install the wheel as a user would, and use it away from the checkout.

Run by ``.ci/run`` (``python .ci/check_wheel.py``) with the checkout's venv, which has ``build``:

1. ``python -m build`` makes the sdist and the wheel (the wheel from the sdist); its output must hold no
   deprecation or build-backend warning.
2. A fresh venv in a temporary folder outside the repository gets the wheel (``pip install``, its dependencies
   at the versions of ``constraints/pyX.Y.txt``).
3. From another temporary folder, with no node/npm on PATH and no ``SNNCTL_NODE_MODULES``:
   ``snnctl --version``, ``snnctl demo --out ...`` and ``snnctl studio --port 0``, whose printed address is
   used as printed: the page and the three.js module it imports must answer 200.

Prints one line per step and ``N passed, N failed`` at the end; exits 1 if any step failed.
"""

import http.cookiejar
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.parse
import urllib.request
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
WARNING = re.compile(r"deprecat|BuildBackendWarning|SetuptoolsWarning|^\s*warning:", re.IGNORECASE)
results = []


def check(name, ok, detail=""):
    results.append(bool(ok))
    print(f"{'PASS' if ok else 'FAIL'} {name}" + (f": {detail}" if detail else ""), flush=True)
    return ok


def run(cmd, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, **kw)


def path_without_node(venv_bin):
    """PATH with the venv first and without any folder that holds node or npm."""
    keep = [str(venv_bin)]
    for d in os.environ.get("PATH", "").split(os.pathsep):
        if d and not any((Path(d) / exe).exists() for exe in ("node", "npm", "npx")):
            keep.append(d)
    return os.pathsep.join(keep)


def get(opener, url):
    with opener.open(url, timeout=10) as r:
        return r.status, r.headers.get("content-type", ""), r.read()


def check_studio(snnctl, env, cwd):
    proc = subprocess.Popen([snnctl, "studio", "--port", "0"], cwd=cwd, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        url = None
        deadline = time.time() + 60
        while url is None and time.time() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            m = re.search(r"https?://\S+", line)
            url = m.group(0) if m else None
        if not check("snnctl studio prints its address", url, url or proc.stderr.read()[-2000:]):
            return
        opener = urllib.request.build_opener(urllib.request.HTTPCookieProcessor(http.cookiejar.CookieJar()))
        status, ctype, body = get(opener, url)
        check("studio page at the printed address", status == 200 and "html" in ctype and b"importmap" in body,
              f"{status} {ctype}, {len(body)} bytes")
        imports = json.loads(re.search(rb'<script type="importmap">(.*?)</script>', body, re.S).group(1))["imports"]
        query = urllib.parse.urlsplit(url).query
        three = urllib.parse.urljoin(url, imports["three"]) + (f"?{query}" if query else "")
        try:
            status, ctype, body = get(opener, three)
        except urllib.error.HTTPError as exc:
            status, ctype, body = exc.code, "", exc.read()
        check("three.js module", status == 200 and "javascript" in ctype and b"REVISION" in body,
              f"{imports['three']}: {status} {ctype}, {len(body)} bytes")
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()


def main():
    t0 = time.time()
    with tempfile.TemporaryDirectory(prefix="snnctl-wheel-") as tmp:
        tmp = Path(tmp)
        pins = REPO / "constraints" / f"py{sys.version_info[0]}.{sys.version_info[1]}.txt"
        # the build's own isolated environment (setuptools) at the pinned versions too
        # with PYTHONDONTWRITEBYTECODE, as many shells and CI images set it: setuptools' "byte-compiling is
        # disabled" warnings then show
        p = run([sys.executable, "-m", "build", "--outdir", str(tmp / "dist"), str(REPO)],
                env={**os.environ, "PIP_CONSTRAINT": str(pins), "PYTHONDONTWRITEBYTECODE": "1"})
        log = p.stdout + p.stderr
        wheels = sorted((tmp / "dist").glob("snnctl-*.whl"))
        sdists = sorted((tmp / "dist").glob("snnctl-*.tar.gz"))
        if not check("python -m build makes an sdist and a wheel", p.returncode == 0 and wheels and sdists,
                     ", ".join(w.name for w in wheels + sdists) or log[-3000:]):
            return 1
        warnings = [ln.strip() for ln in log.splitlines() if WARNING.search(ln)]
        check("python -m build prints no warning", not warnings, "; ".join(warnings[:5]))

        venv = tmp / "venv"
        p = run([sys.executable, "-m", "venv", str(venv)])
        bin_ = venv / ("Scripts" if os.name == "nt" else "bin")
        # at the pinned versions of the checkout's toolchain (constraints/), so tomorrow's verdict is today's
        p = p if p.returncode else run([str(bin_ / "python"), "-m", "pip", "install", "--quiet", "-c", str(pins),
                                        str(wheels[0])])
        if not check("pip install the wheel into a fresh venv", p.returncode == 0,
                     wheels[0].name if p.returncode == 0 else p.stderr[-3000:]):
            return 1

        work = tmp / "work"
        work.mkdir()
        env = {k: v for k, v in os.environ.items() if k not in ("SNNCTL_NODE_MODULES", "PYTHONPATH", "VIRTUAL_ENV")}
        env.update(PATH=path_without_node(bin_), MPLBACKEND="Agg")
        check("no node/npm on PATH", not any(shutil.which(x, path=env["PATH"]) for x in ("node", "npm")))
        snnctl = str(bin_ / "snnctl")

        p = run([snnctl, "--version"], cwd=work, env=env)
        version = re.search(r'__version__ = "(.*)"', (REPO / "snnctl" / "_version.py").read_text()).group(1)
        check("snnctl --version", p.returncode == 0 and version in p.stdout + p.stderr, (p.stdout + p.stderr).strip())

        p = run([bin_ / "python", "-c", "import snnctl.studio.assets as a; print(a.find_node_modules())"],
                cwd=work, env=env)
        found = p.stdout.strip()
        check("three.js found inside the installed package", p.returncode == 0 and str(venv) in found
              and not found.startswith(str(REPO)), found or p.stderr[-2000:])

        p = run([snnctl, "demo", "--out", str(work / "out"), "--workers", "1"], cwd=work, env=env, timeout=900)
        files = sorted(f.name for f in (work / "out").glob("*")) if (work / "out").is_dir() else []
        check("snnctl demo --out", p.returncode == 0 and "walk_controllers.json" in files
              and "walk_reconstructed.bvh" in files, ", ".join(files) or p.stderr[-3000:])
        report = work / "out" / "report_walk" / "report.md"
        link = re.search(r"file://\S+?motion\.md", report.read_text(encoding="utf-8")) if report.is_file() else None
        guide = Path(urllib.parse.unquote(urllib.parse.urlparse(link.group(0)).path)) if link else None
        check("the report links the motion guide shipped in the wheel", guide is not None and guide.is_file()
              and str(venv) in str(guide) and "## Realism" in guide.read_text(encoding="utf-8"),
              str(guide) if guide else "no file:// link to motion.md in report_walk/report.md")

        check_studio(snnctl, env, work)
    passed, failed = sum(results), len(results) - sum(results)
    print(f"wheel check: {time.time() - t0:.0f} s")
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
