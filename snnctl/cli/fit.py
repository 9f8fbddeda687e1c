"""``snnctl fit``, ``snnctl reconstruct`` and ``snnctl demo``: whole characters."""

from __future__ import annotations

import time
from pathlib import Path

from snnctl.cli._common import load_motion_arg, print_json

__all__ = ["register"]


def _dofs_arg(text):
    return None if text is None else [d.strip() for d in text.split(",") if d.strip()]


def register(sub):
    f = sub.add_parser("fit", help="fit one controller per DOF of a motion (Algorithm 2)")
    f.add_argument("motion", help="motion file (BVH, DeepMimic, CSV) or bundled clip name")
    f.add_argument("-o", "--output", required=True, help="controller file to write (resumes if it exists)")
    f.add_argument("--dofs", help="comma-separated DOFs to fit (default: every rotation DOF)")
    f.add_argument("--backend", default="reference", help="simulator: reference (default) or brian2")
    g = f.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, help="worker processes on this machine (default: CPU count)")
    g.add_argument("--scheduler", help="address of a Dask scheduler, e.g. tcp://127.0.0.1:8786")
    f.add_argument("--seed", type=int, default=0, help="seed of the motor weights (default 0)")
    f.add_argument("--eps", type=float, default=0.08, help="stop a DOF's search at this ERR (default 0.08)")
    f.add_argument("--limit", type=int, default=270, help="genomes evaluated per DOF at most (default 270)")
    f.add_argument("--neighbourhood", default="paper", help="paper (180 offspring, default) or single (17)")
    f.add_argument("--velocity-weight", type=float, default=0.0, metavar="W",
                   help="fit on ERR + W x velocity error (see docs/motion.md, Realism); default 0: ERR only")
    f.add_argument("--units", help="deg or rad, for CSV joint-angle tables")
    f.add_argument("--no-progress", action="store_true", help="no progress bar")
    f.set_defaults(func=_fit)

    r = sub.add_parser("reconstruct", help="drive fitted controllers with a motion's triggers; write BVH")
    r.add_argument("controllers", help="controller file from 'snnctl fit'")
    r.add_argument("motion", help="motion to reconstruct (the fitted one, or another with the same DOFs)")
    r.add_argument("-o", "--output", required=True, help="BVH file to write")
    r.add_argument("--report", help="folder for the report (JSON, Markdown, plots)")
    r.add_argument("--backend", default="reference", help="simulator: reference (default) or brian2")
    r.add_argument("--units", help="deg or rad, for CSV joint-angle tables")
    r.add_argument("--json", action="store_true", help="print the report numbers as JSON")
    r.set_defaults(func=_reconstruct)

    d = sub.add_parser("demo", help="the main job: fit the bundled walk, reconstruct it and a variant")
    d.add_argument("--out", default="out", help="output folder (default out/)")
    d.add_argument("--workers", type=int, help="worker processes (default: CPU count)")
    d.set_defaults(func=_demo)


def _fit(args):
    from snnctl.motion.realism import PositionVelocityError, smoothing_for_fps
    from snnctl.search import fit_character
    from snnctl.sim import get_backend

    get_backend(args.backend)
    objective = PositionVelocityError(args.velocity_weight)  # checks W before the motion is read
    motion = load_motion_arg(args.motion, args.units)
    if objective.velocity_weight > 0:
        objective = PositionVelocityError(args.velocity_weight, smoothing=smoothing_for_fps(motion.fps))
    t0 = time.perf_counter()
    cs = fit_character(motion, dofs=_dofs_arg(args.dofs), backend=args.backend, workers=args.workers,
                       scheduler=args.scheduler, eps=args.eps, limit=args.limit, neighbourhood=args.neighbourhood,
                       seed=args.seed, out=args.output, progress=not args.no_progress,
                       error=objective if objective.velocity_weight > 0 else None)
    errs = [e.error for e in cs.entries.values()]
    print(f"fitted {len(errs)} DOFs of {motion.name} in {time.perf_counter() - t0:.1f} s; mean ERR "
          f"{sum(errs) / max(len(errs), 1):.4f}; wrote {args.output}")
    for dof, why in cs.skipped.items():
        print(f"  skipped {dof}: {why}")
    return 0


def _reconstruct(args):
    from snnctl.motion import write_bvh
    from snnctl.search import format_table, load_controllers, reconstruct, summary_line, write_report
    from snnctl.sim import get_backend

    get_backend(args.backend)
    cs = load_controllers(args.controllers)
    motion = load_motion_arg(args.motion, args.units)
    rec, report = reconstruct(cs, motion, backend=args.backend)
    write_bvh(rec, args.output)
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
