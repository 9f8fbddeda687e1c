"""What the motion readers share: reading a file within the limits, decoding it, naming the format it looks like,
lenient quirks, and walking lines without splitting a whole file at once.

Examples
--------
>>> decode_text(b"\\xef\\xbb\\xbfHIERARCHY\\n", "a.bvh", "BVH")
'HIERARCHY\\n'
>>> [(no, line) for no, _, line in lines_from("a\\n\\n  b\\n", 0)]
[(1, 'a'), (3, '  b')]
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Iterator

from snnctl._types import StrPath
from snnctl.errors import MotionFormatError, MotionWarning
from snnctl.limits import MAX_LINE_CHARS, MAX_MOTION_BYTES, check_limit, read_bytes

__all__ = ["read_text", "decode_text", "sniff", "quirk", "lines_from", "shown"]

# a non-blank line, from its start to its end (without the newline)
_LINE = re.compile(r"^[^\S\n]*\S[^\n]*", re.MULTILINE)


def shown(text: str, n: int = 40) -> str:
    """``repr`` of ``text``, cut to ``n`` characters for a message.

    Examples
    --------
    >>> shown("x" * 100, 5)
    "'xxxxx'... (100 characters)"
    """
    return repr(text) if len(text) <= n else f"{text[:n]!r}... ({len(text):,} characters)"


def decode_text(data: bytes, source: str, kind: str) -> str:
    """``data`` as UTF-8 text (a byte order mark skipped); :class:`MotionFormatError` naming the line otherwise.

    Examples
    --------
    >>> decode_text("ROOT Hip".encode("utf-8"), "a.bvh", "BVH")
    'ROOT Hip'
    >>> decode_text(b"ok\\n\\xff", "a.bvh", "BVH")
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionFormatError: a.bvh:2: not a UTF-8 text file (byte 3); expected a BVH file
    """
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise MotionFormatError(f"{source}:1: the file is UTF-16 text; save it as UTF-8 (expected a {kind} file)")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise MotionFormatError(f"{source}:{line}: not a UTF-8 text file (byte {exc.start}); "
                                f"expected a {kind} file") from None
    return text[1:] if text.startswith("\ufeff") else text


def read_text(path: StrPath, kind: str, *, limit: int | None = None) -> str:
    """The text of motion file ``path`` (at most ``limit`` bytes, by default
    :data:`~snnctl.limits.MAX_MOTION_BYTES`): clear errors for a missing, too large or non-UTF-8 file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = tempfile.TemporaryDirectory()
    >>> p = pathlib.Path(d.name) / "a.bvh"
    >>> _ = p.write_bytes(b"HIERARCHY")
    >>> read_text(p, "BVH")
    'HIERARCHY'
    >>> read_text(p, "BVH", limit=4)
    Traceback (most recent call last):
    ...
    snnctl.errors.ResourceLimitError: ...a.bvh: size of the BVH file: 9 bytes is over the limit of 4 bytes; ...
    >>> d.cleanup()
    """
    data = read_bytes(path, MAX_MOTION_BYTES if limit is None else limit, what=f"{kind} file",
                      hint="cut the motion into shorter takes (docs/limits.md)")
    return decode_text(data, str(path), kind)


def sniff(text: str, expected: str | None = None) -> str:
    """A hint naming the format ``text`` looks like (if not ``expected``), for wrong-extension errors.

    Examples
    --------
    >>> sniff('  {"Frames": []}')
    ' (the file looks like JSON, e.g. a DeepMimic clip: use a .txt/.json name)'
    """
    head = text[:4096].lstrip()[:200]
    if head.startswith("{") or head.startswith("["):
        return "" if expected == "json" else " (the file looks like JSON, e.g. a DeepMimic clip: use a .txt/.json name)"
    if head.startswith("HIERARCHY"):
        return "" if expected == "bvh" else " (the file looks like BVH: use a .bvh name)"
    if expected != "csv" and "," in head.split("\n", 1)[0]:
        return " (the file looks like CSV: use a .csv name)"
    return ""


def quirk(strict: bool, where: str, problem: str, action: str, stacklevel: int = 3) -> None:
    """Warn that ``problem`` at ``where`` was handled by ``action``, or refuse it when ``strict``.

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as got:
    ...     warnings.simplefilter("always")
    ...     quirk(False, "a.bvh:7", "a tab in a name", "read as a space")
    >>> str(got[0].message)
    'a.bvh:7: a tab in a name; read as a space'
    >>> quirk(True, "a.bvh:7", "a tab in a name", "read as a space")
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionFormatError: a.bvh:7: a tab in a name (refused: strict reading)
    """
    if strict:
        raise MotionFormatError(f"{where}: {problem} (refused: strict reading)")
    warnings.warn(MotionWarning(f"{where}: {problem}; {action}"), stacklevel=stacklevel)


def lines_from(text: str, pos: int, line: int = 1, *, source: str = "<string>") -> Iterator[tuple[int, int, str]]:
    """The non-blank lines of ``text`` from offset ``pos`` (the start of line number ``line``), lazily.

    Yields ``(line number, offset of the line's end, line)``; blank lines are skipped without a Python step each.
    A line over :data:`~snnctl.limits.MAX_LINE_CHARS` is refused before it is copied.

    Examples
    --------
    >>> text = "HIERARCHY\\n\\nROOT Hip\\n"
    >>> list(lines_from(text, 0))
    [(1, 9, 'HIERARCHY'), (3, 19, 'ROOT Hip')]
    >>> list(lines_from(text, 11, 3))
    [(3, 19, 'ROOT Hip')]
    """
    last = pos
    for m in _LINE.finditer(text, pos):
        line += text.count("\n", last, m.start())
        last = m.start()
        check_limit(f"characters of line {line}", m.end() - m.start(), MAX_LINE_CHARS,
                    "a motion file has one frame per line", source=source)
        yield line, m.end(), m.group()
