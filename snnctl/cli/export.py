"""``snnctl export``: fitted controllers as NIR graphs, standalone Brian2 scripts or network-graph JSON."""

from __future__ import annotations

from typing import Any

from snnctl._io import make_output_folder
from snnctl.cli._common import command_help
from snnctl.errors import SearchError

__all__ = ["register", "export_controllers", "SUFFIX"]

#: File suffix of each format.
SUFFIX = {"nir": ".nir", "brian2": ".py", "graph": ".json"}


def register(sub: Any) -> None:
    p = sub.add_parser("export", help="export fitted controllers: NIR graphs, Brian2 scripts or graph JSON",
                       **command_help(
        "Export every controller of a controller file (or the --dof ones) into the folder OUT, one file per\n"
        "DOF: --format nir writes a NIR graph (.nir, HDF5; read it with nir.read; the discrete-time semantics\n"
        "are in snnctl.export.nir), brian2 a standalone script (.py; only brian2 and numpy; run it with\n"
        "python) that gives snnctl's spikes bit for bit, graph the network graph as JSON (docs/graph-schema.md).\n"
        "NIR has no node for facilitation or presynaptic inhibition: such controllers are refused unless\n"
        "--nir-extensions records them as metadata.",
        "snnctl export walk.json --format nir -o walk_nir/",
        "snnctl export walk.json --format brian2 -o walk_brian2/ --dof RightKnee.z",
        "snnctl export walk.json --format nir --nir-extensions -o walk_nir/",
        "snnctl export walk.json --format graph -o walk_graphs/"))
    p.add_argument("controllers", help="controller file from 'snnctl fit'")
    p.add_argument("--format", required=True, choices=tuple(SUFFIX), help="nir, brian2 or graph")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="folder to write one file per DOF in")
    p.add_argument("--dof", action="append", default=None, help="export only this DOF (repeatable)")
    p.add_argument("--nir-extensions", action="store_true",
                   help="NIR: record facilitation and presynaptic inhibition as metadata instead of refusing them")
    p.set_defaults(func=_run)


def export_controllers(cs: Any, fmt: str, out: Any, *, dofs: Any = None, extensions: bool = False) -> list:
    """Write the controllers of ``cs`` (a :class:`~snnctl.search.ControllerSet`) into the folder ``out``.

    Every controller is converted before the first file is written, so a controller that the format refuses
    leaves nothing behind. Returns the paths written.
    """
    from snnctl.export import entry_graph, safe_name, script_drive
    from snnctl.export.brian2_script import brian2_script
    from snnctl.export.nir import controller_to_nir, write_nir
    from snnctl.network import graph_to_json

    if fmt not in SUFFIX:
        raise SearchError(f"format {fmt!r} is unknown: allowed {', '.join(SUFFIX)}")
    names = sorted(cs.entries) if not dofs else list(dict.fromkeys(dofs))
    unknown = [d for d in names if d not in cs.entries]
    if unknown:
        raise SearchError(f"no controller for DOF {', '.join(map(repr, unknown))}; the controller file has: "
                          f"{', '.join(sorted(cs.entries))}")
    params = cs.model_params()
    items = []
    for dof in names:
        e = cs.entries[dof]
        g = entry_graph(e)
        meta = {"dof": dof, "word": e.word, "genome": list(e.genome) if e.genome else [], "gain": e.gain,
                "speed": e.speed, "scale": e.scale, "seed": e.seed, "motion": cs.motion, "drive": e.drive,
                "lead": e.lead, **({} if e.ease is None else {"ease": list(e.ease)})}
        if fmt == "nir":
            items.append((dof, controller_to_nir(g, params, name=dof, extensions=extensions, metadata=meta)))
        elif fmt == "brian2":
            items.append((dof, brian2_script(g, params=params, trigger_times=e.trigger_times,
                                             trigger_values=e.trigger_values, meta=meta,
                                             drive=script_drive(e, params.dt))))
        else:
            items.append((dof, graph_to_json(g, indent=1) + "\n"))
    folder = make_output_folder(out, not_a_folder="is a file; -o names a folder to write one file per DOF in")
    from snnctl._io import atomic_write_text

    written = []
    for dof, obj in items:
        path = folder / (safe_name(dof) + SUFFIX[fmt])
        if fmt == "nir":
            write_nir(path, obj)
        else:
            atomic_write_text(path, obj)
        written.append(path)
    return written


def _run(args: Any) -> int:
    from snnctl.search import load_controllers

    cs = load_controllers(args.controllers)
    written = export_controllers(cs, args.format, args.output, dofs=args.dof, extensions=args.nir_extensions)
    for path in written:
        print(path)
    print(f"wrote {len(written)} {args.format} file(s) in {args.output}")
    return 0
