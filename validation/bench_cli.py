"""The command against the engine: ``snnctl`` end to end, side by side with the same work done in process.

Measured in one run on this machine; every figure is the median of ``--repeats`` runs, each a fresh process
(after one untimed run that fills numba's cache and the file system's), and every command's baseline is
measured in the same run:

* ``python -c pass``: the interpreter's own start, the floor of any command;
* ``snnctl --version`` and ``snnctl --help``;
* ``snnctl reconstruct C.json CLIP -o out.bvh`` of the 8-s, 71-DOF CMU excerpt (``data/cmu_01_01_test.bvh``),
  with controllers fitted for it once per run (seed 0, default search) into a temporary folder; and the same
  with ``--report DIR``. Baseline: the same reconstruction in this process, warm (``reconstruct(report=False)``
  and the BVH written), and the simulation alone (all DOFs in one batch, compiled once);
* ``snnctl fit CLIP1 --dofs DOF -o C1.json --workers 1`` of a 1-s excerpt (the first 120 frames of the same
  take), each from no controller file. Baseline: the same fit in this process, warm (``fit_character``);
* the profile of a cold ``snnctl reconstruct``: the wall time of each phase in a fresh process — the command
  line, the layers' imports, numba's import, numba's context (its typing and lowering registries, built once
  per process before anything can be loaded; it imports scipy.linalg for BLAS), the compiled loop loaded from
  numba's cache, reading, reconstructing and writing.

Targets: reconstruct <= 1 s wall, with --report <= 3 s; --version <= 0.5 s; the 1-s DOF fit <= 1 s.

Run: ``python validation/bench_cli.py [--out DIR] [--quick] [--repeats N]``
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import params as P
from snnctl.motion import read_bvh
from snnctl.motion.load import save_motion
from snnctl.search import Execution, fit_character, reconstruct

NAME = "bench_cli"
CLIP = P.HERE / "data" / "cmu_01_01_test.bvh"
#: The DOF of the 1-s fit: a hip that moves in the first second, with exact triggers.
FIT_DOF = "LeftUpLeg.x"
#: ``--quick``: the DOFs fitted for the reconstruction (the full run fits every DOF that moves).
QUICK_DOFS = ("LeftUpLeg.x", "RightUpLeg.x", "LeftLeg.x", "RightLeg.x", "Spine.x", "Head.y")
TARGETS = {"reconstruct": 1.0, "reconstruct_report": 3.0, "version": 0.5, "fit_one_dof": 1.0}

# One cold `snnctl reconstruct`, phase by phase, in the order the command meets them (the child prints JSON).
_PHASES = r"""
import json, sys, time
marks = [("start", time.perf_counter())]
def mark(name):
    marks.append((name, time.perf_counter()))
import numpy
mark("numpy")
import snnctl.cli
args = snnctl.cli.build_parser("reconstruct", lazy=True).parse_args(
    ["reconstruct", sys.argv[1], sys.argv[2], "-o", sys.argv[3]])
mark("command line (snnctl.cli, its reconstruct module)")
from snnctl.search import load_controllers, reconstruct
from snnctl.motion.load import save_motion
from snnctl.cli.motion import load_motion_file
mark("layers: search, motion, network, lang, sim (networkx, lark, scipy.ndimage)")
import snnctl.sim.kernel as K
mark("numba import")
K._compiled.targetctx.refresh()
mark("numba context (registries; scipy.linalg)")
K.ensure_compiled()
mark("compiled loop loaded from numba's cache")
cs = load_controllers(args.controllers)
mark("read the controller file")
motion = load_motion_file(args.motion)
mark("read the motion (BVH)")
rec, report = reconstruct(cs, motion, report=False)
mark("reconstruct (every DOF: words, graphs, tasks, simulation)")
save_motion(rec, args.output)
mark("write the BVH")
st = K._compiled.stats
print(json.dumps({"phases": [(n, b - a) for (_, a), (n, b) in zip(marks, marks[1:])],
                  "cache_hits": sum(st.cache_hits.values()), "cache_misses": sum(st.cache_misses.values())}))
"""


def _env():
    """The environment of every child: this checkout first on the path (as the tests run it)."""
    return dict(os.environ, PYTHONPATH=os.pathsep.join([str(P.HERE.parent), os.environ.get("PYTHONPATH", "")]))


def _wall(cmd, cwd, before=None):
    """Wall time of one run of ``cmd`` (a fresh process); ``before`` runs first, untimed."""
    if before is not None:
        before()
    t0 = time.perf_counter()
    p = subprocess.run(cmd, cwd=cwd, env=_env(), capture_output=True, text=True, timeout=600)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} exited with {p.returncode}: {p.stderr[-2000:]}")
    return wall


def _median_wall(cmd, cwd, repeats, before=None):
    _wall(cmd, cwd, before)  # untimed: fills numba's cache and the file system's
    runs = [_wall(cmd, cwd, before) for _ in range(repeats)]
    return {"median": statistics.median(runs), "runs": runs}


def _median_in_process(fn, repeats):
    fn()  # untimed: the graph caches and the compiled loop
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - t0)
    return {"median": statistics.median(runs), "runs": runs}


def _excerpt(src, dst, frames):
    """The first ``frames`` frames of the BVH ``src``: its header and frame lines verbatim, the count changed."""
    lines = Path(src).read_text().splitlines()
    at = next(i for i, line in enumerate(lines) if line.startswith("Frames:"))
    Path(dst).write_text("\n".join([*lines[:at], f"Frames: {frames}", lines[at + 1],
                                    *lines[at + 2:at + 2 + frames]]) + "\n")


def _simulation_alone(cs, motion):
    """A function that runs the reconstruction's simulation alone: every DOF in one batch, compiled once."""
    import numpy as np

    from snnctl.lang import parse_word
    from snnctl.motion.clean import still_dofs
    from snnctl.motion.triggers import Triggers
    from snnctl.network import word_to_graph
    from snnctl.search.task import make_task
    from snnctl.sim import simulate
    from snnctl.sim.reference import compile_batch

    still, params = still_dofs(motion), cs.model_params()
    tasks, graphs = [], []
    for d, e in cs.entries.items():
        if d in still:
            continue
        tr = Triggers(np.array(e.trigger_times) + motion.times[0], np.array(e.trigger_values),
                      np.full(len(e.trigger_times), -1))
        tasks.append(make_task(motion, d, params=params, triggers=tr, scale=e.scale, drive=e.drive, lead=e.lead,
                               ease=e.ease))
        graphs.append(word_to_graph(parse_word(e.word), seed=e.seed, gain=e.gain, speed=e.speed, scale=e.scale))
    batch = compile_batch(graphs, params)
    target = np.vstack([t.target for t in tasks])
    theta0 = np.array([t.reference[0] for t in tasks])
    return lambda: simulate(batch, target, theta0=theta0, params=params, spikes=False)


def main(argv=None):
    args = P.parse_args(__doc__.splitlines()[0], argv,
                        extra=lambda p: p.add_argument("--repeats", type=int, default=None,
                                                       help="runs per figure (default 7; 2 with --quick)"))
    repeats = args.repeats or (2 if args.quick else 7)
    load_before = os.getloadavg()
    py = sys.executable
    snnctl_cmd = [py, "-m", "snnctl.cli"]
    with tempfile.TemporaryDirectory(prefix="bench_cli_") as tmp:
        tmp = Path(tmp)
        motion = read_bvh(CLIP)
        controllers = tmp / "C.json"
        dofs = list(QUICK_DOFS) if args.quick else None
        t0 = time.perf_counter()
        cs = fit_character(motion, dofs=dofs, seed=P.SEED, out=controllers,
                           execution=Execution(workers=args.workers, progress=False))
        fit_s = time.perf_counter() - t0
        n_dofs = sum(1 for d in cs.entries)
        print(f"fitted {n_dofs} DOFs of {motion.name} ({motion.duration:.2f} s) in {fit_s:.1f} s "
              f"({args.workers} workers); repeats {repeats}")
        clip1 = tmp / "clip1s.bvh"
        _excerpt(CLIP, clip1, 120)
        one = tmp / "C1.json"

        def no_file():
            one.unlink(missing_ok=True)

        cli = {
            "python_pass": _median_wall([py, "-c", "pass"], tmp, repeats),
            "version": _median_wall([*snnctl_cmd, "--version"], tmp, repeats),
            "help": _median_wall([*snnctl_cmd, "--help"], tmp, repeats),
            "reconstruct": _median_wall([*snnctl_cmd, "reconstruct", controllers, CLIP, "-o", tmp / "out.bvh"], tmp,
                                        repeats),
            "reconstruct_report": _median_wall([*snnctl_cmd, "reconstruct", controllers, CLIP, "-o", tmp / "r.bvh",
                                                "--report", tmp / "report"], tmp, repeats),
            "fit_one_dof": _median_wall([*snnctl_cmd, "fit", clip1, "--dofs", FIT_DOF, "-o", one, "--workers", "1",
                                         "--no-progress"], tmp, repeats, before=no_file),
        }
        phases = []
        for _ in range(repeats):
            p = subprocess.run([py, "-c", _PHASES, str(controllers), str(CLIP), str(tmp / "phases.bvh")], cwd=tmp,
                               env=_env(), capture_output=True, text=True, timeout=600)
            if p.returncode != 0:
                raise RuntimeError(p.stderr[-2000:])
            phases.append(json.loads(p.stdout.splitlines()[-1]))
        profile = {name: statistics.median(run["phases"][i][1] for run in phases)
                   for i, (name, _) in enumerate(phases[0]["phases"])}

        # the same work in this process, warm
        def rec_in_process():
            rec, _ = reconstruct(cs, motion, report=False)
            save_motion(rec, tmp / "in_process.bvh")

        clip1_motion = read_bvh(clip1)

        def fit_in_process():
            no_file()
            fit_character(clip1_motion, dofs=[FIT_DOF], seed=P.SEED, out=one,
                          execution=Execution(workers=1, progress=False))

        engine = {"reconstruct": _median_in_process(rec_in_process, repeats),
                  "simulation": _median_in_process(_simulation_alone(cs, motion), repeats),
                  "fit_one_dof": _median_in_process(fit_in_process, repeats)}
        same_bvh = (tmp / "out.bvh").read_bytes() == (tmp / "in_process.bvh").read_bytes()
        n_reconstructed = len(reconstruct(cs, motion, report=False)[1]["dofs"])
    load_after = os.getloadavg()

    base = cli["python_pass"]["median"]
    ratios = {
        "reconstruct_vs_in_process": cli["reconstruct"]["median"] / engine["reconstruct"]["median"],
        "reconstruct_vs_simulation": cli["reconstruct"]["median"] / engine["simulation"]["median"],
        "reconstruct_per_second_of_motion": cli["reconstruct"]["median"] / motion.duration,
        "report_vs_no_report": cli["reconstruct_report"]["median"] / cli["reconstruct"]["median"],
        "version_vs_python": cli["version"]["median"] / base,
        "fit_one_dof_vs_in_process": cli["fit_one_dof"]["median"] / engine["fit_one_dof"]["median"],
    }
    holds = {k: cli[k]["median"] <= limit for k, limit in TARGETS.items()}
    print(f"machine load (1-min average) {load_before[0]:.2f} before, {load_after[0]:.2f} after, on "
          f"{os.cpu_count()} cores; {motion.name}: {n_reconstructed} DOFs reconstructed, {motion.duration:.2f} s")
    print(f"{'command (median wall of ' + str(repeats) + ')':<48} {'wall':>9} {'target':>8}")
    for key, label in (("python_pass", "python -c pass"), ("version", "snnctl --version"),
                       ("help", "snnctl --help"), ("reconstruct", "snnctl reconstruct (no report)"),
                       ("reconstruct_report", "snnctl reconstruct --report"),
                       ("fit_one_dof", f"snnctl fit 1-s clip --dofs {FIT_DOF}")):
        target = f"<= {TARGETS[key]:g} s" if key in TARGETS else ""
        mark = ("" if key not in holds else " ok" if holds[key] else " MISSED")
        print(f"{label:<48} {cli[key]['median']:8.3f}s {target:>8}{mark}")
    print(f"{'in process, warm: reconstruct(report=False) + BVH':<48} {engine['reconstruct']['median']:8.3f}s")
    print(f"{'in process, warm: the simulation alone':<48} {engine['simulation']['median']:8.3f}s")
    print(f"{'in process, warm: fit of the 1-s DOF':<48} {engine['fit_one_dof']['median']:8.3f}s")
    print(f"ratios: command/in process {ratios['reconstruct_vs_in_process']:.1f}x, command/simulation "
          f"{ratios['reconstruct_vs_simulation']:.1f}x, {ratios['reconstruct_per_second_of_motion']:.3f} s per s of "
          f"motion, --report/none {ratios['report_vs_no_report']:.2f}x, --version/python "
          f"{ratios['version_vs_python']:.1f}x, fit command/in process {ratios['fit_one_dof_vs_in_process']:.1f}x; "
          f"the command's BVH is the in-process one: {same_bvh}")
    print(f"profile of a cold snnctl reconstruct (median of {repeats}; numba cache hits "
          f"{phases[0]['cache_hits']}, misses {phases[0]['cache_misses']}):")
    for name, seconds in profile.items():
        print(f"  {name:<66} {1e3 * seconds:7.1f} ms")
    print(f"  {'total (after the interpreter started)':<66} {1e3 * sum(profile.values()):7.1f} ms")
    data = {"inputs": {"clip": P._repo_relative(CLIP), "duration_s": motion.duration, "fps": motion.fps,
                       "dofs_reconstructed": n_reconstructed, "controllers_fitted_s": fit_s,
                       "fit_clip": "first 120 frames of the same file (0.99 s)", "fit_dof": FIT_DOF,
                       "repeats": repeats},
            "load_1min_before": load_before[0], "load_1min_after": load_after[0],
            "cli_s": cli, "in_process_s": engine, "ratios": ratios, "targets_s": TARGETS, "holds": holds,
            "profile_cold_reconstruct_s": profile, "numba_cache": {k: phases[0][k] for k in ("cache_hits",
                                                                                           "cache_misses")},
            "same_bvh": same_bvh}
    P.save_results(args.out, NAME, None, data, args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
