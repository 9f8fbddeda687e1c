"""The ``snnctl`` command line.

Each sub-command lives in its own module of this package and exposes
``register(subparsers)``, which adds its parser and sets ``func`` to a function
taking the parsed arguments and returning an exit status.

There is one error path. Every failure a user can cause — a
:class:`~snnctl.errors.SnnctlError` (bad input, a job over the limits of
``docs/limits.md``, an output that cannot be written), an ``OSError`` on a file
the user named, argparse's own usage errors — ends with one line
``snnctl CMD: error: ...`` on standard error and exit status 2, without a
traceback (``snnctl --debug CMD ...`` shows it). Anything else is a bug: it
keeps its traceback and exits with status 1. Any
:class:`~snnctl.errors.SnnctlWarning` (imperfect input read leniently) is
printed as one line ``snnctl CMD: warning: ...``.

The line is always one line and always printable: control characters in it (a
file name with a newline) are escaped, and bytes of a file name that are not
UTF-8 are shown as ``\\xNN`` (a parse error's context lines below its message
are kept as they are). Standard output replaces what its encoding cannot show
instead of failing.

SIGINT (Ctrl-C) and SIGTERM end a command with one line ``snnctl CMD:
interrupted`` (a command may say more, e.g. how to resume) and exit status 130
or 143 (128 plus the signal's number); files being written are finished first,
so every file is whole.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import importlib
import signal
import sys
import traceback
import warnings
from collections.abc import Callable, Sequence
from typing import Any

from snnctl import __version__
from snnctl._io import Interrupted, catch_signals, path_text
from snnctl.errors import SnnctlError, SnnctlWarning, WordSyntaxError

__all__ = ["main", "build_parser", "COMMAND_MODULES", "one_line"]

# Sub-command modules, in the order ``snnctl --help`` lists them. Every one must import: a missing module is a
# broken installation, not an optional layer.
COMMAND_MODULES = [
    "snnctl.cli.lang",
    "snnctl.cli.simulate",
    "snnctl.cli.motion",
    "snnctl.cli.fit",
    "snnctl.cli.export",
    "snnctl.cli.synthesize",
    "snnctl.cli.studio",
]


def build_parser() -> argparse.ArgumentParser:
    """Return the top-level :class:`argparse.ArgumentParser`."""
    parser = argparse.ArgumentParser(
        prog="snnctl",
        description="Spiking-neural-network joint controllers for 3D character motion (Polykretis et al. 2023).",
        epilog="examples:\n  snnctl demo\n  snnctl parse examples/words/fig2_b2.snn\n  snnctl fit walk -o walk.json\n"
               "  snnctl studio\n\n`snnctl COMMAND --help` describes each command, with examples.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"snnctl {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def one_line(text: str) -> str:
    """``text`` as one printable line: control characters escaped (``\\n``, ``\\x00``), non-UTF-8 bytes of a file
    name as ``\\xNN``.

    >>> one_line("bad\\nname.bvh: no such file")
    'bad\\\\nname.bvh: no such file'
    """
    text = path_text(text)
    return "".join(ch if ch.isprintable() or ch == " " else repr(ch)[1:-1] for ch in text)


def _message(exc: BaseException) -> str:
    """The one-line message of an exception a user caused (a parse error keeps its context lines below)."""
    if isinstance(exc, WordSyntaxError):  # message, then the offending line with a caret under it
        head, sep, context = str(exc).partition("\n")
        return one_line(head) + sep + path_text(context)
    return one_line(str(exc))


def _user_error(exc: BaseException) -> str | None:
    """The message of an exception a user caused, or ``None`` for a bug."""
    if isinstance(exc, SnnctlError):
        return _message(exc)
    if isinstance(exc, OSError) and not isinstance(exc, BrokenPipeError) and exc.filename is not None:
        return one_line(f"{exc.filename}: {exc.strerror or exc}")
    return None


def _say(line: str) -> None:
    """Write ``line`` to standard error; it cannot fail to encode (a stream that cannot show a character gets
    its escape)."""
    stream = sys.stderr
    encoding = getattr(stream, "encoding", None) or "utf-8"
    try:
        stream.write(line.encode(encoding, "backslashreplace").decode(encoding) + "\n")
        stream.flush()
    except (OSError, ValueError):  # standard error closed: nowhere left to say it
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    with catch_signals() as got:
        args: argparse.Namespace | None = None
        try:
            parser = build_parser()
            try:
                args = parser.parse_args(argv)
            except SystemExit as exc:  # a usage error (argparse printed it) is a status; --help and --version exit
                if exc.code in (0, None):
                    raise
                return exc.code if isinstance(exc.code, int) else 2
            got.message = _interrupted(args)
            return _run(args, lambda: got.signum is not None)
        except BaseException as exc:
            if got.signum is None and not isinstance(exc, KeyboardInterrupt):
                raise
            # an interruption, whatever it became on its way out of compiled code (numba gives SystemError)
            signum = got.signum or (exc.signum if isinstance(exc, Interrupted) else signal.SIGINT)
            _say(_interrupted(args))
            _quiet_pool_exit()
            return 128 + int(signum)


def _quiet_pool_exit() -> None:
    """Keep the interrupted command's one line the last: after a process pool was stopped mid-fit, Python 3.11's
    ``concurrent.futures`` exit handler may write to the pool's wake-up pipe after it was closed and print
    "Exception ignored ... Bad file descriptor" at shutdown (3.12 checks for a closed pipe first). Only that
    error (an ``OSError`` EBADF reported as unraisable) is dropped; every other unraisable error is shown."""
    previous = sys.unraisablehook

    def hook(unraisable: Any) -> None:
        if not (isinstance(unraisable.exc_value, OSError) and unraisable.exc_value.errno == errno.EBADF):
            previous(unraisable)

    sys.unraisablehook = hook


def _interrupted(args: argparse.Namespace | None) -> str:
    """The line an interrupted command ends with (a command's ``interrupted`` default may say how to resume)."""
    command = "snnctl" if args is None else f"snnctl {args.command}"
    return f"{command}: {getattr(args, 'interrupted', 'interrupted')}"


def _run(args: argparse.Namespace, interrupted: Callable[[], bool]) -> int:
    command = f"snnctl {args.command}"
    out = sys.stdout
    errors = getattr(out, "errors", None)
    if errors == "strict" and hasattr(out, "reconfigure"):  # print a non-UTF-8 file name instead of failing
        out.reconfigure(errors="backslashreplace")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always", SnnctlWarning)
            shown = warnings.showwarning

            def show(message: Any, category: Any, filename: Any, lineno: Any, file: Any = None,
                     line: Any = None) -> None:
                if issubclass(category, SnnctlWarning):
                    _say(f"{command}: warning: {one_line(str(message))}")
                else:
                    shown(message, category, filename, lineno, file, line)

            warnings.showwarning = show
            return int(args.func(args) or 0)
    except BrokenPipeError:
        return 0
    except Exception as exc:
        message = _user_error(exc)
        if message is None or interrupted():  # an error a signal caused is the interruption, said by main
            raise
        if args.debug:
            traceback.print_exc()
        _say(f"{command}: error: {message}")
        return 2
    finally:
        if errors == "strict" and hasattr(out, "reconfigure"):
            with contextlib.suppress(OSError, ValueError):
                out.reconfigure(errors="strict")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
