"""NIR export: files nir.read loads, whose NIR simulation reproduces snnctl's θ and spikes bit for bit."""

import numpy as np
import pytest

nir = pytest.importorskip("nir")

from export_fixtures import GENOMES, STATIC  # noqa: E402

from snnctl.cli import main  # noqa: E402
from snnctl.errors import ExportError  # noqa: E402
from snnctl.export import entry_graph, entry_target  # noqa: E402
from snnctl.export.nir import SEMANTICS, controller_to_nir, euler_tau, simulate_nir, tau_for_decay  # noqa: E402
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


def test_nodes_are_nir_standard_with_euler_time_constants(exported):
    from snnctl.sim.params import DEFAULT_PARAMS as P

    g = nir.read(exported / "LeftKnee.z.nir")
    kinds = {k: type(v).__name__ for k, v in g.nodes.items()}
    assert kinds["eN"] == kinds["dN"] == kinds["MN"] == "CubaLIF"
    assert kinds["theta_d"] == "Input" and kinds["theta_out"] == "Output" and kinds["motor"] == "Linear"
    assert kinds["theta"] == "I" and kinds["theta_prev"] == kinds["eN_prev"] == kinds["MN_prev"] == "Delay"
    assert g.nodes["motor"].weight.shape == (30, 2) and ("eN_prev", "motor") in g.edges
    mn, dt = g.nodes["MN"], g.metadata["snnctl"]["dt"]
    # forward Euler at dt gives the model's decays, with unit input gains
    assert np.all(1 - dt / mn.tau_syn == P.du_MN) and np.all(1 - dt / mn.tau_mem == P.dv_MN)
    assert np.all(dt / mn.tau_syn * mn.w_in == 1.0) and np.all(dt / mn.tau_mem * mn.r == 1.0)
    assert np.allclose(mn.tau_syn, dt / (1 - P.du_MN)) and np.allclose(mn.tau_mem, dt / (1 - P.dv_MN))


def test_dynamic_synapses_are_refused_by_the_library_without_extensions():
    from snnctl.network import genome_graph

    with pytest.raises(ExportError, match="'x' uses facilitation and presynaptic inhibition"):
        controller_to_nir(genome_graph([1, 0, 1, 1, 0, 5, 5]), name="x")


def test_every_controller_exports_with_the_extension_and_its_approximation(controller_file, tmp_path, capsys):
    out = tmp_path / "nir"
    assert main(["export", str(controller_file), "--format", "nir", "-o", str(out)]) == 0
    assert "RightElbow.z.nir" in capsys.readouterr().out
    g = nir.read(out / "RightElbow.z.nir")
    meta = g.metadata["snnctl"]
    assert meta["extensions"] == "snnctl_dynamic" and "fitted motion" in meta["note"]
    dyn = g.nodes["motor"].metadata["snnctl_dynamic"]
    assert dyn["fac"].shape == (30, 2) and dyn["fac"][15:, 1].all() and not dyn["fac"][:15].any()  # fac-
    assert list(dyn["psi"]) == [0, -1]  # adapt+: the + eN has a PSI
    # the plain graph's motor weights: W times a mean factor, 1 on the synapses that are neither
    W, w = np.asarray(dyn["W"]), g.nodes["motor"].weight
    assert np.array_equal(w[:15, 1], W[:15, 1]) and not np.allclose(w[15:, 1], W[15:, 1])
    assert not np.allclose(w[:, 0], W[:, 0])  # the gated eN: g < g_max while its PSI fires
    static = nir.read(out / "RightKnee.z.nir")
    assert "extensions" not in static.metadata["snnctl"]


@pytest.mark.parametrize("dof", ["RightElbow.z", "LeftElbow.z"])
def test_extension_semantics_reproduce_dynamic_synapses_bit_for_bit(controller_file, tmp_path, dof):
    out = tmp_path / "nir"
    assert main(["export", str(controller_file), "--format", "nir", "-o", str(out), "--dof", dof]) == 0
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
    for d in (0.5, 0.98, 0.78, 0.7, 0.9, 0.123456789, 0.997, 0.0):
        assert d == 0 or np.exp(-1e-3 / tau_for_decay(d, 1e-3)) == d
        for dt in (1e-3, 5e-4, 0.01):
            tau, r = euler_tau(d, dt)
            if d >= 0.5 or d == 0:  # 1 - q is exact for q <= 0.5 (Sterbenz), so any such decay is reachable
                assert 1 - dt / tau == d and dt / tau * r == 1.0
            else:
                assert abs(1 - dt / tau - d) <= 2.3e-16 and abs(dt / tau * r - 1.0) <= 2.3e-16
    assert tau_for_decay(0.0, 1e-3) == 0.0
    with pytest.raises(ExportError):
        tau_for_decay(1.5, 1e-3)
    with pytest.raises(ExportError, match="decay 1.0"):
        euler_tau(1.0, 1e-3)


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
