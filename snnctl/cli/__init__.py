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

__all__ = ["main", "build_parser", "COMMANDS", "COMMAND_MODULES", "one_line"]

#: Every command: the module that registers it and its line in ``snnctl --help``, in the order listed there.
#: Only the module of the command being run is imported (``snnctl --version`` and ``--help`` import none), so a
#: command loads only the layers it uses; ``tests/cli/test_cli_startup.py`` checks these lines against the
#: modules' own.
COMMANDS = {
    "parse": ("snnctl.cli.lang", "parse a word file; print its canonical form, genome and counts"),
    "genome": ("snnctl.cli.lang", "print the canonical word of a genome, e.g. 1,0,1,1,0,15,15"),
    "draw": ("snnctl.cli.lang", "draw a word's network (the paper's Fig. 2B style)"),
    "simulate": ("snnctl.cli.simulate", "simulate a word file or a fitted controller on an input (step, ramp, sine, "
                 "CSV or the controller's own keys)"),
    "motion": ("snnctl.cli.motion", "inspect, plot and convert motion files"),
    "fit": ("snnctl.cli.fit", "fit one controller per DOF of a motion (Algorithm 2)"),
    "reconstruct": ("snnctl.cli.fit", "drive fitted controllers with a motion's triggers; write BVH or glTF"),
    "demo": ("snnctl.cli.fit", "the main job: fit the bundled walk, reconstruct it and a variant"),
    "export": ("snnctl.cli.export", "export fitted controllers: NIR graphs, Brian2 scripts or graph JSON"),
    "synthesize": ("snnctl.cli.synthesize", "motion from keyframes: the controllers make the in-betweens"),
    "studio": ("snnctl.cli.studio",
               "open the interactive studio (3D reference and reconstruction, trigger editing, retraining)"),
}

# Sub-command modules, in the order ``snnctl --help`` lists them. Every one must import: a missing module is a
# broken installation, not an optional layer.
COMMAND_MODULES = list(dict.fromkeys(module for module, _ in COMMANDS.values()))


def build_parser(command: str | None = None, *, lazy: bool = False) -> argparse.ArgumentParser:
    """Return the top-level :class:`argparse.ArgumentParser`.

    Every command module of :data:`COMMAND_MODULES` is imported and registers its commands; with ``lazy``,
    only the module of ``command`` (none if ``command`` is ``None`` or unknown), and every other command is
    listed by its line of :data:`COMMANDS`: all that ``snnctl --help`` shows and argparse needs to pick the
    command.

    Examples
    --------
    >>> build_parser("genome", lazy=True).parse_args(["genome", "0,0,0,0,0,5,5"]).command
    'genome'
    """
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
    if not lazy:
        for name in COMMAND_MODULES:
            importlib.import_module(name).register(sub)
        return parser
    chosen = COMMANDS[command][0] if command in COMMANDS else None
    for name, (module, line) in COMMANDS.items():
        if module == chosen:
            importlib.import_module(module).register(sub)  # all of its commands, in their order
            chosen = None
        elif name not in sub.choices:
            stub = sub.add_parser(name, help=line, add_help=False)
            stub.add_argument("rest", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
            stub.set_defaults(func=None)
    return parser


def _command(argv: Sequence[str]) -> str | None:
    """The command word of a command line: the first word that is not a top-level option (those take no value)."""
    words = iter(argv)
    for word in words:
        if word == "--":
            return next(words, None)
        if not word.startswith("-"):
            return word
    return None


def one_line(text: str) -> str:
    """``text`` as one printable line: control characters escaped (``\\n``, ``\\x00``), non-UTF-8 bytes of a file
    name as ``\\xNN``.

    Examples
    --------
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
    """Run the command line; return the exit status.

    Examples
    --------
    >>> main(["genome", "0,0,0,0,0,1,1", "--line"])
    net theta_d -> theta { bus + { ff eN => syn MN[1] } bus - { ff eN => syn MN[1] } }
    0

    A user's mistake is one line on standard error (shown here on standard output) and status 2:

    >>> import contextlib
    >>> with contextlib.redirect_stderr(sys.stdout):
    ...     main(["genome", "0,0,0,0,0,2,2"])
    snnctl genome: error: gene 6 (n+) is 2; allowed pool sizes are 1, 5, 10, 15, 20, 35, 50
    2
    """
    with catch_signals() as got:
        args: argparse.Namespace | None = None
        try:
            words = sys.argv[1:] if argv is None else list(argv)
            try:
                args = build_parser(_command(words), lazy=True).parse_args(words)
                if args.func is None:  # a command only listed: parse again with every command's own parser
                    args = build_parser().parse_args(words)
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
