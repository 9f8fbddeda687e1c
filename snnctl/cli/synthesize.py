"""``snnctl synthesize``: new motion from a keyframe table, the fitted controllers producing the in-betweens."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from snnctl._io import check_writable_folder
from snnctl.cli._common import (
    BACKENDS_HELP,
    check_output,
    command_help,
    load_motion_arg,
    positive_float_arg,
    print_json,
)
from snnctl.cli.motion import add_length_unit_option, check_length_unit
from snnctl.errors import OutputFileError, ParameterError
from snnctl.limits import check_duration, check_fps

__all__ = ["register"]


def register(sub: Any) -> None:
    """Add the ``synthesize`` command to ``sub`` (the sub-parsers of ``snnctl``).

    Examples
    --------
    >>> import argparse
    >>> sub = argparse.ArgumentParser(prog="snnctl").add_subparsers(dest="command")
    >>> register(sub)
    >>> args = sub.choices["synthesize"].parse_args(["walk.json", "keys.csv", "-o", "keys.bvh", "--units", "rad"])
    >>> args.controllers, args.keyframes, args.output, args.units, args.length_unit
    ('walk.json', 'keys.csv', 'keys.bvh', 'rad', None)
    """
    p = sub.add_parser("synthesize", help="motion from keyframes: the controllers make the in-betweens",
                       **command_help(
        "Make a new motion from a handful of keyframes: each keyed DOF's fitted controller follows\n"
        "Algorithm 1's staircase through its keyframes (its trigger points); DOFs without keyframes keep\n"
        "the rest pose. KEYFRAMES is a CSV with the columns time,dof,value (s, DOF name, angle) or a JSON\n"
        "list of {\"time\", \"dof\", \"value\"}; values in degrees unless --units rad. The skeleton is the\n"
        "controller file's motion (a bundled clip name or a path) unless --skeleton. Writes BVH or glTF;\n"
        "with --report, report.json, report.md and a plot of every keyed DOF.",
        "snnctl synthesize walk.json keys.csv -o keys.bvh",
        "snnctl synthesize walk.json keys.json -o keys.glb --units rad --fps 60 --report keys_report/",
        "snnctl synthesize walk.json keys.csv -o keys.bvh --skeleton walk.bvh --duration 2",
        "snnctl synthesize --library keys.csv -o keys.bvh --skeleton my_character.bvh"))
    p.add_argument("controllers", nargs="?", help="controller file from 'snnctl fit' (none with --library)")
    p.add_argument("keyframes", help="keyframe table: CSV (time,dof,value) or JSON")
    p.add_argument("-o", "--output", required=True, help="motion file to write: .bvh, .glb or .gltf")
    p.add_argument("--units", choices=("deg", "rad"), default="deg",
                   help="angle units of the keyframe values: deg or rad (default deg)")
    p.add_argument("--skeleton", help="motion whose skeleton to use (default: the controller file's motion)")
    p.add_argument("--duration", type=positive_float_arg, help="length (s; default the last keyframe's time)")
    p.add_argument("--fps", type=positive_float_arg, help="frame rate (default the skeleton motion's)")
    p.add_argument("--backend", default="reference", help=BACKENDS_HELP)
    p.add_argument("--report", help="folder for report.json, report.md and synthesis.png")
    p.add_argument("--json", action="store_true", help="print the report numbers as JSON")
    p.add_argument("--library", action="store_true",
                   help="the shipped controller library makes the in-betweens (a controller per kind of joint, by "
                        "its name; each in units of its own keys' range; needs --skeleton)")
    p.add_argument("--library-file", metavar="FILE", help="with --library: this library instead of the shipped one")
    add_length_unit_option(p)
    p.set_defaults(func=_run)


def _run(args: Any) -> int:
    from snnctl.motion.load import check_motion_output, save_motion
    from snnctl.search import load_controllers
    from snnctl.search.synthesize import read_keyframes, synthesize, write_synthesis_report
    from snnctl.sim import get_backend

    get_backend(args.backend)
    if args.library == (args.controllers is not None):
        raise ParameterError("give a controller file or --library, not both" if args.library else
                             "a controller file is needed (from 'snnctl fit'), or --library for the shipped one")
    if args.library and not args.skeleton:
        raise ParameterError("--library needs --skeleton: a motion of the character the keys are for")
    if args.library_file and not args.library:
        raise ParameterError("--library-file needs --library")
    if args.duration is not None:  # an hour-long or 1e9-fps motion is refused before any file is read
        check_duration(args.duration, what="--duration")
    if args.fps is not None:
        check_fps(args.fps, what="--fps")
    inputs = [p for p in (args.controllers, args.library_file, args.keyframes, args.skeleton) if p]
    check_output(args.output, inputs=inputs)
    check_motion_output(args.output)
    check_length_unit(args, args.output)
    if args.report:
        if Path(args.report).is_file():
            raise OutputFileError(f"{args.report}: is a file; --report names a folder to write the report in")
        check_writable_folder(args.report)
    keys = read_keyframes(args.keyframes, units=args.units)
    if args.library:
        from snnctl.search.library import library_controllers, load_library

        cs = library_controllers(keys, load_library(args.library_file))
    else:
        cs = load_controllers(args.controllers)
    skeleton = load_motion_arg(args.skeleton or cs.motion)
    motion, report = synthesize(cs, keys, skeleton, duration=args.duration, fps=args.fps, backend=args.backend,
                                name=Path(args.output).stem)
    save_motion(motion, args.output, length_unit=args.length_unit)
    if args.report:
        write_synthesis_report(report, args.report)
    if args.json:
        print_json({k: v for k, v in report.items() if k != "tracks"})
        return 0
    for dof, row in report["dofs"].items():
        print(f"{dof:24s} {row['n_keyframes']:3d} keyframes  mean |θ - key| {row['keyframe_error_deg']:6.2f}°  "
              f"max {row['max_keyframe_error_deg']:6.2f}°")
    print(f"{len(report['dofs'])} keyed DOFs, {len(report['rest'])} at rest, {report['duration']:g} s at "
          f"{report['fps']:g} fps")
    print(f"wrote {args.output}" + (f" and the report in {args.report}/" if args.report else ""))
    return 0
