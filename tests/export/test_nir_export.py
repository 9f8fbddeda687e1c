"""NIR export: files nir.read loads, whose NIR simulation reproduces snnctl's θ and spikes bit for bit."""

import numpy as np
import pytest

nir = pytest.importorskip("nir")

from export_fixtures import GENOMES, STATIC  # noqa: E402

from snnctl.cli import main  # noqa: E402
from snnctl.errors import ExportError  # noqa: E402
from snnctl.export import entry_graph, entry_target  # noqa: E402
from snnctl.export.nir import SEMANTICS, controller_to_nir, simulate_nir, tau_for_decay  # noqa: E402
from snnctl.search import load_controllers  # noqa: E402
from snnctl.sim.reference import compile_batch, simulate  # noqa: E402


@pytest.fixture(scope="module")
def exported(controller_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("nir")
    assert main(["export", str(controller_file), "--format", "nir", "-o", str(out)] + sum(
        (["--dof", d] for d in STATIC), [])) == 0
    return out


@pytest.mark.parametrize("dof", STATIC)
def test_nir_file_reproduces_snnctl_bit_for_bit(exported, controller_file, dof):
    g = nir.read(exported / f"{dof}.nir")  # the package's own reader, with its type checks
    assert g.metadata["snnctl"]["semantics"] == SEMANTICS and g.metadata["snnctl"]["dof"] == dof
    assert list(g.metadata["snnctl"]["genome"]) == list(GENOMES[dof])
    cs = load_controllers(controller_file)
    e = cs.entries[dof]
    target, theta0 = entry_target(e, cs.dt)
    net = compile_batch([entry_graph(e)], cs.model_params())
    ref = simulate(net, target[None], theta0=theta0, engine="numpy")
    out = simulate_nir(g, target, theta0=theta0)
    assert np.array_equal(out["theta"], ref["theta"][0])  # exactly, not approximately
    spikes = np.concatenate([out["spikes"][k] for k in ("eN", "dN", "PSI", "MN") if k in out["spikes"]], axis=1)
    assert np.array_equal(spikes, ref["spikes"]) and spikes.sum() > 100
    assert np.ptp(out["theta"]) > 0.05  # the controller moves its joint (rad)


def test_nodes_are_lif_family_and_linear(exported):
    g = nir.read(exported / "LeftKnee.z.nir")
    kinds = {k: type(v).__name__ for k, v in g.nodes.items()}
    assert kinds["eN"] == kinds["dN"] == kinds["MN"] == "CubaLIF"
    assert kinds["theta_d"] == "Input" and kinds["theta_out"] == "Output" and kinds["motor"] == "Linear"
    assert kinds["theta"] == "I" and kinds["theta_prev"] == "Delay"
    assert g.nodes["motor"].weight.shape == (30, 2)


def test_dynamic_synapses_are_refused_naming_the_dof(controller_file, tmp_path, capsys):
    out = tmp_path / "nir"
    assert main(["export", str(controller_file), "--format", "nir", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("snnctl export: error: ") and "'LeftElbow.z'" in err and "facilitation" in err
    assert "Traceback" not in err and not out.exists()  # nothing half-written


def test_extensions_record_dynamic_synapses_as_metadata(controller_file, tmp_path):
    out = tmp_path / "nir"
    assert main(["export", str(controller_file), "--format", "nir", "--nir-extensions", "-o", str(out)]) == 0
    g = nir.read(out / "RightElbow.z.nir")
    dyn = g.nodes["motor"].metadata["snnctl_dynamic"]
    assert dyn["fac"].shape == (30, 2) and dyn["fac"][15:, 1].all() and not dyn["fac"][:15].any()  # fac-
    assert list(dyn["psi"]) == [0, -1]  # adapt+: the + eN has a PSI
    with pytest.raises(ExportError, match="dynamic synapses"):
        simulate_nir(g, np.zeros(10))


@pytest.mark.parametrize("dof", ["RightElbow.z", "LeftElbow.z"])
def test_extension_semantics_reproduce_dynamic_synapses_bit_for_bit(controller_file, tmp_path, dof):
    out = tmp_path / "nir"
    assert main(["export", str(controller_file), "--format", "nir", "--nir-extensions", "-o", str(out),
                 "--dof", dof]) == 0
    g = nir.read(out / f"{dof}.nir")
    cs = load_controllers(controller_file)
    target, theta0 = entry_target(cs.entries[dof], cs.dt)
    ref = simulate(compile_batch([entry_graph(cs.entries[dof])], cs.model_params()), target[None], theta0=theta0,
                   engine="numpy")
    got = simulate_nir(g, target, theta0=theta0, dynamic=True)
    assert np.array_equal(got["theta"], ref["theta"][0])
    spikes = np.concatenate([got["spikes"][k] for k in ("eN", "dN", "PSI", "MN")], axis=1)
    assert np.array_equal(spikes, ref["spikes"]) and got["spikes"]["PSI"].any()


def test_decay_round_trips_exactly():
    for d in (0.5, 0.98, 0.78, 0.7, 0.9, 0.123456789):
        assert np.exp(-1e-3 / tau_for_decay(d, 1e-3)) == d
    assert tau_for_decay(0.0, 1e-3) == 0.0
    with pytest.raises(ExportError):
        tau_for_decay(1.5, 1e-3)


def test_graph_format_and_unknown_dof(controller_file, tmp_path, capsys):
    from snnctl.network import graph_from_json

    assert main(["export", str(controller_file), "--format", "graph", "-o", str(tmp_path / "g")]) == 0
    g = graph_from_json((tmp_path / "g" / "RightKnee.z.json").read_text())
    assert g.graph["genome"] == [0, 0, 0, 0, 0, 1, 1]
    assert main(["export", str(controller_file), "--format", "graph", "-o", str(tmp_path / "h"),
                 "--dof", "Nose.x"]) == 2
    assert "'Nose.x'" in capsys.readouterr().err


def test_controller_to_nir_of_a_word():
    from snnctl.network import genome_graph

    g = controller_to_nir(genome_graph([0, 0, 0, 0, 0, 5, 5]), name="x")
    td = np.linspace(0, 0.6, 500)
    ref = simulate(compile_batch([genome_graph([0, 0, 0, 0, 0, 5, 5])]), td[None], engine="numpy")
    assert np.array_equal(simulate_nir(g, td)["theta"], ref["theta"][0])
