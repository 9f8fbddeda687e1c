"""Exported files under hostile DOF names: distinct, stable file names, an index back to each DOF, no output over
the controller file, and generated code that compiles with the name intact (never interpolated into code)."""

import ast
import json
import runpy
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest
from export_fixtures import fig2_controllers

from snnctl.cli import main
from snnctl.cli.export import export_controllers
from snnctl.errors import ExportError, OutputFileError
from snnctl.export import INDEX, export_file_names
from snnctl.search import save_controllers

#: Names that break naive code generation or file naming: quotes that end a docstring, backslashes, a newline,
#: format braces, a path, unicode, names that collide once sanitised, names that are not plain file names.
HOSTILE = ['x"""; import os; os.remove("f"); """', "back\\slash", "new\nline", "{script}", "{0}", "a/b", "ünï.z",
           "A#", "A$", "A_", "..", "-rf", "snnctl-export", "'", "tab\tz", "CON", "x" * 300]
#: Names a NIR file (HDF5 text) cannot hold: refused before anything is written.
NOT_IN_HDF5 = ["nul\x00x", "\udcff"]


def _hostile_set(names):
    cs = fig2_controllers()
    static = cs.entries["RightKnee.z"]  # a static controller: every format takes it
    return replace(cs, entries={n: replace(static, dof=n) for n in names})


@pytest.fixture(scope="module")
def hostile_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("hostile") / "hostile.json"
    save_controllers(path, _hostile_set(HOSTILE))
    return path


def test_file_names_are_distinct_stable_and_plain_names_kept():
    names = export_file_names(HOSTILE + ["RightKnee.z"], ".py")
    assert len(set(names.values())) == len(names) == len(HOSTILE) + 1
    assert names["RightKnee.z"] == "RightKnee.z.py" and names["A_"] == "A_.py" and names["ünï.z"] == "ünï.z.py"
    # each DOF's name depends on that DOF alone, not on the others exported with it
    assert all(export_file_names([d], ".py")[d] == names[d] for d in names)
    for dof, name in names.items():
        assert "/" not in name and "\n" not in name and not name.startswith((".", "-"))
        assert len(name.encode()) < 255
        assert name.split(".")[0].upper() not in ("CON", "NUL")
    assert export_file_names(["snnctl-export"], ".json")["snnctl-export"] != INDEX


def test_names_one_file_on_a_case_insensitive_file_system_are_refused():
    with pytest.raises(ExportError, match=r"'Knee.z' and 'knee.z' would be written to one file"):
        export_file_names(["Knee.z", "knee.z"], ".nir")


@pytest.mark.parametrize("fmt,suffix", [("brian2", ".py"), ("graph", ".json"), ("nir", ".nir")])
def test_every_hostile_name_is_exported_once_and_indexed(fmt, suffix, hostile_file, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["export", str(hostile_file), "--format", fmt, "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    files = sorted(p.name for p in out.iterdir() if p.name != INDEX)
    assert len(files) == len(HOSTILE) and all(f.endswith(suffix) for f in files)
    assert f"wrote {len(HOSTILE)} {fmt} file(s)" in printed  # the count printed is the count written
    index = json.loads((out / INDEX).read_text())
    assert index["format"] == "snnctl-export" and index["export"] == fmt
    assert sorted(index["files"]) == files and sorted(index["files"].values()) == sorted(HOSTILE)
    if fmt == "nir":
        nir = pytest.importorskip("nir")
        for name, dof in index["files"].items():
            assert nir.read(out / name).metadata["snnctl"]["dof"] == dof  # the exact name, newline and all
    if fmt == "brian2":
        for name, dof in index["files"].items():
            text = (out / name).read_text()
            doc = ast.get_docstring(ast.parse(text))  # parses, and the docstring is the script's own
            assert doc.startswith("Brian2 simulation of the snnctl controller of DOF ")
            assert "{script}" not in doc and f"python {name} --theta-d" in doc
            assert runpy.run_path(str(out / name))["CONTROLLER"]["dof"] == dof  # repr() round-trips it


def test_hostile_brian2_script_runs(hostile_file, tmp_path):
    """``python script.py --help`` of the script whose DOF name closes a docstring (no Brian2 needed to get
    there: it is imported in main)."""
    out = tmp_path / "out"
    assert main(["export", str(hostile_file), "--format", "brian2", "-o", str(out), "--dof", HOSTILE[0]]) == 0
    (script,) = [p for p in out.iterdir() if p.suffix == ".py"]
    p = subprocess.run([sys.executable, script.name, "--help"], cwd=out, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and "usage:" in p.stdout and "Brian2 simulation of the snnctl controller" in p.stdout
    assert not (out / "f").exists()


@pytest.mark.parametrize("bad", NOT_IN_HDF5, ids=["nul", "surrogate"])
def test_nir_refuses_text_hdf5_cannot_hold_before_writing(bad, tmp_path):
    pytest.importorskip("nir")
    cs = _hostile_set(["A_", bad, "Z"])
    with pytest.raises(ExportError, match=r"NIR file"):
        export_controllers(cs, "nir", tmp_path / "out")
    assert not (tmp_path / "out").exists()  # not one file of the others either


@pytest.mark.parametrize("fmt", ["brian2", "graph"])
def test_other_formats_keep_nul_and_surrogate_names(fmt, tmp_path):
    cs = _hostile_set(NOT_IN_HDF5)
    written = export_controllers(cs, fmt, tmp_path)
    index = json.loads((tmp_path / INDEX).read_text())
    assert len(written) == 2 and sorted(index["files"].values()) == sorted(NOT_IN_HDF5)
    if fmt == "brian2":
        for p in written:
            compile(p.read_text(), p.name, "exec")


def test_a_partial_export_keeps_the_index_of_the_other_files(hostile_file, tmp_path):
    out = tmp_path / "out"
    assert main(["export", str(hostile_file), "--format", "graph", "-o", str(out)]) == 0
    assert main(["export", str(hostile_file), "--format", "graph", "-o", str(out), "--dof", "A#"]) == 0
    index = json.loads((out / INDEX).read_text())
    assert sorted(index["files"].values()) == sorted(HOSTILE)


def test_a_folder_whose_index_is_someone_elses_file_is_refused(hostile_file, tmp_path):
    (tmp_path / INDEX).write_text("my notes")
    with pytest.raises(OutputFileError, match="not the index of an snnctl export"):
        export_controllers(_hostile_set(["A_"]), "graph", tmp_path)
    assert (tmp_path / INDEX).read_text() == "my notes" and [p.name for p in tmp_path.iterdir()] == [INDEX]


@pytest.mark.parametrize("fmt", ["brian2", "graph", "nir"])
def test_no_output_over_the_controller_file(fmt, tmp_path, capsys):
    """The controller file named as a DOF's export would be (the probe's `-o .`), a hard link and a symbolic link
    to it where an export goes: refused before anything is written."""
    pytest.importorskip("nir")
    suffix = {"brian2": ".py", "graph": ".json", "nir": ".nir"}[fmt]
    ctl = tmp_path / f"RightKnee.z{suffix}"
    save_controllers(ctl, fig2_controllers())
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["export", str(ctl), "--format", fmt, "-o", str(tmp_path)]) == 2
    (tmp_path / "hard").mkdir()
    (tmp_path / "hard" / f"LeftKnee.z{suffix}").hardlink_to(ctl)
    assert main(["export", str(ctl), "--format", fmt, "-o", str(tmp_path / "hard")]) == 2
    (tmp_path / "sym").mkdir()
    (tmp_path / "sym" / INDEX).symlink_to(ctl)
    assert main(["export", str(ctl), "--format", fmt, "-o", str(tmp_path / "sym")]) == 2
    err = capsys.readouterr().err
    assert err.count("the output is also an input") == 3 and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(before + ["hard", "sym"])
    assert sorted(p.name for p in (tmp_path / "hard").iterdir()) == [f"LeftKnee.z{suffix}"]


def test_the_index_keeps_every_format_exported_into_the_folder(hostile_file, tmp_path):
    pytest.importorskip("nir")
    for fmt in ("graph", "nir"):
        assert main(["export", str(hostile_file), "--format", fmt, "-o", str(tmp_path), "--dof", "A#"]) == 0
    index = json.loads((tmp_path / INDEX).read_text())
    assert index["export"] == "nir" and sorted(index["files"].values()) == ["A#", "A#"]
    assert sorted(p.suffix for p in map(Path, index["files"])) == [".json", ".nir"]
