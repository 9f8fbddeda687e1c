"""Load a motion file of any supported format, chosen by extension or by name.

=================  ===========  ===============================================
extension          ``format``   reader
=================  ===========  ===============================================
``.bvh``           ``bvh``      :func:`~snnctl.motion.bvh.read_bvh`
``.txt``/``.json`` ``deepmimic`` :func:`~snnctl.motion.deepmimic.read_deepmimic`
``.csv``           ``table``    :func:`~snnctl.motion.table.read_table` (``units`` required)
``.glb``/``.gltf`` ``gltf``     :func:`~snnctl.motion.gltf.read_gltf`
=================  ===========  ===============================================

FBX is refused with the one-line Blender command that converts it (FBX is
Autodesk's format, readable only with their SDK): :data:`FBX_HINT`.

Each reader checks that the content is what the extension says (a JSON clip
named ``.bvh`` is refused with a hint naming the format it looks like).

Examples
--------
>>> from snnctl.motion.datasets import bundled_path
>>> load_motion(bundled_path("cmu_01_01")).n_frames
480
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from snnctl._types import StrPath
from snnctl.errors import InputFileNotFoundError, MotionError, MotionFormatError, ParameterError
from snnctl.motion.bvh import read_bvh
from snnctl.motion.table import read_table

if TYPE_CHECKING:
    from snnctl.motion.model import Motion

__all__ = ["load_motion", "save_motion", "check_motion_output", "FORMATS", "OUTPUT_FORMATS", "format_for_path",
           "FBX_HINT"]

FORMATS = {"bvh": (".bvh",), "deepmimic": (".txt", ".json"), "table": (".csv",), "gltf": (".glb", ".gltf")}

OUTPUT_FORMATS = (".bvh", ".glb", ".gltf")
"""Extensions :func:`save_motion` writes."""

FBX_HINT = ("blender -b --python-expr \"import bpy; bpy.ops.wm.read_factory_settings(use_empty=True); "
            "bpy.ops.import_scene.fbx(filepath='IN.fbx'); bpy.ops.export_scene.gltf(filepath='OUT.glb')\"")
"""The one-line Blender command that converts an FBX file to glTF (which snnctl reads)."""


def format_for_path(path: StrPath) -> str:
    """The format name for ``path``'s extension; :class:`MotionFormatError` if unknown.

    Examples
    --------
    >>> format_for_path("walk.BVH"), format_for_path("clip.json"), format_for_path("keys.csv")
    ('bvh', 'deepmimic', 'table')
    >>> format_for_path("take.mov")
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionFormatError: take.mov: unknown motion file extension '.mov'; expected one of .bvh, .txt, ...
    """
    suffix = Path(path).suffix.lower()
    if suffix == ".fbx":
        raise MotionFormatError(f"{path}: FBX cannot be read: it is Autodesk's closed format, readable only with "
                                f"the Autodesk FBX SDK. Convert it to glTF with Blender, then load the .glb: "
                                f"{FBX_HINT}")
    for fmt, exts in FORMATS.items():
        if suffix in exts:
            return fmt
    known = ", ".join(e for exts in FORMATS.values() for e in exts)
    raise MotionFormatError(f"{path}: unknown motion file extension {suffix or '(none)'!r}; expected one of "
                            f"{known}, or pass format= ({', '.join(FORMATS)})")


def load_motion(path: StrPath, *, format: str | None = None, units: str | None = None, name: str | None = None,
                strict: bool = False) -> Motion:
    """Read a motion file.

    Parameters
    ----------
    path : str or Path
    format : {"bvh", "deepmimic", "table", "gltf"}, optional
        Default: from the extension.
    units : {"deg", "rad"}, optional
        Required for tables, refused for the other formats (their units are fixed).
    name : str, optional
        Motion name (default: the file stem).
    strict : bool
        Refuse the quirks the BVH and DeepMimic readers otherwise accept with a
        :class:`~snnctl.errors.MotionWarning` (frame-count mismatch, joint
        position channels, CRLF or tab layout, non-unit quaternions).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = tempfile.TemporaryDirectory()
    >>> p = pathlib.Path(d.name) / "keys.csv"
    >>> _ = p.write_text("time,Knee.z\\n0,0\\n0.5,90\\n", encoding="utf-8")
    >>> m = load_motion(p, units="deg")
    >>> m.name, m.dof_names, m.dof("Knee.z").round(4).tolist()
    ('keys', ('Knee.z',), [0.0, 1.5708])
    >>> load_motion(p)
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionError: ...keys.csv: a joint-angle table needs units='deg' or units='rad' (--units at the ...
    >>> d.cleanup()
    """
    if not Path(path).is_file():
        raise InputFileNotFoundError(f"{path}: no such file")
    fmt = format_for_path(path) if format is None else format
    if fmt not in FORMATS:
        raise MotionError(f"unknown motion format {fmt!r}; expected one of {', '.join(FORMATS)}")
    if fmt == "table":
        if units is None:
            raise MotionError(f"{path}: a joint-angle table needs units='deg' or units='rad' (--units at the "
                              "command line); they are never guessed")
        return read_table(path, units=units, name=name)
    if units is not None:
        raise MotionError(f"{path}: units= only applies to CSV tables; {fmt} files have fixed units")
    if fmt == "bvh":
        return read_bvh(path, name=name, strict=strict)
    if fmt == "gltf":
        from snnctl.motion.gltf import read_gltf

        return read_gltf(path, name=name)
    from snnctl.motion.deepmimic import read_deepmimic  # scipy.spatial: only for the formats that need it

    return read_deepmimic(path, name=name, strict=strict)


def save_motion(motion: Motion, path: StrPath, *, length_unit: str | float | None = None) -> None:
    """Write ``motion`` as BVH (``.bvh``) or glTF 2.0 (``.glb``, ``.gltf``), chosen by the extension, atomically.

    BVH keeps the motion's own length unit; glTF is written in metres, converted from ``length_unit`` (see
    :func:`snnctl.motion.units.length_unit`, which chooses it when it is not given). ``length_unit`` with a
    ``.bvh`` path is refused, since it would change nothing.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from snnctl.motion.bvh import parse_bvh
    >>> text = "HIERARCHY\\nROOT Hip\\n{\\nOFFSET 0 0 0\\nCHANNELS 1 Zrotation\\n}\\n"
    >>> m = parse_bvh(text + "MOTION\\nFrames: 1\\nFrame Time: 0.1\\n5\\n")
    >>> d = tempfile.TemporaryDirectory()
    >>> save_motion(m, pathlib.Path(d.name) / "hip.bvh")
    >>> import math
    >>> round(math.degrees(load_motion(pathlib.Path(d.name) / "hip.bvh").dof("Hip.z")[0]), 6)
    5.0
    >>> save_motion(m, pathlib.Path(d.name) / "hip.bvh", length_unit="cm")
    Traceback (most recent call last):
    ...
    snnctl.errors.ParameterError: ...hip.bvh: a length unit only applies to glTF output (.glb, .gltf), which is ...
    >>> d.cleanup()
    """
    if check_motion_output(path) == ".bvh":
        if length_unit is not None:
            raise ParameterError(f"{path}: a length unit only applies to glTF output (.glb, .gltf), which is in "
                                 "metres; BVH output keeps the input's units")
        from snnctl.motion.bvh import write_bvh

        return write_bvh(motion, path)
    from snnctl.motion.gltf import write_gltf

    return write_gltf(motion, path, length_unit=length_unit)


def check_motion_output(path: StrPath) -> str:
    """The format :func:`save_motion` would write to ``path`` (its extension), or a clear error before any work.

    Examples
    --------
    >>> check_motion_output("walk.GLB")
    '.glb'
    """
    suffix = Path(path).suffix.lower()
    if suffix not in OUTPUT_FORMATS:
        raise MotionFormatError(f"{path}: can only write {', '.join(OUTPUT_FORMATS)}; give the output one of "
                                "these extensions")
    return suffix
