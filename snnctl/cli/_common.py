"""Helpers shared by the sub-command modules: reading inputs, checking outputs, typed option values."""

from __future__ import annotations

import argparse
import io
import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from snnctl._io import atomic_write_bytes, atomic_write_text, check_output
from snnctl.errors import InputFileNotFoundError

if TYPE_CHECKING:
    from snnctl.motion import Motion

__all__ = ["read_text_arg", "print_json", "atomic_write_bytes", "atomic_write_text", "existing_path",
           "load_motion_arg", "command_help", "BACKENDS_HELP", "check_output", "seed_arg", "int_arg",
           "positive_int_arg", "positive_float_arg", "finite_float_arg", "MAX_SEED"]

#: The simulator backends, for ``--backend`` help texts (``snnctl.sim.available_backends()``).
BACKENDS_HELP = ("simulator backend: reference (batched NumPy, default), brian2 (Brian2, numpy target) or "
                 "brian2-cython (Brian2, Cython target; needs a C compiler)")


def command_help(description: str, *examples: str) -> dict:
    """Keyword arguments of ``add_parser``: `description` and an ``examples:`` epilog, laid out as written.

    Examples
    --------
    >>> kw = command_help("Parse a word.", "snnctl parse word.snn")
    >>> print(kw["epilog"])
    examples:
      snnctl parse word.snn
    """
    return {"description": description, "formatter_class": argparse.RawDescriptionHelpFormatter,
            "epilog": "examples:\n" + "\n".join(f"  {e}" for e in examples)}


#: Seeds are whole numbers 0 .. 2**63 - 1 (what NumPy's generators accept, and what JSON keeps exactly).
MAX_SEED = 2**63 - 1


def _short(text, n=24):
    return text if len(text) <= n else f"{text[:n]}... ({len(text):,} characters)"


def _whole(text, what):
    t = text.strip()
    # bounded before int(): Python refuses to convert more than 4,300 digits, and no option needs 20
    if not t.lstrip("+-").isdigit() or len(t) > 20:
        raise argparse.ArgumentTypeError(f"{_short(text)!r} is not {what}")
    return int(t)


def seed_arg(text: str) -> int:
    """argparse type: a seed, 0 .. 2**63 - 1.

    Examples
    --------
    >>> seed_arg("7")
    7
    """
    n = _whole(text, "a seed (a whole number 0 .. 2**63-1)")
    if not 0 <= n <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"{n} is out of range: a seed is a whole number 0 .. 2**63-1")
    return n


def int_arg(text: str) -> int:
    """argparse type: a whole number of at most 20 digits (its range is checked where it is used).

    Examples
    --------
    >>> int_arg("-3")
    -3
    """
    return _whole(text, "a whole number")


def positive_int_arg(text: str) -> int:
    """argparse type: a whole number >= 1 (of at most 20 digits).

    Examples
    --------
    >>> positive_int_arg("12")
    12
    >>> positive_int_arg("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: 0 is out of range: allowed a whole number >= 1
    """
    n = _whole(text, "a whole number >= 1")
    if n < 1:
        raise argparse.ArgumentTypeError(f"{n} is out of range: allowed a whole number >= 1")
    return n


def finite_float_arg(text: str) -> float:
    """argparse type: a finite number.

    Examples
    --------
    >>> finite_float_arg("-0.5")
    -0.5
    >>> finite_float_arg("nan")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: 'nan' is not a finite number
    """
    try:
        x = float(text) if len(text) <= 64 else math.nan
    except ValueError:
        raise argparse.ArgumentTypeError(f"{_short(text)!r} is not a number") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"{_short(text)!r} is not a finite number")
    return x


def positive_float_arg(text: str) -> float:
    """argparse type: a finite number > 0.

    Examples
    --------
    >>> positive_float_arg("2.5")
    2.5
    >>> positive_float_arg("-1")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: -1 is out of range: allowed a number > 0
    """
    x = finite_float_arg(text)
    if x <= 0:
        raise argparse.ArgumentTypeError(f"{text} is out of range: allowed a number > 0")
    return x


def read_text_arg(path: str) -> tuple[str, str]:
    """Read a text file named on the command line, ``-`` meaning standard input, as UTF-8 (a byte order mark
    skipped); at most :data:`~snnctl.limits.MAX_TEXT_BYTES` bytes either way, refused before the rest is read.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp, "word.snn")
    ...     _ = path.write_bytes("\ufeffnet theta_d -> theta { }".encode("utf-8"))
    ...     text, source = read_text_arg(str(path))
    >>> text, source == str(path)  # the byte order mark is skipped
    ('net theta_d -> theta { }', True)
    """
    from snnctl.limits import MAX_TEXT_BYTES, read_bytes, read_stream

    hint = "a word file is a few hundred characters (docs/limits.md)"
    if path == "-":
        source = "<stdin>"
        stream = getattr(sys.stdin, "buffer", None)
        if stream is None:  # a text stream without bytes underneath (io.StringIO): measured as its UTF-8
            stream = io.BytesIO(sys.stdin.read(MAX_TEXT_BYTES + 1).encode("utf-8", "surrogateescape"))
        data = read_stream(stream, MAX_TEXT_BYTES, source=source, what="standard input", hint=hint)
    else:
        source = str(Path(path))
        data = read_bytes(path, MAX_TEXT_BYTES, what="text file", hint=hint)
    try:
        return data.decode("utf-8").removeprefix("\ufeff"), source
    except UnicodeDecodeError as exc:
        raise InputFileNotFoundError(f"{path if path != '-' else source}: not a UTF-8 text file (byte "
                                     f"{exc.start})") from None


def existing_path(path: str) -> Path:
    """Return ``Path(path)`` or raise a clear error if it is not a file.

    Examples
    --------
    >>> existing_path(__file__).name
    '_common.py'
    >>> existing_path("no-such-file.snn")
    Traceback (most recent call last):
    ...
    snnctl.errors.InputFileNotFoundError: no-such-file.snn: no such file
    """
    p = Path(path)
    if not p.is_file():
        raise InputFileNotFoundError(f"{path}: no such file")
    return p


def print_json(obj: Any) -> None:
    """Print ``obj`` on standard output as JSON, indented by two spaces, and a newline.

    Examples
    --------
    >>> print_json({"dof": "RightKnee.z", "genome": [0, 0]})
    {
      "dof": "RightKnee.z",
      "genome": [
        0,
        0
      ]
    }
    """
    json.dump(obj, sys.stdout, indent=2, sort_keys=False)
    sys.stdout.write("\n")


def load_motion_arg(file: str, units: str | None = None, strict: bool = False) -> Motion:
    """Load a motion named on the command line: a file, or else the name of a bundled clip.

    Examples
    --------
    >>> m = load_motion_arg("walk")  # no file of that name: the bundled clip
    >>> m.name, m.n_frames, m.n_dofs
    ('walk', 39, 31)
    >>> load_motion_arg("nowhere.bvh")
    Traceback (most recent call last):
    ...
    snnctl.errors.InputFileNotFoundError: nowhere.bvh: no such file, and not a bundled clip (0walk_forward, ...
    """
    from snnctl.motion.datasets import BUNDLED, list_bundled, load_bundled
    from snnctl.motion.load import load_motion

    if Path(file).is_file():
        return load_motion(file, units=units, strict=strict)
    if file in BUNDLED:
        return load_bundled(file)
    raise InputFileNotFoundError(f"{file}: no such file, and not a bundled clip ({', '.join(list_bundled())})")
