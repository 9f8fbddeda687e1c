"""The exported Brian2 script runs with plain `python script.py` and gives snnctl's spikes bit for bit."""

import ast
import subprocess
import sys
import sys as _sys

import numpy as np
import pytest

from snnctl.cli import main
from snnctl.export import entry_graph, entry_target
from snnctl.search import load_controllers
from snnctl.sim.reference import compile_batch, simulate

ALLOWED = {"brian2", "numpy"} | set(_sys.stdlib_module_names)


def _export(controller_file, out, dof):
    assert main(["export", str(controller_file), "--format", "brian2", "-o", str(out), "--dof", dof]) == 0
    return out / f"{dof}.py"


def _run_and_compare(controller_file, script, tmp_path, dof, steps=None, target="numpy"):
    npz = tmp_path / "out.npz"
    # as `python script.py ...`, with snnctl made unimportable: the script needs only brian2 and numpy
    runner = ("import runpy, sys; sys.modules['snnctl'] = None; sys.argv = sys.argv[1:]; "
              "runpy.run_path(sys.argv[0], run_name='__main__')")
    argv = [sys.executable, "-c", runner, str(script), "-o", str(npz), "--target", target]
    if steps:
        argv += ["--steps", str(steps)]
    # from an empty folder, outside the repository
    p = subprocess.run(argv, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    assert f"{dof}:" in p.stdout and "spikes" in p.stdout
    assert "np.float64" not in p.stdout and "final theta " in p.stdout  # a plain float, not NumPy's repr
    got = np.load(npz)
    cs = load_controllers(controller_file)
    e = cs.entries[dof]
    target_, theta0 = entry_target(e, cs.dt)
    if steps:
        target_ = target_[:steps]
    net = compile_batch([entry_graph(e)], cs.model_params())
    ref = simulate(net, target_[None], theta0=theta0, engine="numpy")
    assert got["spikes"].shape == ref["spikes"].shape and got["spikes"].sum() > 50
    assert np.array_equal(got["spikes"], ref["spikes"])
    assert np.array_equal(got["theta"], ref["theta"][0])
    assert list(got["neurons"][:1]) == ["+/eN0"]


def test_script_imports_only_brian2_numpy_and_the_standard_library(controller_file, tmp_path):
    script = _export(controller_file, tmp_path, "RightElbow.z")
    tree = ast.parse(script.read_text())
    mods = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    mods |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    assert mods <= ALLOWED and "brian2" in mods, mods - ALLOWED  # no snnctl, nothing else to install


def test_script_reproduces_spikes_with_dynamic_synapses(controller_file, tmp_path):
    # B2: facilitation and presynaptic inhibition, 300 steps (a few seconds, mostly Brian2's import)
    script = _export(controller_file, tmp_path, "RightElbow.z")
    _run_and_compare(controller_file, script, tmp_path, "RightElbow.z", steps=300)


@pytest.mark.slow  # the whole clip; the default suite runs 200-300 steps
@pytest.mark.parametrize("dof", ["LeftElbow.z", "RightKnee.z"])
def test_script_reproduces_spikes_over_the_whole_clip(controller_file, tmp_path, dof):
    script = _export(controller_file, tmp_path, dof)
    _run_and_compare(controller_file, script, tmp_path, dof)


@pytest.mark.slow  # compiles Cython code the first time (about a minute)
def test_script_reproduces_spikes_with_cython(controller_file, tmp_path):
    script = _export(controller_file, tmp_path, "LeftElbow.z")
    _run_and_compare(controller_file, script, tmp_path, "LeftElbow.z", steps=400, target="cython")


def test_python_script_py_prints_snnctls_spikes(controller_file, tmp_path):
    script = _export(controller_file, tmp_path, "LeftKnee.z")
    p = subprocess.run([sys.executable, script.name, "--steps", "200", "--print"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    printed = [tuple(line.split()) for line in p.stdout.splitlines()]
    cs = load_controllers(controller_file)
    e = cs.entries["LeftKnee.z"]
    target, theta0 = entry_target(e, cs.dt)
    net = compile_batch([entry_graph(e)], cs.model_params())
    ref = simulate(net, target[None, :200], theta0=theta0, engine="numpy")
    names = [net.node_ids[0][list(net.local[0]).index(i)] for i in range(len(net.kind))]
    assert printed == [(str(s), names[i]) for s, i in zip(*np.nonzero(ref["spikes"]))] and len(printed) > 50


def test_a_plain_theta_d_needs_no_triggers(tmp_path):
    """A θd array is the script's whole drive: no trigger arguments, and the script gives snnctl's spikes."""
    from snnctl.export.brian2_script import brian2_script
    from snnctl.network import genome_graph
    from snnctl.sim.params import DEFAULT_PARAMS

    graph = genome_graph([1, 0, 1, 1, 0, 15, 15])
    theta_d = 0.6 * np.sin(np.linspace(0.0, 2 * np.pi, 250))
    script = tmp_path / "plain.py"
    script.write_text(brian2_script(graph, drive=theta_d, meta={"dof": "Knee.z"}))
    runner = ("import runpy, sys; sys.modules['snnctl'] = None; sys.argv = sys.argv[1:]; "
              "runpy.run_path(sys.argv[0], run_name='__main__')")
    p = subprocess.run([sys.executable, "-c", runner, str(script), "-o", "out.npz"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    got = np.load(tmp_path / "out.npz")
    ref = simulate(compile_batch([graph], DEFAULT_PARAMS), theta_d[None], engine="numpy")
    assert got["spikes"].sum() > 20 and np.array_equal(got["spikes"], ref["spikes"])
    assert np.array_equal(got["theta"], ref["theta"][0])


@pytest.mark.parametrize("kwargs, message", [
    ({}, "give the script's drive: drive= .a θd array"),
    ({"trigger_times": [0.0, 0.1]}, "give trigger_times and trigger_values together"),
    ({"trigger_times": [0.0, 0.1], "trigger_values": [0.0]}, "2 trigger_times but 1 trigger_values"),
    ({"drive": [0.0, float("nan")]}, "drive: value 1 is not finite"),
    ({"drive": []}, "drive: expected a non-empty 1-D sequence"),
])
def test_brian2_script_refuses_a_missing_or_bad_drive(kwargs, message):
    from snnctl.errors import SimulationInputError
    from snnctl.export.brian2_script import brian2_script
    from snnctl.network import genome_graph

    with pytest.raises(SimulationInputError, match=message):
        brian2_script(genome_graph([0, 0, 0, 0, 0, 1, 1]), **kwargs)
