"""Helpers shared by the sub-command modules."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from snnctl._io import atomic_write_bytes, atomic_write_text
from snnctl.errors import InputFileNotFoundError

__all__ = ["read_text_arg", "print_json", "atomic_write_bytes", "atomic_write_text", "existing_path",
           "load_motion_arg", "command_help", "BACKENDS_HELP"]

#: The simulator backends, for ``--backend`` help texts (``snnctl.sim.available_backends()``).
BACKENDS_HELP = ("simulator backend: reference (batched NumPy, default), brian2 (Brian2, numpy target) or "
                 "brian2-cython (Brian2, Cython target; needs a C compiler)")


def command_help(description: str, *examples: str) -> dict:
    """Keyword arguments of ``add_parser``: `description` and an ``examples:`` epilog, laid out as written.

    >>> kw = command_help("Parse a word.", "snnctl parse word.snn")
    >>> print(kw["epilog"])
    examples:
      snnctl parse word.snn
    """
    return {"description": description, "formatter_class": argparse.RawDescriptionHelpFormatter,
            "epilog": "examples:\n" + "\n".join(f"  {e}" for e in examples)}


def read_text_arg(path):
    """Read a file named on the command line, ``-`` meaning standard input."""
    if path == "-":
        return sys.stdin.read(), "<stdin>"
    p = Path(path)
    if not p.is_file():
        raise InputFileNotFoundError(f"{path}: no such file")
    try:
        return p.read_text(encoding="utf-8"), str(p)
    except UnicodeDecodeError as exc:
        raise InputFileNotFoundError(f"{path}: not a UTF-8 text file (byte {exc.start})") from None


def existing_path(path):
    """Return ``Path(path)`` or raise a clear error if it is not a file."""
    p = Path(path)
    if not p.is_file():
        raise InputFileNotFoundError(f"{path}: no such file")
    return p


def print_json(obj):
    json.dump(obj, sys.stdout, indent=2, sort_keys=False)
    sys.stdout.write("\n")


def load_motion_arg(file, units=None, strict=False):
    """Load a motion named on the command line: a file, or else the name of a bundled clip."""
    from snnctl.motion.datasets import BUNDLED, list_bundled, load_bundled
    from snnctl.motion.load import load_motion

    if Path(file).is_file():
        return load_motion(file, units=units, strict=strict)
    if file in BUNDLED:
        return load_bundled(file)
    raise InputFileNotFoundError(f"{file}: no such file, and not a bundled clip ({', '.join(list_bundled())})")
