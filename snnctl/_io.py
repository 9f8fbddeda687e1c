"""Files out of snnctl: atomic writes, outputs checked before any work, and interruptions that leave them whole.

A reader never sees a half-written file: every write goes to a temporary file in the same folder, then a
rename. An interrupted or failed write (a full disk, a read-only filesystem, a folder one may not write to)
leaves the old file as it was, removes its temporary file and raises :class:`~snnctl.errors.OutputFileError`
naming the path and the reason. The file gets the permissions a plain ``open(path, "w")`` would give: those
of the file it replaces, or ``0o666`` less the process umask for a new one (not the ``0o600`` of
:func:`tempfile.mkstemp`).

:func:`check_output` refuses, before any work starts, an output that would replace an input (the same path, a
symbolic or hard link to it), a folder, a name ending in a path separator (a folder, for a command that writes
one file), a device, fifo or socket (``/dev/null``: the rename would replace the device node itself), or a
place one cannot write to.

:func:`catch_signals` turns SIGINT and SIGTERM into :class:`Interrupted` (a :class:`KeyboardInterrupt`) in the
main thread. A signal that arrives while a file is being written is held until the rename is done, so an
interruption never leaves a temporary file or a file of neither version behind.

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
>>> check_output(f"{d}/new/")
Traceback (most recent call last):
...
snnctl.errors.OutputFileError: ...new/: ends with a path separator, so it names a folder; give a file name...
"""

from __future__ import annotations

import contextlib
import os
import signal
import stat
import tempfile
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from snnctl._types import StrPath
from snnctl.errors import InputFileNotFoundError, OutputFileError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["make_output_folder", "figure_bytes", "save_figure", "atomic_write_bytes", "atomic_write_text",
           "check_output", "check_input_file", "check_writable_folder", "same_file", "names_a_folder", "path_text",
           "Interrupted", "catch_signals", "WATCH_THREAD"]

_umask_lock = threading.Lock()


def _umask() -> int:
    with _umask_lock:  # reading the umask means setting it; keep other threads out meanwhile
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def _mode_for(path: Path) -> int:
    try:
        return stat.S_IMODE(path.stat().st_mode)
    except OSError:
        return 0o666 & ~_umask()


def _fail(path: StrPath, exc: OSError) -> OutputFileError:
    reason = exc.strerror or str(exc)
    return OutputFileError(f"{path}: cannot write ({reason}); choose a place you can write to")


class Interrupted(KeyboardInterrupt):
    """SIGINT (Ctrl-C) or SIGTERM, raised in the main thread by the handler of :func:`catch_signals`.

    Attributes
    ----------
    signum : int
        The signal; the command line exits with ``128 + signum`` (130 for SIGINT, 143 for SIGTERM).

    Examples
    --------
    >>> import signal
    >>> e = Interrupted(signal.SIGTERM)
    >>> int(e.signum), str(e), isinstance(e, KeyboardInterrupt)
    (15, 'SIGTERM', True)
    """

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


class _Signals:
    """What :func:`catch_signals` saw: the first signal, and one held back while a file is written."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self.held: int | None = None
        self.writing = 0  # atomic writes in progress in the main thread
        self.message = "snnctl: interrupted"  # what the watchdog says if it must end the process

    def handler(self, signum: int, frame: Any) -> None:
        if self.signum is None:
            self.signum = signum
        if self.writing:
            self.held = signum
            return
        raise Interrupted(signum)

    def watch(self, fd: int, grace: float, caught: frozenset[int]) -> None:
        """Read the signals the C-level handler writes to ``fd``; end the process if the main thread does not
        take one of ``caught`` within ``grace`` seconds (it is inside compiled code that never returns to
        Python: a numba loop, a long NumPy call) — no file is being written then, or :attr:`writing` would say
        so. A 0 byte (or a closed pipe) ends the watch."""
        try:
            self._watch(fd, grace, caught)
        finally:
            os.close(fd)

    def _watch(self, fd: int, grace: float, caught: frozenset[int]) -> None:
        import sys
        import time

        while True:
            try:
                data = os.read(fd, 64)
            except OSError:
                return
            if not data or 0 in data:
                return
            signums = [b for b in data if b in caught]  # other handlers (SIGALRM, SIGCHLD) write here too
            if not signums:
                continue
            deadline = time.monotonic() + grace
            while time.monotonic() < deadline and self.signum is None:
                time.sleep(0.05)
            while self.writing:  # a write waits for the disk (fsync); the handler runs once it is done
                time.sleep(0.05)
            if self.signum is None:
                for stream in (sys.stdout, sys.stderr):
                    with contextlib.suppress(Exception):
                        stream.flush()
                with contextlib.suppress(Exception):
                    os.write(2, (self.message + "\n").encode("utf-8", "backslashreplace"))
                os._exit(128 + signums[0])


_SIGNALS: list[_Signals] = []  # the innermost catch_signals() is the last

#: The name of :func:`catch_signals`' watchdog thread (it only waits on a pipe: forking beside it is safe).
WATCH_THREAD = "snnctl-signal-watch"

_AT_FORK: list[bool] = []


def _reset_in_forked_children() -> None:
    """A forked child (a pool worker) gets its own signals: not its parent's wakeup pipe, whose watchdog would
    take a signal the child received for one the parent did, nor its parent's held-back interruptions."""
    if _AT_FORK or not hasattr(os, "register_at_fork"):
        return

    def in_child() -> None:
        _SIGNALS.clear()
        with contextlib.suppress(ValueError, OSError):
            signal.set_wakeup_fd(-1)

    os.register_at_fork(after_in_child=in_child)
    _AT_FORK.append(True)


@contextlib.contextmanager
def catch_signals(*, grace: float = 2.0) -> Iterator[_Signals]:
    """Raise :class:`Interrupted` on SIGINT and SIGTERM in the main thread while the block runs.

    Yields an object whose ``signum`` is the first signal received (``None`` until then): an exception that a
    signal caused on its way out of compiled code (numba, NumPy) may reach the caller as something other than
    :class:`Interrupted`, and ``signum`` tells it that it was an interruption all the same. A signal arriving
    during :func:`atomic_write_bytes` is raised once the file is in place. A signal the process ignores
    (``nohup``, a shell's background job) stays ignored. Off the main thread, nothing is installed.

    Python runs a signal handler only between bytecodes, so a long call into compiled code would keep the
    interruption waiting until it returns. A watchdog thread learns of every signal at once (through
    :func:`signal.set_wakeup_fd`); if the handler has not run ``grace`` seconds later, it writes the yielded
    object's ``message`` to standard error and ends the process with status ``128 + signum``. (This needs the
    compiled code to release the GIL, as the simulator's numba kernel does, ``nogil=True``.) No file is being
    written then: a write holds the signal back in Python code, where the handler runs.

    Examples
    --------
    >>> with catch_signals() as got:
    ...     pass
    >>> got.signum is None
    True
    """
    state = _Signals()
    previous: dict[int, Any] = {}
    wakeup: tuple[int, int] | None = None
    old_fd = -1
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            old = signal.getsignal(sig)
            if old is not signal.SIG_IGN:
                previous[sig] = old
                signal.signal(sig, state.handler)
        if previous:
            _reset_in_forked_children()
            r, w = os.pipe()
            os.set_blocking(w, False)
            try:
                old_fd = signal.set_wakeup_fd(w, warn_on_full_buffer=False)
            except (ValueError, OSError):  # a platform whose wakeup fd must be a socket: no watchdog
                os.close(r)
                os.close(w)
            else:
                wakeup = (r, w)
                threading.Thread(target=state.watch, args=(r, grace, frozenset(int(s) for s in previous)),
                                 daemon=True, name=WATCH_THREAD).start()
    _SIGNALS.append(state)
    try:
        yield state
    finally:
        _SIGNALS.remove(state)
        if wakeup is not None:
            signal.set_wakeup_fd(old_fd)
            with contextlib.suppress(OSError):
                os.write(wakeup[1], b"\0")  # the watchdog stops and closes its end
            os.close(wakeup[1])
        for signum, handler in previous.items():
            signal.signal(signum, handler if handler is not None else signal.SIG_DFL)


@contextlib.contextmanager
def _whole() -> Iterator[None]:
    """Hold back :func:`catch_signals`' interruptions in the main thread until the block is done."""
    state = _SIGNALS[-1] if _SIGNALS and threading.current_thread() is threading.main_thread() else None
    if state is None:
        yield
        return
    state.writing += 1
    try:
        yield
    finally:
        state.writing -= 1
        if not state.writing and state.held is not None:
            signum, state.held = state.held, None
            raise Interrupted(signum)


def atomic_write_bytes(path: StrPath, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = tempfile.TemporaryDirectory()
    >>> p = pathlib.Path(d.name) / "sub" / "a.bin"
    >>> atomic_write_bytes(p, b"abc")
    >>> p.read_bytes(), [f.name for f in p.parent.iterdir()]
    (b'abc', ['a.bin'])
    >>> d.cleanup()
    """
    path = Path(path)
    with _whole():
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        except OSError as exc:
            raise _fail(path, exc) from None
        try:
            os.chmod(tmp, _mode_for(path))  # keep an existing file's permissions; mkstemp's are 0600
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, path)
        except BaseException as exc:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
            if isinstance(exc, OSError) and not isinstance(exc, OutputFileError):
                raise _fail(path, exc) from None
            raise


def atomic_write_text(path: StrPath, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = tempfile.TemporaryDirectory()
    >>> p = pathlib.Path(d.name) / "a.txt"
    >>> atomic_write_text(p, "θ = 0.5")
    >>> p.read_text(encoding="utf-8"), len(p.read_bytes())
    ('θ = 0.5', 8)
    >>> d.cleanup()
    """
    atomic_write_bytes(path, text.encode("utf-8"))


def same_file(a: StrPath, b: StrPath) -> bool:
    """Whether paths ``a`` and ``b`` name the same file (following links; a missing file by its full path).

    Examples
    --------
    >>> same_file(".", "./."), same_file("a.txt", "./a.txt"), same_file("a.txt", "b.txt")
    (True, True, False)
    """
    pa, pb = Path(a), Path(b)
    try:
        return os.path.samefile(pa, pb)
    except (OSError, ValueError):
        return pa.resolve() == pb.resolve()


def path_text(text: StrPath) -> str:
    """``text`` (a path, or a name made from one) as text any file or message can hold: the bytes of a file name
    that is not UTF-8 (which Python decodes to lone surrogates) written ``\\xNN``, as is any other character
    UTF-8 cannot encode.

    Examples
    --------
    >>> import os
    >>> path_text(os.fsdecode(b"walk\\xff.bvh"))
    'walk\\\\xff.bvh'
    """
    text = os.fspath(text)
    try:
        return text.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")
    except UnicodeEncodeError:  # a lone surrogate that is not an escaped byte
        return text.encode("utf-8", "backslashreplace").decode("utf-8")


def names_a_folder(path: StrPath) -> bool:
    """Whether the text of ``path`` names a folder whatever exists there: it ends with a path separator or is
    ``.`` or ``..``, or ends with ``/.`` or ``/..`` (which :class:`pathlib.Path` would otherwise drop).

    Examples
    --------
    >>> names_a_folder("out/"), names_a_folder("out/."), names_a_folder("out.json")
    (True, True, False)
    """
    text = os.fspath(path)
    seps = tuple(s for s in (os.sep, os.altsep) if s)
    return text.endswith(seps) or os.path.basename(text) in (".", "..")


def _kind(mode: int) -> str:
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISFIFO(mode):
        return "a fifo (named pipe)"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def check_output(path: StrPath, *, inputs: Iterable[StrPath | None] = ()) -> None:
    """Refuse an output ``path`` before any work starts (see the module docstring for what is refused).

    Examples
    --------
    >>> check_output("")
    Traceback (most recent call last):
    ...
    snnctl.errors.OutputFileError: the output file name is empty; give a file name to write
    >>> check_output("out/")
    Traceback (most recent call last):
    ...
    snnctl.errors.OutputFileError: out/: ends with a path separator, so it names a folder; give a file name to ...
    """
    text = os.fspath(path)
    if not text:
        raise OutputFileError("the output file name is empty; give a file name to write")
    if "\0" in text:
        raise OutputFileError(f"{text!r}: a file name cannot hold a NUL character; give another file name")
    if names_a_folder(text):
        raise OutputFileError(f"{text}: ends with a path separator, so it names a folder; give a file name to "
                              "write (this command writes one file)")
    p = Path(text)
    for src in inputs:
        if src is not None and same_file(p, src):
            raise OutputFileError(f"{text}: the output is also an input; it would be overwritten: "
                                  "choose another output file")
    try:
        mode = p.stat().st_mode
    except OSError:
        mode = None
    if mode is not None and stat.S_ISDIR(mode):
        raise OutputFileError(f"{text}: is a folder; give a file name to write")
    if mode is not None and not stat.S_ISREG(mode):
        raise OutputFileError(f"{text}: is {_kind(mode)}, not a file one can replace; give a file name to write")
    check_writable_folder(p.parent, text)


def check_input_file(path: StrPath, what: str = "file") -> Path:
    """Refuse an input that exists but is a folder, a device, a fifo or a socket (reading a fifo would wait for
    a writer forever); return it as a :class:`~pathlib.Path`. A missing one is left to the reader.

    Examples
    --------
    >>> check_input_file("/")
    Traceback (most recent call last):
    ...
    snnctl.errors.InputFileNotFoundError: /: is a folder, not a file; give a file
    """
    p = Path(path)
    try:
        mode = p.stat().st_mode
    except (OSError, ValueError):
        return p
    if stat.S_ISDIR(mode):
        raise InputFileNotFoundError(f"{path}: is a folder, not a {what}; give a {what}")
    if not stat.S_ISREG(mode):
        raise InputFileNotFoundError(f"{path}: is {_kind(mode)}, not a {what}; give a {what}")
    return p


def check_writable_folder(folder: StrPath, what: StrPath | None = None) -> None:
    """Refuse, before any work, a folder that cannot be created or written in (probed with a temporary file).

    Examples
    --------
    >>> import tempfile
    >>> d = tempfile.TemporaryDirectory()
    >>> check_writable_folder(d.name + "/not/yet/made")
    >>> open(d.name + "/f", "w").close()
    >>> try:
    ...     check_writable_folder(d.name + "/f/sub", "out.json")
    ... except OutputFileError as e:
    ...     print(str(e).split(" (")[0])
    out.json: cannot write
    >>> d.cleanup()
    """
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
    one cannot write to) and return it.

    Examples
    --------
    >>> import tempfile
    >>> d = tempfile.TemporaryDirectory()
    >>> make_output_folder(d.name + "/run", not_a_folder="not a folder").is_dir()
    True
    >>> open(d.name + "/f", "w").close()
    >>> try:
    ...     make_output_folder(d.name + "/f", not_a_folder="is a file; give a folder")
    ... except OutputFileError as e:
    ...     print(str(e).endswith("/f: is a file; give a folder"))
    True
    >>> d.cleanup()
    """
    if not os.fspath(folder):
        raise OutputFileError("the output folder name is empty; give a folder")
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
    """The encoded image of a matplotlib figure; a pyplot figure is closed afterwards (no figure piles up).

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> png = figure_bytes(Figure(figsize=(1, 1)), dpi=20)
    >>> png[1:4]
    b'PNG'
    """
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
    """Write a matplotlib figure to ``path`` atomically (the format from the file's extension by default).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from matplotlib.figure import Figure
    >>> d = tempfile.TemporaryDirectory()
    >>> save_figure(Figure(figsize=(1, 1)), pathlib.Path(d.name) / "f.svg")
    >>> (pathlib.Path(d.name) / "f.svg").read_text().startswith("<?xml")
    True
    >>> d.cleanup()
    """
    fmt = format or Path(path).suffix.lower().lstrip(".") or "png"
    atomic_write_bytes(path, figure_bytes(fig, format=fmt, dpi=dpi, tight=tight))
