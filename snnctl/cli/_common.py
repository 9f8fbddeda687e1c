"""Helpers shared by the sub-command modules."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from snnctl._io import atomic_write_bytes, atomic_write_text
from snnctl.errors import InputFileNotFoundError

__all__ = ["read_text_arg", "print_json", "atomic_write_bytes", "atomic_write_text", "existing_path"]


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
