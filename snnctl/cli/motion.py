"""``snnctl motion``: inspect motion files, plot trigger points, convert to BVH.

Wherever a FILE is expected, the name of a bundled clip (``walk``, ``cmu_01_01``;
see ``snnctl motion info --list``) is accepted if no such file exists.
"""

from __future__ import annotations

import argparse
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from snnctl._io import check_input_file, check_output, path_text, save_figure
from snnctl.cli._common import command_help, load_motion_arg, print_json
from snnctl.errors import InputFileNotFoundError, MotionFormatError

__all__ = ["register", "load_motion_file", "printable_name", "motion_input_paths", "add_length_unit_option",
           "check_length_unit"]

#: ``--length-unit``'s help, shared by the commands that write motion files.
LENGTH_UNIT_HELP = ("for glTF output (which is metres): the input's length unit, m, cm, mm, inch, cmu (CMU's ASF "
                    "unit, 1/0.45 inch) or metres per file unit (default: the format's unit, DeepMimic's and glTF's "
                    "metres; for BVH and CSV the one that makes the skeleton nearest a human's 1.7 m: cmu for the "
                    "CMU clips). BVH output keeps the input's units")


def _length_unit_arg(text: str) -> str:
    from snnctl.motion.units import parse_length_unit

    try:
        parse_length_unit(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text.strip()


def add_length_unit_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--length-unit`` (the input's length unit, for glTF output) to a command that writes a motion.

    Examples
    --------
    >>> parser = argparse.ArgumentParser()
    >>> add_length_unit_option(parser)
    >>> parser.parse_args(["--length-unit", "cm"]).length_unit
    'cm'
    """
    parser.add_argument("--length-unit", type=_length_unit_arg, metavar="UNIT", help=LENGTH_UNIT_HELP)


def check_length_unit(args: argparse.Namespace, output: str) -> None:
    """Refuse ``--length-unit`` with a ``.bvh`` output before any work: BVH keeps the input's units.

    Examples
    --------
    >>> check_length_unit(argparse.Namespace(length_unit="cm"), "out.glb")  # glTF: accepted
    >>> check_length_unit(argparse.Namespace(length_unit="cm"), "out.bvh")
    Traceback (most recent call last):
    ...
    snnctl.errors.ParameterError: --length-unit cm: applies to glTF output (.glb, .gltf), which is in metres; ...
    """
    from snnctl.errors import ParameterError

    if args.length_unit is not None and Path(output).suffix.lower() == ".bvh":
        raise ParameterError(f"--length-unit {args.length_unit}: applies to glTF output (.glb, .gltf), which is "
                             f"in metres; {output} is BVH, which keeps the input's units")


def load_motion_file(file: str, units: str | None = None, strict: bool = False) -> Any:
    """The motion a command line names (a file, or else a bundled clip), refusing a folder, a device or a fifo.

    Examples
    --------
    >>> m = load_motion_file("walk")  # no file of that name: the bundled clip
    >>> m.name, m.n_dofs
    ('walk', 31)
    """
    if Path(file).exists():
        check_input_file(file, "motion file")
    return load_motion_arg(file, units, strict)


def printable_name(motion: Any) -> Any:
    """``motion``, its name (made from a file name) with the bytes of a name that is not UTF-8 as ``\\xNN``: for
    outputs that must hold text, a plot's title or a report (a controller file keeps the name as it was).

    Examples
    --------
    >>> from dataclasses import replace
    >>> m = load_motion_file("walk")
    >>> printable_name(m) is m  # a printable name: the same motion
    True
    >>> printable_name(replace(m, name="walk\\udcff")).name  # a file name's byte 0xff that is not UTF-8
    'walk\\\\xff'
    """
    from dataclasses import replace

    name = path_text(motion.name)
    return motion if name == motion.name else replace(motion, name=name)


_load = load_motion_file


def motion_input_paths(names: Iterable[str]) -> list[Path]:
    """The files the motions ``names`` of a command line are read from (a bundled clip's own file too), each
    checked to be a file: the command's outputs are checked against them.

    Examples
    --------
    >>> [p.name for p in motion_input_paths(["walk"])]  # the bundled clip's file
    ['humanoid3d_walk.txt']
    """
    from snnctl.motion.datasets import BUNDLED, bundled_path

    paths = []
    for name in names:
        if Path(name).exists():
            paths.append(check_input_file(name, "motion file"))
        elif name in BUNDLED:
            paths.append(Path(str(bundled_path(name))))
    return paths


def _info(args):
    import numpy as np

    from snnctl.motion.datasets import list_bundled

    if args.list:
        print("\n".join(list_bundled()))
        return 0
    if args.file is None:
        raise InputFileNotFoundError("motion info: give a FILE or a bundled clip name (--list shows them)")
    m = _load(args.file, args.units, args.strict)
    dofs: list[dict[str, Any]] = []
    for d in m.dof_names:
        lo, hi = np.rad2deg(m.dof_range(d))
        dofs.append({"name": d, "min_deg": round(float(lo), 6), "max_deg": round(float(hi), 6)})
    from snnctl.motion.clean import rest_frames, still_dofs

    still = still_dofs(m)
    info: dict[str, Any] = {
        "name": m.name,
        "frames": m.n_frames,
        "fps": round(m.fps, 6),
        "duration_s": round(m.duration, 6),
        "loop": m.loop,
        "joints": [j.name for j in m.skeleton.joints if not j.end_site],
        "rotation_orders": m.rotation_orders,
        "dofs": dofs,
        "still_dofs": list(still),
        "rest_frames": rest_frames(m),
    }
    if args.json:
        print_json(info)
        return 0
    print(f"{m.name}: {m.n_frames} frames at {m.fps:.3f} fps, {m.duration:.3f} s"
          + (", loops" if m.loop else ""))
    print(f"{len(info['joints'])} joints: {', '.join(info['joints'])}")
    print(f"{m.n_dofs} DOFs (range in degrees):")
    for row in dofs:
        print(f"  {row['name']:<22} {row['min_deg']:9.2f} .. {row['max_deg']:9.2f}"
              + ("  (does not move)" if row["name"] in still else ""))
    if info["rest_frames"]:
        print(f"{info['rest_frames']} rest (T-pose) frame(s) at the start; fit/reconstruct --drop-rest-frames "
              "drops them")
    return 0


def _triggers(args):
    import matplotlib
    import numpy as np

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from snnctl.motion.triggers import choose_trigger_mode, detect_triggers, target_staircase

    check_output(args.output, inputs=motion_input_paths([args.file]))
    out = Path(args.output)
    fmt = out.suffix.lower().lstrip(".")
    if fmt not in ("png", "svg", "pdf"):
        raise MotionFormatError(f"{args.output}: the plot must be .png, .svg or .pdf")
    m = printable_name(_load(args.file, args.units, args.strict))
    track = m.dof(args.dof)
    mode = "robust" if args.robust else args.triggers
    if mode == "auto":
        mode = choose_trigger_mode(m.times, track)
    tr = detect_triggers(m.times, track, mode=mode)
    fig, ax = plt.subplots(figsize=(8, 3.5), dpi=120)
    ax.plot(m.times, np.rad2deg(track), color="tab:blue", label="joint angle")
    ax.step(m.times, np.rad2deg(target_staircase(tr, m.times)), where="post", color="goldenrod", label="target")
    ax.plot(tr.times, np.rad2deg(tr.values), "o", color="tab:red", label=f"triggers ({len(tr)})")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"{args.dof} (deg)")
    ax.set_title(f"{m.name}: {args.dof}, {mode} trigger points (Algorithm 1)")
    ax.legend(loc="best", fontsize="small")
    fig.tight_layout()
    save_figure(fig, out, format=fmt)
    print(f"{out}: {len(tr)} triggers ({mode}) at t = {', '.join(f'{t:.3f}' for t in tr.times)} s")
    return 0


def _convert(args):
    from snnctl.motion.load import check_motion_output, save_motion

    check_output(args.output, inputs=motion_input_paths([args.input]))
    check_motion_output(args.output)
    check_length_unit(args, args.output)
    m = _load(args.input, args.units, args.strict)
    save_motion(m, args.output, length_unit=args.length_unit)
    note = ""
    if Path(args.output).suffix.lower() != ".bvh":
        from snnctl.motion.units import length_unit

        unit = length_unit(m, args.length_unit)
        if unit.metres != 1.0:
            note = f"; lengths × {unit.metres:.6g} to metres ({unit.reason})"
    print(f"{args.output}: {m.n_frames} frames, {m.n_dofs} DOFs{note}")
    return 0


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``motion`` command and its actions to ``subparsers``.

    Examples
    --------
    >>> sub = argparse.ArgumentParser(prog="snnctl").add_subparsers(dest="command")
    >>> register(sub)
    >>> args = sub.choices["motion"].parse_args(["convert", "walk", "walk.glb", "--length-unit", "cm"])
    >>> args.motion_command, args.input, args.output, args.length_unit
    ('convert', 'walk', 'walk.glb', 'cm')
    """
    p = subparsers.add_parser("motion", help="inspect, plot and convert motion files", **command_help(
        "Inspect motion files, plot a DOF's trigger points, convert to BVH. Formats read: .bvh, DeepMimic\n"
        ".txt/.json, .csv joint-angle tables (with --units). Wherever a FILE is expected, the name of a\n"
        "bundled clip (walk, run, turn_left0, ..., cmu_01_01; `snnctl motion info --list`) is accepted.",
        "snnctl motion info --list",
        "snnctl motion info walk",
        "snnctl motion triggers walk --dof RightKnee.z -o triggers.png",
        "snnctl motion convert humanoid3d_walk.txt walk.bvh"))
    sub = p.add_subparsers(dest="motion_command", metavar="ACTION")
    sub.required = True
    units: dict[str, Any] = {"choices": ("deg", "rad"), "default": None,
                             "help": "angle units of a CSV table (required for .csv)"}
    strict: dict[str, Any] = {"action": "store_true",
                              "help": "refuse files with quirks that are otherwise read with a warning"}

    info = sub.add_parser("info", help="joints, DOFs with ranges, frames, fps, duration", **command_help(
        "Print a motion's joints, its DOFs with their ranges, the number of frames, the frame rate and the\n"
        "duration; --list prints the bundled clips instead.",
        "snnctl motion info --list",
        "snnctl motion info walk --json",
        "snnctl motion info angles.csv --units deg"))
    info.add_argument("file", nargs="?", metavar="FILE", help="motion file or bundled clip name")
    info.add_argument("--json", action="store_true", help="print JSON")
    info.add_argument("--list", action="store_true", help="list the bundled clips")
    info.add_argument("--units", **units)
    info.add_argument("--strict", **strict)
    info.set_defaults(func=_info)

    trig = sub.add_parser("triggers", help="plot a DOF's angle, trigger points and target staircase (Fig. 4)",
                          **command_help(
        "Plot one DOF's angle, its trigger points (Algorithm 1: where the derivative changes sign) and the\n"
        "target staircase the controller follows between them (Fig. 4).",
        "snnctl motion triggers walk --dof RightKnee.z -o triggers.png",
        "snnctl motion triggers cmu_01_01 --dof RightForeArm.x --robust -o elbow.svg"))
    trig.add_argument("file", metavar="FILE", help="motion file or bundled clip name")
    trig.add_argument("--dof", required=True, help="DOF name, e.g. RightKnee.z")
    trig.add_argument("--triggers", choices=("exact", "robust", "auto"), default="auto",
                      help="trigger detector: exact (Algorithm 1), robust (smoothed, for noisy mocap) or auto "
                      "(chosen from the track's noise level; default)")
    trig.add_argument("--robust", action="store_true", help="same as --triggers robust")
    trig.add_argument("-o", "--output", required=True, help="output image (.png, .svg, .pdf)")
    trig.add_argument("--units", **units)
    trig.add_argument("--strict", **strict)
    trig.set_defaults(func=_triggers)

    conv = sub.add_parser("convert", help="convert a motion file to BVH or glTF (.glb/.gltf), e.g. DeepMimic -> BVH",
                          **command_help(
        "Convert the motion IN (.bvh, .glb/.gltf, DeepMimic .txt/.json, .csv with --units, or a bundled clip\n"
        "name) to OUT: a BVH file (.bvh) or glTF 2.0 (.glb/.gltf, a skinned skeleton with its animation), which\n"
        "Blender, three.js and any BVH viewer open. glTF is written in metres (see --length-unit); BVH keeps\n"
        "the input's units.",
        "snnctl motion convert walk walk.bvh                   # a bundled clip",
        "snnctl motion convert humanoid3d_run.txt run.glb     # DeepMimic -> glTF",
        "snnctl motion convert angles.csv angles.bvh --units deg",
        "snnctl motion convert mocap.bvh mocap.glb --length-unit cm   # a BVH in centimetres"))
    conv.add_argument("input", metavar="IN", help="motion to read: a file or a bundled clip name")
    conv.add_argument("output", metavar="OUT", help="file to write (.bvh, .glb or .gltf)")
    conv.add_argument("--units", **units)
    add_length_unit_option(conv)
    conv.add_argument("--strict", **strict)
    conv.set_defaults(func=_convert)
