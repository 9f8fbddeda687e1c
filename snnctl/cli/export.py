"""``snnctl export``: fitted controllers as NIR graphs, standalone Brian2 scripts or network-graph JSON."""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from snnctl._io import check_input_file, check_output, check_writable_folder, make_output_folder, path_text
from snnctl.cli._common import command_help
from snnctl.errors import OutputFileError, SearchError

__all__ = ["register", "export_controllers", "SUFFIX", "INDEX_FORMAT"]

#: File suffix of each format.
SUFFIX = {"nir": ".nir", "brian2": ".py", "graph": ".json"}


def register(sub: Any) -> None:
    """Add the ``export`` command to ``sub`` (the sub-parsers of ``snnctl``).

    Examples
    --------
    >>> import argparse
    >>> sub = argparse.ArgumentParser(prog="snnctl").add_subparsers(dest="command")
    >>> register(sub)
    >>> args = sub.choices["export"].parse_args(["walk.json", "--format", "nir", "-o", "walk_nir"])
    >>> args.controllers, args.format, args.output, args.dof
    ('walk.json', 'nir', 'walk_nir', None)
    """
    p = sub.add_parser("export", help="export fitted controllers: NIR graphs, Brian2 scripts or graph JSON",
                       **command_help(
        "Export every controller of a controller file (or the --dof ones) into the folder OUT, one file per\n"
        "DOF, named after it (a name that is not a plain file name gets a short hash of it), with an index\n"
        "snnctl-export.json of which file holds which DOF. --format nir writes a NIR graph (.nir, HDF5; read\n"
        "it with nir.read; NIR's own nodes, stepped by forward Euler at the controller's dt: docs/nir.md), brian2\n"
        "a standalone script (.py; only brian2 and numpy; run it with python) that gives snnctl's spikes bit for\n"
        "bit, graph the network graph as JSON (docs/graph-schema.md). No NIR node computes facilitation or\n"
        "presynaptic inhibition: a controller with them gets the extension snnctl_dynamic (exact, as metadata)\n"
        "and, in its plain graph, constant motor weights that approximate them over the fitted motion; the\n"
        "graph's metadata names the extension with a one-line note. No output may replace the controller file\n"
        "(the same name, a link to it).",
        "snnctl export walk.json --format nir -o walk_nir/",
        "snnctl export walk.json --format brian2 -o walk_brian2/ --dof RightKnee.z",
        "snnctl export walk.json --format graph -o walk_graphs/"))
    p.add_argument("controllers", help="controller file from 'snnctl fit'")
    p.add_argument("--format", required=True, choices=tuple(SUFFIX), help="nir, brian2 or graph")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="folder to write one file per DOF in")
    p.add_argument("--dof", action="append", default=None, help="export only this DOF (repeatable)")
    p.add_argument("--nir-extensions", action="store_true",
                   help="NIR: accepted for older scripts; the extension is always written (see above)")
    p.set_defaults(func=_run)


def _index(folder: Path, fmt: str, files: dict[str, str], source: Any) -> dict:
    """The export's index: ``files`` (file name -> DOF) of this export, and those of an earlier one into the same
    folder that are still there and not exported again (``export`` is the format of the latest)."""
    from snnctl.export import INDEX

    path = folder / INDEX
    kept: dict[str, str] = {}
    if path.exists():
        try:
            old = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError, RecursionError):
            old = None
        if not (isinstance(old, dict) and old.get("format") == INDEX_FORMAT and isinstance(old.get("files"), dict)):
            raise OutputFileError(f"{path}: exists and is not the index of an snnctl export; it would be "
                                  "overwritten: choose another folder")
        kept = {str(f): str(d) for f, d in old["files"].items()  # earlier exports (any format) still there
                if f not in files and (Path(str(f)).suffix, d) not in {(Path(n).suffix, v) for n, v in files.items()}
                and (folder / str(f)).is_file()}
    return {"format": INDEX_FORMAT, "export": fmt, "controllers": None if source is None else path_text(source),
            "files": dict(sorted({**kept, **files}.items()))}


#: ``format`` of the index an export writes (:data:`snnctl.export.INDEX`).
INDEX_FORMAT = "snnctl-export"


def export_controllers(cs: Any, fmt: str, out: Any, *, dofs: Any = None, extensions: bool = False,
                       inputs: Iterable[Any] = ()) -> list:
    """Write the controllers of ``cs`` (a :class:`~snnctl.search.ControllerSet`) into the folder ``out``.

    One file per DOF, named by :func:`snnctl.export.export_file_names` (stable, distinct, traceable to the DOF),
    and an index :data:`snnctl.export.INDEX` mapping each file to its DOF. Before anything is written, every
    output is checked (none may be one of ``inputs``, e.g. the controller file itself, under any name or link)
    and every controller is converted and serialised, so a controller that the format refuses, or a DOF name it
    cannot store, leaves nothing behind. Returns the paths of the controllers' files written (not the index).

    Examples
    --------
    >>> import tempfile
    >>> from snnctl import Controller
    >>> from snnctl.search import ControllerSet
    >>> word = "net theta_d -> theta { bus + { ff eN => syn MN[5] } bus - { ff eN => syn MN[5] } }"
    >>> entry = Controller(word, dof="Knee.z").to_entry()
    >>> cs = ControllerSet(entries={"Knee.z": entry}, motion="walk", duration=1.0)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     written = export_controllers(cs, "graph", tmp)
    ...     [p.name for p in written], sorted(p.name for p in Path(tmp).iterdir())
    (['Knee.z.json'], ['Knee.z.json', 'snnctl-export.json'])
    >>> export_controllers(cs, "graph", "unused", dofs=["Hip.x"])
    Traceback (most recent call last):
    ...
    snnctl.errors.SearchError: no controller for DOF 'Hip.x'; the controller file has: 'Knee.z'
    """
    from snnctl._io import atomic_write_bytes, atomic_write_text
    from snnctl.export import INDEX, entry_graph, entry_target, export_file_names, script_drive
    from snnctl.export.brian2_script import brian2_script
    from snnctl.export.nir import controller_to_nir, nir_bytes
    from snnctl.network import graph_to_json

    if fmt not in SUFFIX:
        raise SearchError(f"format {fmt!r} is unknown: allowed {', '.join(SUFFIX)}")
    names = sorted(cs.entries) if not dofs else list(dict.fromkeys(dofs))
    unknown = [d for d in names if d not in cs.entries]
    if unknown:
        raise SearchError(f"no controller for DOF {', '.join(map(repr, unknown))}; the controller file has: "
                          f"{', '.join(map(repr, sorted(cs.entries)))}")
    files = export_file_names(names, SUFFIX[fmt])
    inputs = [p for p in inputs if p is not None]
    folder = Path(out)
    if not os.fspath(out):
        raise OutputFileError("the output folder name is empty; give a folder")
    if folder.exists() and not folder.is_dir():
        raise OutputFileError(f"{out}: is not a folder; -o names a folder to write one file per DOF in")
    check_writable_folder(folder)
    for name in [*files.values(), INDEX]:
        check_output(folder / name, inputs=inputs)
    index = _index(folder, fmt, {name: dof for dof, name in files.items()}, inputs[0] if inputs else None)
    params = cs.model_params()
    items = []
    for dof in names:
        e = cs.entries[dof]
        g = entry_graph(e)
        meta = {"dof": dof, "word": e.word, "genome": list(e.genome) if e.genome else [], "gain": e.gain,
                "speed": e.speed, "scale": e.scale, "seed": e.seed, "motion": cs.motion, "drive": e.drive,
                "lead": e.lead, **({} if e.ease is None else {"ease": list(e.ease)})}
        if fmt == "nir":  # the fitted motion is what the approximation of dynamic synapses is measured on
            target, theta0 = entry_target(e, params.dt)
            data = nir_bytes(controller_to_nir(g, params, name=dof, extensions=True, metadata=meta,
                                               theta_d=target, theta0=theta0))
        elif fmt == "brian2":
            data = brian2_script(g, params=params, trigger_times=e.trigger_times, trigger_values=e.trigger_values,
                                 meta=meta, drive=script_drive(e, params.dt), filename=files[dof]).encode("utf-8")
        else:
            data = (graph_to_json(g, indent=1) + "\n").encode("utf-8")
        items.append((folder / files[dof], data))
    folder = make_output_folder(out, not_a_folder="is not a folder; -o names a folder to write one file per DOF in")
    written = []
    for path, data in items:
        atomic_write_bytes(path, data)
        written.append(path)
    atomic_write_text(folder / INDEX, json.dumps(index, indent=1) + "\n")
    return written


def _run(args: Any) -> int:
    from snnctl.export import INDEX
    from snnctl.search import load_controllers

    controllers = check_input_file(args.controllers, "controller file")
    cs = load_controllers(controllers)
    written = export_controllers(cs, args.format, args.output, dofs=args.dof, extensions=args.nir_extensions,
                                 inputs=[controllers])
    for path in written:
        print(path)
    print(f"wrote {len(written)} {args.format} file(s) and the index {INDEX} in {args.output}")
    return 0
