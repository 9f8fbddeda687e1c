"""Peak memory and time of the worst bad inputs: each refused at once, each well under 1 GB.

Each case runs ``python -m snnctl ...`` in a fresh process; its peak resident set size comes from
``os.wait4`` (the kernel's ``ru_maxrss`` of that child alone), its wall time from the clock. The cases are the
largest jobs ``docs/limits.md`` refuses (a 0.7 MB word with 40,000 ff paths and MN[1000], ``simulate --duration
1e9``, a 600 s run of a large word, ``--workers 1000``, a 5000-digit number) and the largest simulation the
limits still accept (a word of 2 x MN[1000] for as many steps as the recording limit allows).

Target: peak < 1 GB in every case; refused cases exit 2.

Run: ``python validation/bench_limits.py [--out DIR] [--quick]``
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import params as P
from snnctl.limits import MAX_RECORD_BYTES, record_bytes

NAME = "bench_limits"
TARGET_PEAK_MB = 1024


def _net(plus, minus):
    return "net theta_d -> theta { bus + { " + plus + " } bus - { " + minus + " } }\n"


def _run(argv, timeout=600):
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "snnctl", *argv], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = t0 + timeout
    while True:
        pid, status, usage = os.wait4(p.pid, os.WNOHANG)
        if pid:
            break
        if time.perf_counter() > deadline:
            p.kill()
            pid, status, usage = os.wait4(p.pid, 0)
            break
        time.sleep(0.01)
    seconds = time.perf_counter() - t0
    err = p.stderr.read().decode(errors="replace").strip().splitlines()
    p.returncode = os.waitstatus_to_exitcode(status)
    return {"exit": p.returncode, "seconds": seconds, "peak_mb": usage.ru_maxrss / 1024,
            "message": err[-1][:200] if err else ""}


def main(argv=None):
    args = P.parse_args(__doc__.splitlines()[0], argv)
    n_big = 2004  # neurons of the accepted worst case: 2 x MN[1000], 2 eN, 2 dN
    steps = MAX_RECORD_BYTES // record_bytes(1, 1, n_big)
    accepted_s = (steps - 1) / 1000
    with tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        (t / "huge.snn").write_text(_net("ff eN => syn " * 20_000 + "MN[1000]", "ff eN => syn " * 20_000 + "MN[1000]"))
        (t / "wide.snn").write_text(_net("ff eN => syn " * 50 + "MN[1000]", "ff eN => syn MN[1000]"))
        (t / "big.snn").write_text(_net("ff eN => syn fb dN => syn MN[1000]", "ff eN => syn fb dN => syn MN[1000]"))
        (t / "small.snn").write_text(_net("ff eN => syn fac MN[15]", "ff eN => syn MN[15]"))
        cases = {
            "parse a 0.7 MB word (40,000 ff paths, MN[1000])": ["parse", str(t / "huge.snn")],
            "draw the 0.7 MB word": ["draw", str(t / "huge.snn"), "-o", str(t / "x.png")],
            "simulate --duration 1e9": ["simulate", str(t / "small.snn"), "--duration", "1e9"],
            "simulate 600 s of a 51-path MN[1000] word": ["simulate", str(t / "wide.snn"), "--duration", "600"],
            "fit --workers 1000": ["fit", "walk", "--workers", "1000", "-o", str(t / "c.json")],
            "fit --limit of 5000 digits": ["fit", "walk", "--limit", "9" * 5000, "-o", str(t / "c.json")],
        }
        if not args.quick:  # the largest run the limits accept, with spikes (the CLI's plot and summary too)
            cases[f"accepted: simulate {accepted_s:.0f} s of 2 x MN[1000] (at the recording limit)"] = [
                "simulate", str(t / "big.snn"), "--duration", f"{accepted_s:g}", "--input", "sine:0.5:1"]
        results = {}
        for name, argv in cases.items():
            results[name] = r = _run(argv)
            print(f"{name}: exit {r['exit']}, {r['seconds']:.2f} s, peak {r['peak_mb']:.0f} MB  {r['message'][:90]}")
    worst = max(r["peak_mb"] for r in results.values())
    table = "\n".join(["| case | exit | time (s) | peak memory (MB) |", "|---|---|---|---|",
                       *[f"| {k} | {r['exit']} | {r['seconds']:.2f} | {r['peak_mb']:.0f} |"
                         for k, r in results.items()]])
    print(table)
    print(f"worst peak {worst:.0f} MB (target < {TARGET_PEAK_MB} MB)")
    P.save_results(args.out, NAME, None, {"cases": results, "worst_peak_mb": worst, "target_peak_mb": TARGET_PEAK_MB,
                                          "met": worst < TARGET_PEAK_MB, "table": table}, args)


if __name__ == "__main__":
    main()
