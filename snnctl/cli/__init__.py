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
keeps its traceback and exits with status 1.
taking the parsed arguments and returning an exit status. Any
:class:`~snnctl.errors.SnnctlError` becomes one message on standard error and
exit status 2; so do argparse's own usage errors. Any
:class:`~snnctl.errors.SnnctlWarning` (imperfect input read leniently) is
printed as one line ``snnctl CMD: warning: ...``.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import traceback
import warnings
from collections.abc import Sequence

from snnctl import __version__
from snnctl.errors import SnnctlError, SnnctlWarning

__all__ = ["main", "build_parser", "COMMAND_MODULES"]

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
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def _user_error(exc):
    """The message of an exception a user caused, or ``None`` for a bug."""
    if isinstance(exc, SnnctlError):
        return str(exc)
    if isinstance(exc, OSError) and not isinstance(exc, BrokenPipeError) and exc.filename is not None:
        return f"{exc.filename}: {exc.strerror or exc}"
    return None


def _terminate(signum, frame):  # SIGTERM unwinds like Ctrl-C: finally blocks stop the workers
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # a usage error (argparse printed it) is a status; --help and --version exit
        if exc.code in (0, None):
            raise
        return exc.code if isinstance(exc.code, int) else 2
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        previous = signal.signal(signal.SIGTERM, _terminate)
    except ValueError:  # not the main thread
        previous = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always", SnnctlWarning)
            shown = warnings.showwarning

            def show(message, category, filename, lineno, file=None, line=None):
                if issubclass(category, SnnctlWarning):
                    print(f"snnctl {args.command}: warning: {message}", file=sys.stderr)
                else:
                    shown(message, category, filename, lineno, file, line)

            warnings.showwarning = show
            return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print(f"snnctl {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception as exc:
        message = _user_error(exc)
        if message is None:
            raise
        if args.debug:
            traceback.print_exc()
        print(f"snnctl {args.command}: error: {message}", file=sys.stderr)
        return 2
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
