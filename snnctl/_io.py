"""Atomic file writes: a temporary file in the same folder, then a rename.

A reader never sees a half-written file, and an interrupted write leaves the old
file as it was. The file gets the permissions a plain ``open(path, "w")`` would
give: those of the file it replaces, or ``0o666`` less the process umask for a
new one (not the ``0o600`` of :func:`tempfile.mkstemp`).
A reader never sees a half-written file, and an interrupted or failed write (a full disk, a read-only
filesystem, a folder one may not write to) leaves the old file as it was and raises
:class:`~snnctl.errors.OutputFileError` naming the path and the reason.

Examples
--------
>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> atomic_write_text(d / "a.txt", "hello")
>>> (d / "a.txt").read_text()
'hello'
>>> check_output(d / "a.txt", inputs=[d / "a.txt"])
Traceback (most recent call last):
...
snnctl.errors.OutputFileError: ...a.txt: the output is also an input; it would be overwritten: choose another...
"""

from __future__ import annotations

import os
import stat
import tempfile
import threading
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from snnctl._types import StrPath
from snnctl.errors import OutputFileError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["make_output_folder", "figure_bytes", "save_figure", "atomic_write_bytes", "atomic_write_text",
           "check_output", "check_writable_folder", "same_file"]

_umask_lock = threading.Lock()


def _umask() -> int:
    with _umask_lock:  # reading the umask means setting it; keep other threads out meanwhile
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def _mode_for(path: Path) -> int:
    try:
        return stat.S_IMODE(path.stat().st_mode)
    except FileNotFoundError:
        return 0o666 & ~_umask()


def _fail(path: StrPath, exc: OSError) -> OutputFileError:
    reason = exc.strerror or str(exc)
    return OutputFileError(f"{path}: cannot write ({reason}); choose a place you can write to")


def atomic_write_bytes(path: StrPath, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise _fail(path, exc) from None
    try:
        try:  # keep an existing file's permissions; a new file gets the usual ones (mkstemp's are 0600)
            mode = path.stat().st_mode & 0o7777
        except OSError:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(exc, OSError) and not isinstance(exc, OutputFileError):
            raise _fail(path, exc) from None
        raise


def atomic_write_text(path: StrPath, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def same_file(a: StrPath, b: StrPath) -> bool:
    """Whether paths ``a`` and ``b`` name the same file (following links; a missing file by its full path)."""
    pa, pb = Path(a), Path(b)
    try:
        return os.path.samefile(pa, pb)
    except OSError:
        return pa.resolve() == pb.resolve()


def check_output(path: StrPath, *, inputs: Iterable[StrPath | None] = ()) -> None:
    """Refuse an output ``path`` that is one of the ``inputs`` or an existing folder, before any work starts."""
    p = Path(path)
    for src in inputs:
        if src is not None and same_file(p, src):
            raise OutputFileError(f"{path}: the output is also an input; it would be overwritten: "
                                  "choose another output file")
    if p.is_dir():
        raise OutputFileError(f"{path}: is a folder; give a file name to write")
    check_writable_folder(p.parent, path)


def check_writable_folder(folder: StrPath, what: StrPath | None = None) -> None:
    """Refuse, before any work, a folder that cannot be created or written in (probed with a temporary file)."""
    what = folder if what is None else what
    f = Path(folder)
    while not f.exists() and f != f.parent:
        f = f.parent
    if not f.is_dir():
        raise OutputFileError(f"{what}: cannot write ({f} is not a folder); choose a place you can write to")
    try:
        with tempfile.TemporaryFile(dir=f):
            pass
    except OSError as exc:
        raise _fail(what, exc) from None


def make_output_folder(folder: StrPath, *, not_a_folder: str) -> Path:
    """Create the output folder ``folder`` (refusing a file there, with ``not_a_folder`` as the reason, or a place
    one cannot write to) and return it."""
    f = Path(folder)
    if f.exists() and not f.is_dir():
        raise OutputFileError(f"{folder}: {not_a_folder}")
    check_writable_folder(f)
    try:
        f.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputFileError(f"{folder}: cannot create the folder ({exc.strerror or exc})") from None
    return f


def figure_bytes(fig: Figure, *, format: str = "png", dpi: int = 100, tight: bool = False) -> bytes:
    """The encoded image of a matplotlib figure; a pyplot figure is closed afterwards (no figure piles up)."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format=format, dpi=dpi, bbox_inches="tight" if tight else None)
    try:
        import matplotlib.pyplot as plt

        plt.close(fig)
    except Exception:  # noqa: BLE001 - a Figure made without pyplot has nothing to close
        pass
    return buf.getvalue()


def save_figure(fig: Figure, path: StrPath, *, format: str | None = None, dpi: int = 100, tight: bool = False) -> None:
    """Write a matplotlib figure to ``path`` atomically (the format from the file's extension by default)."""
    fmt = format or Path(path).suffix.lower().lstrip(".") or "png"
    atomic_write_bytes(path, figure_bytes(fig, format=fmt, dpi=dpi, tight=tight))
