"""The ``snnctl`` command line.

Each sub-command lives in its own module of this package and exposes
``register(subparsers)``, which adds its parser and sets ``func`` to a function
taking the parsed arguments and returning an exit status. Any
:class:`~snnctl.errors.SnnctlError` becomes one message on standard error and
exit status 2; so do argparse's own usage errors. Any
:class:`~snnctl.errors.SnnctlWarning` (imperfect input read leniently) is
printed as one line ``snnctl CMD: warning: ...``.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings

from snnctl import __version__
from snnctl.errors import SnnctlError, SnnctlWarning

__all__ = ["main", "build_parser"]

# Sub-command modules, in the order ``snnctl --help`` lists them.
COMMAND_MODULES = [
    "snnctl.cli.lang",
    "snnctl.cli.simulate",
    "snnctl.cli.motion",
    "snnctl.cli.fit",
    "snnctl.cli.studio",
]


def build_parser():
    """Return the top-level :class:`argparse.ArgumentParser`."""
    parser = argparse.ArgumentParser(
        prog="snnctl",
        description="Spiking-neural-network joint controllers for 3D character motion (Polykretis et al. 2023).",
        epilog="examples:\n  snnctl demo\n  snnctl parse examples/words/fig2_b2.snn\n  snnctl fit walk -o walk.json\n"
               "  snnctl studio\n\n`snnctl COMMAND --help` describes each command, with examples.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"snnctl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:  # a layer not built yet
            if exc.name != name:
                raise
            continue
        module.register(sub)
    return parser


def main(argv=None):
    """Run the command line; return the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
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
    except SnnctlError as exc:
        print(f"snnctl {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"snnctl {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
