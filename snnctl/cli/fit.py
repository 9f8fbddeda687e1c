"""``snnctl fit``, ``snnctl reconstruct`` and ``snnctl demo``: whole characters."""

from __future__ import annotations

import time
from pathlib import Path

from snnctl.cli._common import BACKENDS_HELP, command_help, load_motion_arg, print_json

__all__ = ["register"]


def _dofs_arg(text):
    return None if text is None else [d.strip() for d in text.split(",") if d.strip()]


def _trigger_args(p):
    p.add_argument("--triggers", choices=("exact", "robust", "auto"), default="auto",
                   help="trigger detector per DOF: exact (Algorithm 1), robust (noisy mocap) or auto (chosen from "
                   "each track's noise level; default)")
    p.add_argument("--drop-rest-frames", action="store_true",
                   help="drop rest (all-zero T-pose) frames at the start of the motion")


def _motion(args):
    """The motion of ``args``; its leading rest frames dropped, or reported with a warning."""
    import warnings

    from snnctl.errors import MotionWarning
    from snnctl.motion.clean import drop_rest_frames, rest_frames

    motion = load_motion_arg(args.motion, args.units, args.strict)
    k = rest_frames(motion)
    if k and args.drop_rest_frames:
        print(f"dropped {k} rest frame(s) at the start of {motion.name}")
        return drop_rest_frames(motion)
    if k:
        warnings.warn(MotionWarning(f"{args.motion}: the first {k} frame(s) are a rest (T-pose) frame that the "
                                    "motion jumps out of; kept (pass --drop-rest-frames to drop them)"))
    return motion


def register(sub):
    f = sub.add_parser("fit", help="fit one controller per DOF of a motion (Algorithm 2)", **command_help(
        "Fit one controller per DOF of a motion: find its trigger points (Algorithm 1), then search the genome\n"
        "whose network best follows the DOF between them (Algorithm 2). The controller file is written after\n"
        "each DOF, so an interrupted fit resumes where it stopped.",
        "snnctl fit walk -o walk.json                       # every DOF of the bundled walk",
        "snnctl fit walk -o knees.json --dofs RightKnee.z,LeftKnee.z --workers 2",
        "snnctl fit clip.bvh -o clip.json --scheduler tcp://127.0.0.1:8786   # on a Dask cluster",
        "snnctl fit angles.csv --units deg -o angles.json",
        "snnctl fit walk -o walk_paper.json --search paper   # the paper's Algorithm 2, as printed"))
    f.add_argument("motion", help="motion file (.bvh, DeepMimic .txt/.json, .csv table) or a bundled clip name "
                                    "(snnctl motion info --list)")
    f.add_argument("-o", "--output", required=True, help="controller file to write (resumes if it exists)")
    f.add_argument("--dofs", help="comma-separated DOFs to fit (default: every rotation DOF)")
    f.add_argument("--backend", default="reference", help=BACKENDS_HELP)
    g = f.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, help="worker processes on this machine (default: CPU count)")
    g.add_argument("--scheduler", help="address of a Dask scheduler, e.g. tcp://127.0.0.1:8786")
    f.add_argument("--seed", type=int, default=0, help="seed of the motor weights (default 0)")
    f.add_argument("--search", default="refine", choices=("refine", "paper"),
                   help="refine (default): range-normalised units, a search that refines by single-value changes, "
                        "then the continuous genes (gain, speed); paper: Algorithm 2 as printed (eps 0.08, 270 "
                        "genomes, 180 offspring, radians)")
    f.add_argument("--eps", type=float, default=None,
                   help="stop a DOF's search at this ERR (default: the search's, refine 0, paper 0.08)")
    f.add_argument("--limit", type=int, default=None, help="genomes evaluated per DOF at most (default 270)")
    f.add_argument("--neighbourhood", default=None,
                   help="offspring of a genome: paper (180, the paper's count), single (17, one gene changed at a "
                        "time) or refine (paper first, single after; the refine search's default)")
    f.add_argument("--no-tune", dest="tune", action="store_false", default=None,
                   help="keep the continuous genes neutral (gain 1, speed 1)")
    f.add_argument("--velocity-weight", type=float, default=0.0, metavar="W",
                   help="fit on ERR + W x velocity error (see docs/motion.md, Realism); default 0: ERR only")
    f.add_argument("--units", help="angle units of a CSV joint-angle table: deg or rad (required for .csv)")
    f.add_argument("--strict", action="store_true", help="refuse motion files with quirks (default: warn)")
    _trigger_args(f)
    f.add_argument("--no-progress", action="store_true", help="no progress bar")
    f.set_defaults(func=_fit)

    r = sub.add_parser("reconstruct", help="drive fitted controllers with a motion's triggers; write BVH or glTF",
                       **command_help(
        "Drive fitted controllers with the trigger points of a motion (the fitted one, or another with the\n"
        "same DOFs: transfer, §4.3-4.4) and write the reconstruction as BVH; with --report, per-DOF ERR next\n"
        "to cubic, PCHIP and linear interpolation, as JSON, Markdown and plots.",
        "snnctl reconstruct walk.json walk -o walk_reconstructed.bvh",
        "snnctl reconstruct walk.json turn_left0 -o turn_left0.bvh --report report/",
        "snnctl reconstruct walk.json run -o run.bvh --json --backend brian2"))
    r.add_argument("controllers", help="controller file from 'snnctl fit'")
    r.add_argument("motion", help="motion to reconstruct (the fitted one, or another with the same DOFs): "
                                  "a file or a bundled clip name")
    r.add_argument("-o", "--output", required=True, help="motion file to write: .bvh, .glb or .gltf")
    r.add_argument("--report", help="folder for the report (JSON, Markdown, plots)")
    r.add_argument("--backend", default="reference", help=BACKENDS_HELP)
    r.add_argument("--units", help="angle units of a CSV joint-angle table: deg or rad (required for .csv)")
    r.add_argument("--strict", action="store_true", help="refuse motion files with quirks (default: warn)")
    _trigger_args(r)
    r.add_argument("--json", action="store_true", help="print the report numbers as JSON")
    r.set_defaults(func=_reconstruct)

    d = sub.add_parser("demo", help="the main job: fit the bundled walk, reconstruct it and a variant",
                       **command_help(
        "Fit every DOF of the bundled walk, reconstruct the walk and a turning walk (turn_left0) with the\n"
        "controllers, and write OUT/walk_controllers.json, OUT/*_reconstructed.bvh and OUT/report_*/.\n"
        "`snnctl studio --controllers OUT/walk_controllers.json` then opens the result.",
        "snnctl demo",
        "snnctl demo --out results --workers 2"))
    d.add_argument("--out", default="out", help="output folder (default out/)")
    d.add_argument("--workers", type=int, help="worker processes (default: CPU count)")
    d.set_defaults(func=_demo)


def _fit(args):
    from snnctl.motion.realism import PositionVelocityError, smoothing_for_fps
    from snnctl.search import fit_character
    from snnctl.sim import get_backend

    get_backend(args.backend)
    objective = PositionVelocityError(args.velocity_weight)  # checks W before the motion is read
    motion = _motion(args)
    if objective.velocity_weight > 0:
        objective = PositionVelocityError(args.velocity_weight, smoothing=smoothing_for_fps(motion.fps))
    t0 = time.perf_counter()
    cs = fit_character(motion, dofs=_dofs_arg(args.dofs), backend=args.backend, workers=args.workers,
                       scheduler=args.scheduler, search=args.search, eps=args.eps, limit=args.limit,
                       neighbourhood=args.neighbourhood, tune=args.tune, seed=args.seed, out=args.output,
                       progress=not args.no_progress, trigger_mode=args.triggers,
                       error=objective if objective.velocity_weight > 0 else None)
    errs = [e.error for e in cs.entries.values()]
    print(f"fitted {len(errs)} DOFs of {motion.name} in {time.perf_counter() - t0:.1f} s; mean ERR "
          f"{sum(errs) / max(len(errs), 1):.4f}; wrote {args.output}")
    for dof, why in cs.skipped.items():
        print(f"  skipped {dof}: {why}")
    if args.triggers == "auto" and cs.entries:
        from snnctl.motion import choose_trigger_mode

        modes = {d: choose_trigger_mode(motion.times, motion.dof(d)) for d in cs.entries}
        robust = sorted(d for d, m in modes.items() if m == "robust")
        print(f"  triggers (auto): exact on {len(modes) - len(robust)} DOFs, robust on {len(robust)}"
              + (f" ({', '.join(robust)})" if robust else ""))
    return 0


def _reconstruct(args):
    from snnctl.motion.load import save_motion
    from snnctl.search import format_table, load_controllers, reconstruct, summary_line, write_report
    from snnctl.sim import get_backend

    get_backend(args.backend)
    if Path(args.output).suffix.lower() not in (".bvh", ".glb", ".gltf"):
        save_motion(None, args.output)  # refuses the extension before any work
    cs = load_controllers(args.controllers)
    motion = _motion(args)
    rec, report = reconstruct(cs, motion, backend=args.backend, trigger_mode=args.triggers)
    save_motion(rec, args.output)
    if args.report:
        write_report(report, args.report)
    if args.json:
        print_json({k: v for k, v in report.items() if k != "tracks"})
        return 0
    print(format_table(report))
    print(summary_line(report))
    print(f"wrote {args.output}" + (f" and the report in {args.report}/" if args.report else ""))
    return 0


def _demo(args):
    from snnctl.motion import load_bundled, write_bvh
    from snnctl.search import fit_character, reconstruct, summary_line, write_report

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    walk = load_bundled("walk")
    ctl = out / "walk_controllers.json"
    # the demo owns this file: fit afresh, so a file left by another snnctl version or settings never blocks it
    ctl.unlink(missing_ok=True)
    t0 = time.perf_counter()
    cs = fit_character(walk, workers=args.workers, out=ctl)
    print(f"fitted {len(cs.entries)} DOFs of the bundled walk in {time.perf_counter() - t0:.1f} s -> {ctl}")
    for name, motion in (("walk", walk), ("turn_left0", load_bundled("turn_left0"))):
        rec, report = reconstruct(cs, motion)
        write_bvh(rec, out / f"{name}_reconstructed.bvh")
        write_report(report, out / f"report_{name}")
        print(summary_line(report))
        print(f"  wrote {out / f'{name}_reconstructed.bvh'} and {out / f'report_{name}'}/")
    return 0
