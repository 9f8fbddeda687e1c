"""Load a motion file of any supported format, chosen by extension or by name.

=================  ===========  ===============================================
extension          ``format``   reader
=================  ===========  ===============================================
``.bvh``           ``bvh``      :func:`~snnctl.motion.bvh.read_bvh`
``.txt``/``.json`` ``deepmimic`` :func:`~snnctl.motion.deepmimic.read_deepmimic`
``.csv``           ``table``    :func:`~snnctl.motion.table.read_table` (``units`` required)
=================  ===========  ===============================================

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

from snnctl.errors import InputFileNotFoundError, MotionError, MotionFormatError
from snnctl.motion.bvh import read_bvh
from snnctl.motion.deepmimic import read_deepmimic
from snnctl.motion.table import read_table

__all__ = ["load_motion", "FORMATS", "format_for_path"]

FORMATS = {"bvh": (".bvh",), "deepmimic": (".txt", ".json"), "table": (".csv",)}


def format_for_path(path):
    """The format name for ``path``'s extension; :class:`MotionFormatError` if unknown."""
    suffix = Path(path).suffix.lower()
    for fmt, exts in FORMATS.items():
        if suffix in exts:
            return fmt
    known = ", ".join(e for exts in FORMATS.values() for e in exts)
    raise MotionFormatError(f"{path}: unknown motion file extension {suffix or '(none)'!r}; expected one of "
                            f"{known}, or pass format= (bvh, deepmimic, table)")


def load_motion(path, *, format=None, units=None, name=None, strict=False):
    """Read a motion file.

    Parameters
    ----------
    path : str or Path
    format : {"bvh", "deepmimic", "table"}, optional
        Default: from the extension.
    units : {"deg", "rad"}, optional
        Required for tables, refused for the other formats (their units are fixed).
    name : str, optional
        Motion name (default: the file stem).
    strict : bool
        Refuse the quirks the BVH and DeepMimic readers otherwise accept with a
        :class:`~snnctl.errors.MotionWarning` (frame-count mismatch, joint
        position channels, CRLF or tab layout, non-unit quaternions).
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
    return read_deepmimic(path, name=name, strict=strict)
