"""What a command imports: ``--version`` and ``--help`` none of the heavy libraries, a command only its own module,
and every public name of the lazily imported packages still there."""

import argparse
import importlib
import json
import subprocess
import sys

import pytest

import snnctl
import snnctl.cli
from snnctl.cli import COMMANDS, build_parser

#: The libraries a light command must not load (each costs 0.1-1 s to import).
HEAVY = ("numpy", "numba", "brian2", "networkx", "scipy", "lark", "matplotlib", "fastapi")

PACKAGES = ("snnctl", "snnctl.lang", "snnctl.network", "snnctl.motion", "snnctl.search", "snnctl.export")


def _imported_after(code):
    """The top-level packages of HEAVY (and snnctl's modules) that a fresh interpreter has imported after ``code``."""
    probe = (f"import sys\n{code}\nimport json\n"
             "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in "
             f"{HEAVY!r} or m.startswith('snnctl.'))))")
    p = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    return set(json.loads(p.stdout.splitlines()[-1]))


@pytest.mark.parametrize("argv", [["--version"], ["--help"], ["fit", "--help"], ["motion", "--help"], []],
                         ids=" ".join)
def test_version_and_help_import_no_heavy_library(argv):
    code = ("import contextlib, io, snnctl.cli\n"
            "with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):\n"
            "    try:\n"
            f"        snnctl.cli.main({argv!r})\n"
            "    except SystemExit:\n"
            "        pass\n")
    loaded = _imported_after(code)
    # a command's own --help may read a limit (snnctl.limits, NumPy) but nothing more
    light = ("numpy",) if argv[1:] == ["--help"] else ()
    heavy = {m for m in loaded if m.split(".")[0] in HEAVY and m.split(".")[0] not in light}
    assert not heavy, f"snnctl {' '.join(argv)} imported {sorted(heavy)[:8]}"
    assert not any(m.startswith(("snnctl.sim", "snnctl.search", "snnctl.motion")) for m in loaded)


def test_a_command_imports_only_its_own_module():
    loaded = _imported_after("import snnctl.cli\nsnnctl.cli.build_parser('genome', lazy=True)")
    assert "snnctl.cli.lang" in loaded
    assert not {m for m in loaded if m.startswith("snnctl.cli.") and m != "snnctl.cli._common"} - {"snnctl.cli.lang"}


def test_import_snnctl_loads_no_layer():
    loaded = _imported_after("import snnctl")
    assert not {m for m in loaded if m.split(".")[0] in HEAVY}
    assert not any(m.startswith(("snnctl.lang", "snnctl.network", "snnctl.sim")) for m in loaded)


def test_reconstruct_without_report_loads_no_report_library():
    # the reconstruction of a BVH needs neither scipy.signal (lags) nor matplotlib (the report's plots)
    loaded = _imported_after("import snnctl.cli\nsnnctl.cli.build_parser('reconstruct', lazy=True)\n"
                             "from snnctl.search import load_controllers, reconstruct\n"
                             "from snnctl.motion.load import save_motion")
    assert "scipy.signal" not in loaded and "matplotlib" not in loaded
    assert "snnctl.search.report" not in loaded


@pytest.mark.parametrize("package", PACKAGES)
def test_every_public_name_is_there(package):
    module = importlib.import_module(package)
    missing = [name for name in module.__all__ if not hasattr(module, name)]
    assert not missing
    assert set(module.__all__) <= set(dir(module))
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        module.not_a_name  # noqa: B018 - the attribute lookup is the test


@pytest.mark.parametrize("package", PACKAGES)
def test_every_public_name_is_the_one_of_its_module(package):
    # in a fresh interpreter, so a name is read lazily before anything else imported its module: a name that is
    # also a module's name (search.reconstruct) must still be the function, not the module
    code = (f"import importlib, types\nm = importlib.import_module({package!r})\n"
            "bad = [n for n in m.__all__ if isinstance(getattr(m, n), types.ModuleType)]\n"
            "assert not bad, bad")
    _imported_after(code)


def test_layers_are_attributes_of_the_package():
    assert snnctl.motion.load_bundled("walk").n_dofs > 0
    assert "search" in dir(snnctl)


def _listed(parser):
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {a.dest: a.help for a in sub._choices_actions}


def test_the_command_table_says_what_each_module_registers():
    # the table's help lines are what `snnctl --help` shows: they must be each command's own
    full = build_parser()
    assert _listed(full) == {name: line for name, (_, line) in COMMANDS.items()}
    assert list(_listed(full)) == list(COMMANDS)
    for name, (module, _) in COMMANDS.items():
        lazy = build_parser(name, lazy=True)
        assert list(_listed(lazy)) == list(COMMANDS)
        assert getattr(importlib.import_module(module), "register")
    assert build_parser(None, lazy=True).format_help() == full.format_help()


def test_a_command_after_top_level_options_is_found(capsys):
    assert snnctl.cli.main(["--debug", "genome", "0,0,0,0,0,5,5"]) == 0
    assert "MN[5]" in capsys.readouterr().out
    assert snnctl.cli._command(["--debug", "--", "fit", "x"]) == "fit"
    assert snnctl.cli._command(["--debug"]) is None
