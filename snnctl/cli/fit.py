"""``snnctl fit``, ``snnctl reconstruct`` and ``snnctl demo``: whole characters.

``snnctl fit`` takes one motion (a file or a bundled clip) and writes one controller file, or a folder or glob
of motion files and writes one controller file per clip into the ``-o`` folder (``NAME.json`` for
``NAME.bvh``), with one progress bar over all DOFs; a second run resumes every clip where it stopped.
"""

from __future__ import annotations

import argparse
import glob
import time
from pathlib import Path
from typing import Any

from snnctl._io import check_input_file, check_writable_folder, make_output_folder, same_file
from snnctl.cli._common import (
    BACKENDS_HELP,
    check_output,
    command_help,
    finite_float_arg,
    int_arg,
    positive_float_arg,
    positive_int_arg,
    print_json,
    seed_arg,
)
from snnctl.cli.motion import (
    add_length_unit_option,
    check_length_unit,
    load_motion_file,
    motion_input_paths,
    printable_name,
)
from snnctl.errors import InputFileNotFoundError, OutputFileError, ParameterError, SearchError
from snnctl.limits import cpu_count

__all__ = ["register"]


def _dofs_arg(text):
    """The DOFs of ``--dofs`` (each once, in the given order), or ``None`` for every DOF."""
    if text is None:
        return None
    dofs = list(dict.fromkeys(d.strip() for d in text.split(",") if d.strip()))
    if not dofs:
        raise SearchError(f"--dofs {text!r} names no DOF; give comma-separated DOF names, e.g. RightKnee.z,LeftKnee.z "
                          "(snnctl motion info lists them)")
    return dofs


def _trigger_args(p):
    p.add_argument("--triggers", choices=("exact", "robust", "auto"), default="auto",
                   help="trigger detector per DOF: exact (Algorithm 1), robust (noisy mocap) or auto (chosen from "
                   "each track's noise level; default)")
    p.add_argument("--drop-rest-frames", action="store_true",
                   help="drop rest (all-zero T-pose) frames at the start of the motion")


def _motion(args, name=None):
    """The motion ``name`` (default ``args.motion``); its leading rest frames dropped, or reported with a warning."""
    import warnings

    from snnctl.errors import MotionWarning
    from snnctl.motion.clean import drop_rest_frames, rest_frames

    name = args.motion if name is None else name
    motion = load_motion_file(name, args.units, args.strict)
    k = rest_frames(motion)
    if k and args.drop_rest_frames:
        print(f"dropped {k} rest frame(s) at the start of {motion.name}")
        return drop_rest_frames(motion)
    if k:
        warnings.warn(MotionWarning(f"{name}: the first {k} frame(s) are a rest (T-pose) frame that the "
                                    "motion jumps out of; kept (pass --drop-rest-frames to drop them)"))
    return motion


def register(sub: Any) -> None:
    """Add the ``fit``, ``reconstruct`` and ``demo`` commands to ``sub`` (the sub-parsers of ``snnctl``).

    Examples
    --------
    >>> import argparse
    >>> sub = argparse.ArgumentParser(prog="snnctl").add_subparsers(dest="command")
    >>> register(sub)
    >>> sorted(sub.choices)
    ['demo', 'fit', 'reconstruct']
    >>> args = sub.choices["fit"].parse_args(["walk", "-o", "walk.json", "--dofs", "RightKnee.z"])
    >>> args.motion, args.output, args.dofs
    (['walk'], 'walk.json', 'RightKnee.z')

    A bad option is refused before any work:

    >>> import contextlib, sys
    >>> from snnctl.cli import main
    >>> with contextlib.redirect_stderr(sys.stdout):
    ...     main(["fit", "walk", "-o", "walk.json", "--dofs", ","])
    snnctl fit: error: --dofs ',' names no DOF; give comma-separated DOF names, e.g. RightKnee.z,LeftKnee.z (snnctl ...
    2
    """
    f = sub.add_parser("fit", help="fit one controller per DOF of a motion (Algorithm 2)", **command_help(
        "Fit one controller per DOF of a motion: find its trigger points (Algorithm 1), then search the genome\n"
        "whose network best follows the DOF between them (Algorithm 2). The controller file is written after\n"
        "each DOF, so an interrupted fit resumes where it stopped.",
        "snnctl fit walk -o walk.json                       # every DOF of the bundled walk",
        "snnctl fit walk -o knees.json --dofs RightKnee.z,LeftKnee.z --workers 2",
        "snnctl fit clip.bvh -o clip.json --scheduler tcp://127.0.0.1:8786   # on a Dask cluster",
        "snnctl fit angles.csv --units deg -o angles.json",
        "snnctl fit walk -o walk_paper.json --search paper   # the paper's Algorithm 2, as printed",
        "snnctl fit walk turn_left0 turn_right0 -o walk_family.json   # one controller set for a family",
        "snnctl fit 'clips/*.bvh' -o controllers/          # every clip into a folder, resumable"))
    f.add_argument("motion", nargs="+",
                   help="motion file (.bvh, .glb/.gltf, DeepMimic .txt/.json, .csv table) or a bundled clip name "
                        "(snnctl motion info --list); several motions fit one controller per DOF that serves all "
                        "of them (a family); a folder or glob of motion files fits each into the -o folder")
    f.add_argument("-o", "--output", required=True,
                   help="controller file to write (resumes if it exists); a folder for a folder or glob")
    f.add_argument("--dofs", help="comma-separated DOFs to fit (default: every rotation DOF)")
    f.add_argument("--backend", default="reference", help=BACKENDS_HELP)
    g = f.add_mutually_exclusive_group()
    g.add_argument("--workers", type=positive_int_arg,
                   help="worker processes on this machine, at most the CPU count (default: CPU count)")
    g.add_argument("--scheduler", help="address of a Dask scheduler, e.g. tcp://127.0.0.1:8786")
    f.add_argument("--scheduler-timeout", type=positive_float_arg, default=10.0, metavar="S",
                   help="seconds to wait for the Dask scheduler to answer (connection and first reply; default 10)")
    f.add_argument("--seed", type=seed_arg, default=0, help="seed of the motor weights (default 0)")
    f.add_argument("--search", default="refine", choices=("refine", "paper"),
                   help="refine (default): range-normalised units, a search that refines by single-value changes, "
                        "then the continuous genes (gain, speed); paper: Algorithm 2 as printed (eps 0.08, 270 "
                        "genomes, 180 offspring, radians)")
    f.add_argument("--eps", type=finite_float_arg, default=None,
                   help="stop a DOF's search at this ERR (default: the search's, refine 0, paper 0.08)")
    f.add_argument("--limit", type=int_arg, default=None, help="genomes evaluated per DOF at most (default 270)")
    f.add_argument("--neighbourhood", default=None,
                   help="offspring of a genome: paper (180, the paper's count), single (17, one gene changed at a "
                        "time) or refine (paper first, single after; the refine search's default)")
    f.add_argument("--drive", choices=("ease", "pchip", "linear", "staircase"), default=None,
                   help="the signal the controllers follow, made from the trigger points: ease (the refine "
                        "search's default: an interpolant whose tangents are fitted on each DOF's motion), "
                        "pchip or linear interpolant, or staircase (Algorithm 1 as printed; the paper search's)")
    f.add_argument("--ease", type=_ease_arg, default=None, metavar="EASE",
                   help="the ease drive's tangents: own (default: each DOF's pair, fitted on its motion), directional "
                        "(each DOF's pair for rising segments and one for falling: lower ERR, but the drive alone "
                        "then does about as well as the SNN), coarticulated (a pair per direction and "
                        "two gains: the neighbouring segment's speed carries across each key), shared (one pair for "
                        "the whole character), M_OUT,M_IN (two numbers from 0 to 3, e.g. 0,0 for smoothstep) or four "
                        "(the rising segments' pair, then the falling segments')")
    f.add_argument("--lead", type=finite_float_arg, default=None, metavar="S",
                   help="read the drive S seconds ahead, 0 to 0.5 (default: refine 0.03, paper 0)")
    f.add_argument("--no-screen", dest="screen", action="store_false", default=None,
                   help="score every candidate on the whole clip (default: clips of 12 s or more rank the genomes on "
                        "short windows first, then tune the finalists on the whole clip)")
    f.add_argument("--no-tune", dest="tune", action="store_false", default=None,
                   help="keep the continuous genes neutral (gain 1, speed 1)")
    f.add_argument("--velocity-weight", type=finite_float_arg, default=0.0, metavar="W",
                   help="fit on ERR + W x velocity error (see docs/motion.md, Realism); default 0: ERR only")
    f.add_argument("--units", choices=("deg", "rad"),
                   help="angle units of a CSV joint-angle table: deg or rad (required for .csv)")
    f.add_argument("--strict", action="store_true", help="refuse motion files with quirks (default: warn)")
    _trigger_args(f)
    f.add_argument("--no-progress", action="store_true", help="no progress bar")
    f.set_defaults(func=_fit, interrupted="interrupted; resume with the same command")

    r = sub.add_parser("reconstruct", help="drive fitted controllers with a motion's triggers; write BVH or glTF",
                       **command_help(
        "Drive fitted controllers with the trigger points of a motion (the fitted one, or another with the\n"
        "same DOFs: transfer, §4.3-4.4) and write the reconstruction as BVH or glTF, with its trigger points\n"
        "and the controller file's path in NAME.keys.json beside it (the Blender add-on's keys); with --report,\n"
        "per-DOF ERR next to cubic, PCHIP and linear interpolation, as JSON, Markdown and plots.",
        "snnctl reconstruct walk.json walk -o walk_reconstructed.bvh",
        "snnctl reconstruct walk.json turn_left0 -o turn_left0.bvh --report report/",
        "snnctl reconstruct walk.json run -o run.bvh --json --backend brian2",
        "snnctl reconstruct --library my_clip.bvh -o my_clip_library.bvh --report report/"))
    r.add_argument("controllers", nargs="?", help="controller file from 'snnctl fit' (none with --library)")
    r.add_argument("motion", help="motion to reconstruct (the fitted one, or another with the same DOFs): "
                                  "a file or a bundled clip name")
    r.add_argument("-o", "--output", required=True, help="motion file to write: .bvh, .glb or .gltf")
    r.add_argument("--report", help="folder for the report (JSON, Markdown, plots)")
    r.add_argument("--backend", default="reference", help=BACKENDS_HELP)
    r.add_argument("--units", choices=("deg", "rad"),
                   help="angle units of a CSV joint-angle table: deg or rad (required for .csv)")
    r.add_argument("--strict", action="store_true", help="refuse motion files with quirks (default: warn)")
    _trigger_args(r)
    r.add_argument("--json", action="store_true", help="print the report numbers as JSON")
    r.add_argument("--library", action="store_true",
                   help="drive every DOF with the shipped controller library (a controller per kind of joint, by "
                        "its name; nothing fitted); the controllers used are written to NAME.controllers.json")
    r.add_argument("--library-file", metavar="FILE", help="with --library: this library instead of the shipped one")
    add_length_unit_option(r)
    r.set_defaults(func=_reconstruct)

    d = sub.add_parser("demo", help="the main job: fit the bundled walk, reconstruct it and a variant",
                       **command_help(
        "Fit every DOF of the bundled walk, reconstruct the walk and a turning walk (turn_left0) with the\n"
        "controllers, and write OUT/walk_controllers.json, OUT/*_reconstructed.bvh and OUT/report_*/.\n"
        "`snnctl studio --controllers OUT/walk_controllers.json` then opens the result.",
        "snnctl demo",
        "snnctl demo --out results --workers 2"))
    d.add_argument("--out", default="out", help="output folder (default out/)")
    d.add_argument("--workers", type=positive_int_arg, help="worker processes (default: CPU count)")
    d.set_defaults(func=_demo)


_MOTION_SUFFIXES = (".bvh", ".glb", ".gltf", ".txt", ".json", ".csv")


def _batch_files(pattern):
    """The motion files of a folder or glob, sorted; ``None`` if ``pattern`` names one motion."""
    p = Path(pattern)
    if p.is_file():
        return None
    if p.is_dir():
        files = [f for f in p.iterdir() if f.is_file() and f.suffix.lower() in _MOTION_SUFFIXES]
    elif any(c in pattern for c in "*?["):
        files = [Path(f) for f in glob.glob(pattern) if Path(f).is_file()]
    else:
        return None
    if not files:
        raise InputFileNotFoundError(f"{pattern}: no motion files ({', '.join(_MOTION_SUFFIXES)}) there")
    return sorted(files)


def _ease_arg(text: str) -> str | tuple[float, ...]:
    """argparse type of --ease: own, shared, or two or four numbers (their range is checked by the fit)."""
    if text in ("own", "directional", "shared", "coarticulated"):
        return text
    parts = text.split(",")
    if len(parts) not in (2, 4, 6):
        raise argparse.ArgumentTypeError(f"{text[:24]!r}: allowed own, directional, shared, coarticulated, or two, "
                                         "four or six numbers (M_OUT,M_IN for every segment, or the rising pair "
                                         "then the falling, then the two co-articulation gains)")
    return tuple(finite_float_arg(x.strip()) for x in parts)


def _settings(args: argparse.Namespace) -> Any:
    """The search settings of the command line: the ``--search`` preset with the options given."""
    from snnctl.search import SearchSettings

    return SearchSettings.preset(args.search, eps=args.eps, limit=args.limit, neighbourhood=args.neighbourhood,
                                 tune=args.tune, drive=args.drive, lead=args.lead, screen=args.screen, ease=args.ease)


def _execution(args: argparse.Namespace, progress: Any) -> Any:
    from snnctl.search import Execution

    return Execution(backend=args.backend, workers=args.workers, scheduler=args.scheduler,
                     scheduler_timeout=args.scheduler_timeout, progress=progress, announce=True)


def _fit(args):
    from snnctl.motion.realism import PositionVelocityError, smoothing_for_fps
    from snnctl.search import fit_character
    from snnctl.sim import get_backend

    get_backend(args.backend)
    objective = PositionVelocityError(args.velocity_weight)  # checks W before the motion is read
    settings = _settings(args)  # and the search options
    names = list(args.motion)
    if any(not n.strip() for n in names):
        raise InputFileNotFoundError("a motion name is empty; give a motion file, a folder or glob of them, or a "
                                     "bundled clip name (snnctl motion info --list)")
    _dofs_arg(args.dofs)
    files = _batch_files(names[0]) if len(names) == 1 else None
    if files is not None:
        args.motion = names[0]
        return _fit_batch(args, files, settings)
    check_output(args.output, inputs=motion_input_paths(names))
    motions = [_motion(args, n) for n in names]
    motion = motions[0] if len(motions) == 1 else motions
    if objective.velocity_weight > 0:
        objective = PositionVelocityError(args.velocity_weight, smoothing=smoothing_for_fps(motions[0].fps))
    t0 = time.perf_counter()
    cs = fit_character(motion, settings, dofs=_dofs_arg(args.dofs), seed=args.seed, out=args.output,
                       trigger_mode=args.triggers, error=objective if objective.velocity_weight > 0 else None,
                       execution=_execution(args, not args.no_progress))
    motion = motions[0]
    errs = [e.error for e in cs.entries.values()]
    print(f"fitted {len(errs)} DOFs of {cs.motion} in {time.perf_counter() - t0:.1f} s; mean ERR "
          f"{sum(errs) / max(len(errs), 1):.4f}; wrote {args.output}")
    for dof, why in sorted(cs.skipped.items()):
        print(f"  skipped {dof}: {why}")
    if args.triggers == "auto" and cs.entries:
        from snnctl.motion import choose_trigger_mode

        modes = {d: choose_trigger_mode(motion.times, motion.dof(d)) for d in cs.entries}
        robust = sorted(d for d, m in modes.items() if m == "robust")
        print(f"  triggers (auto): exact on {len(modes) - len(robust)} DOFs, robust on {len(robust)}"
              + (f" ({', '.join(robust)})" if robust else ""))
    return 0


def _fit_batch(args, files, settings):
    from snnctl.search import character_dofs, fit_character

    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise OutputFileError(f"{out}: not a folder; fitting many clips writes one controller file per clip "
                              "into the -o folder")
    check_writable_folder(out)
    names: dict[str, Path] = {}
    for f in files:
        if f.stem in names:
            raise OutputFileError(f"{f} and {names[f.stem]} would both write {out / (f.stem + '.json')}; "
                                  "rename one of them")
        names[f.stem] = f
    targets = [(f, out / f"{f.stem}.json") for f in files]
    for f, ctl in targets:
        check_output(ctl, inputs=files)
    if args.scheduler is not None:  # before the folder is made
        from snnctl.search.character import check_scheduler

        check_scheduler(args.scheduler, args.scheduler_timeout)
    motions = [load_motion_file(str(f), args.units, args.strict) for f in files]  # all checked first
    total = sum(len(character_dofs(m, _dofs_arg(args.dofs))) for m in motions)
    out.mkdir(parents=True, exist_ok=True)
    if args.scheduler is None and (args.workers or cpu_count()) > 1:
        from snnctl.search.character import start_pool, warm_simulator

        warm_simulator(announce=True)
        start_pool(args.workers)  # before the progress bar's thread, and once for every clip
    bar = None
    if not args.no_progress:
        from tqdm import tqdm

        bar = tqdm(total=total, unit="DOF", desc=f"fit {len(files)} clips", dynamic_ncols=True)
    t0 = time.perf_counter()
    try:
        execution = _execution(args, bar if bar is not None else False)
        sets = [fit_character(m, settings, dofs=_dofs_arg(args.dofs), seed=args.seed, out=ctl,
                              trigger_mode=args.triggers, execution=execution)
                for m, (_, ctl) in zip(motions, targets)]
    finally:
        if bar is not None:
            bar.close()
    n = sum(len(cs.entries) for cs in sets)
    print(f"fitted {n} DOFs of {len(files)} clips in {time.perf_counter() - t0:.1f} s; wrote {out}/")
    for (f, ctl), cs in zip(targets, sets):
        errs = [e.error for e in cs.entries.values()]
        print(f"  {ctl.name}: {len(errs)} DOFs, mean ERR {sum(errs) / max(len(errs), 1):.4f}"
              + (f", {len(cs.skipped)} skipped" if cs.skipped else ""))
    return 0


_REPORT_FILES = ("report.json", "report.md", "best.png", "worst.png")


def _reconstruct(args):
    from dataclasses import replace

    from snnctl._io import path_text
    from snnctl.motion.load import check_motion_output, save_motion
    from snnctl.search import format_table, load_controllers, reconstruct, save_controllers, summary_line, write_report
    from snnctl.search.keys import keys_path, reconstruction_keys, write_keys
    from snnctl.sim import get_backend

    get_backend(args.backend)
    if args.library == (args.controllers is not None):
        raise ParameterError("give a controller file or --library, not both" if args.library else
                         "a controller file is needed (from 'snnctl fit'), or --library for the shipped one")
    if args.library_file and not args.library:
        raise ParameterError("--library-file needs --library")
    library_out = Path(args.output).with_suffix(".controllers.json") if args.library else None
    inputs = [check_input_file(args.controllers or args.library_file or args.motion,
                               "controller file" if args.controllers else "library" if args.library_file else "motion"),
              *motion_input_paths([args.motion]), *([args.library_file] if args.library_file else [])]
    check_output(args.output, inputs=inputs)
    check_motion_output(args.output)
    check_output(keys_path(args.output), inputs=inputs)
    if library_out is not None:
        check_output(library_out, inputs=inputs)
    check_length_unit(args, args.output)
    if args.report:
        if Path(args.report).exists() and not Path(args.report).is_dir():
            raise OutputFileError(f"{args.report}: is not a folder; --report names a folder to write the report in")
        if same_file(args.report, args.output):
            raise OutputFileError(f"{args.report}: is also the -o file; --report names a folder of its own")
        check_writable_folder(args.report)
        for name in _REPORT_FILES:
            check_output(Path(args.report) / name, inputs=inputs)
    motion = printable_name(_motion(args))
    if args.library:
        from snnctl.search.library import library_controllers, load_library

        cs = library_controllers(motion, load_library(args.library_file), trigger_mode=args.triggers)
    else:
        cs = load_controllers(args.controllers)
    cs = replace(cs, motion=path_text(cs.motion))  # the report is text: a name from a non-UTF-8 file name as \xNN
    full = bool(args.report or args.json)  # the comparison with the baselines only when it is asked for
    rec, report = reconstruct(cs, motion, backend=args.backend, trigger_mode=args.triggers, report=full)
    save_motion(rec, args.output, length_unit=args.length_unit)
    if library_out is not None:  # the library's controllers as this motion's: the studio and Blender read them
        save_controllers(library_out, cs)
    # the trigger points and the controller file beside the motion: what an animation tool needs to show the
    # keys and regenerate the in-betweens (the Blender add-on)
    keys = write_keys(args.output, reconstruction_keys(report), controllers_path=library_out or args.controllers,
                      fps=rec.fps)
    if args.report:
        write_report(report, args.report)
    if args.json:
        print_json({k: v for k, v in report.items() if k != "tracks"})
        return 0
    if full:
        print(format_table(report))
        print(summary_line(report))
    else:
        s = report["summary"]
        print(f"{report['motion']} with controllers fitted on {report['fitted_on']}: {s['n_dofs']} DOFs, mean ERR "
              f"SNN {s['mean_snn']:.4f} (median {s['median_snn']:.4f})"
              + (f"; {s['n_skipped']} DOFs skipped" if s["n_skipped"] else "")
              + (f", {s['n_uncontrolled']} without a controller" if s["n_uncontrolled"] else "")
              + " (--report compares it with cubic, PCHIP and linear interpolation)")
    print(f"wrote {args.output}, its keys in {keys}"
          + (f", the library's controllers in {library_out}" if library_out is not None else "")
          + (f" and the report in {args.report}/" if args.report else ""))
    return 0


def _demo(args):
    from snnctl.motion import load_bundled, write_bvh
    from snnctl.motion.datasets import bundled_path
    from snnctl.search import Execution, fit_character, reconstruct, summary_line, write_report

    inputs = [Path(str(bundled_path(name))) for name in ("walk", "turn_left0")]
    out = Path(args.out)
    for name in ("walk_controllers.json", "walk_reconstructed.bvh", "turn_left0_reconstructed.bvh"):
        if out.is_dir():
            check_output(out / name, inputs=inputs)
    out = make_output_folder(args.out, not_a_folder="is not a folder; --out names a folder")
    walk = load_bundled("walk")
    ctl = out / "walk_controllers.json"
    # the demo owns this file: fit afresh, so a file left by another snnctl version or settings never blocks it
    ctl.unlink(missing_ok=True)
    t0 = time.perf_counter()
    cs = fit_character(walk, out=ctl, execution=Execution(workers=args.workers))
    print(f"fitted {len(cs.entries)} DOFs of the bundled walk in {time.perf_counter() - t0:.1f} s -> {ctl}")
    for name, motion in (("walk", walk), ("turn_left0", load_bundled("turn_left0"))):
        rec, report = reconstruct(cs, motion)
        write_bvh(rec, out / f"{name}_reconstructed.bvh")
        write_report(report, out / f"report_{name}")
        print(summary_line(report))
        print(f"  wrote {out / f'{name}_reconstructed.bvh'} and {out / f'report_{name}'}/")
    return 0
