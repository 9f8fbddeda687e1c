"""Exported NIR graphs of fitted controllers run in two independent NIR simulators: snnTorch and Spyx.

The controllers are fitted here with the default search on DOFs of the bundled walk; the files are written by
``snnctl export --format nir`` and read back with ``nir.read``. Tolerances (fractions of the DOF's range,
docs/nir.md): snnTorch steps the graph as snnctl does (float32, ``>`` for ``>=``): θ within 1 % everywhere;
Spyx reads each neuron with one step more delay and a subtractive reset, which costs more (measured 0.5-3 %
mean on static words, validation/nir_consumers.py), so it is held to 5 % mean there; dynamic synapses run as
their standard-node approximation, whose own cost is what validation/README.md reports.
"""

import sys

import numpy as np
import pytest

# a 6-DOF fit and two simulators stepping every millisecond in Python: about 100 s on 2 cores
pytestmark = pytest.mark.slow

nir = pytest.importorskip("nir")

from snnctl.cli import main  # noqa: E402
from snnctl.export import entry_graph, entry_target  # noqa: E402
from snnctl.export.nir import simulate_nir  # noqa: E402
from snnctl.search import load_controllers  # noqa: E402
from snnctl.sim.reference import compile_batch, simulate  # noqa: E402

# static and dynamic words both, as the default search fits them on the walk
DOFS = ["RightKnee.z", "LeftHip.z", "RightElbow.z", "LeftShoulder.z", "RightAnkle.z", "LeftKnee.z"]


def _consumer(name):
    if name == "snntorch" and sys.version_info >= (3, 12):
        pytest.skip("snnTorch runs on Python 3.11 only in this project: PyTorch's CPU build lies on this "
                    "machine's disk for 3.11, elsewhere pip would take a CUDA build of several GB")
    pytest.importorskip(name)
    from snnctl.export.nir_consumers import run_in_consumer

    return run_in_consumer


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    d = tmp_path_factory.mktemp("fit")
    assert main(["fit", "walk", "--dofs", ",".join(DOFS), "-o", str(d / "walk.json"), "--workers", "1"]) == 0
    assert main(["export", str(d / "walk.json"), "--format", "nir", "-o", str(d / "nir")]) == 0
    cs = load_controllers(d / "walk.json")
    runs = {}
    for dof in DOFS:
        e = cs.entries[dof]
        target, theta0 = entry_target(e, cs.dt)
        ref = simulate(compile_batch([entry_graph(e)], cs.model_params()), target[None], theta0=theta0)
        g = nir.read(d / "nir" / f"{dof}.nir")  # with nir's own type checks
        runs[dof] = (g, target, theta0, ref["theta"][0], float(np.ptp(target)))
    return runs


def _static(runs):
    static = [d for d, r in runs.items() if "extensions" not in r[0].metadata["snnctl"]]
    assert static, "the fit gave no static word among the test DOFs"
    return static


@pytest.mark.parametrize("consumer", ["snntorch", "spyx"])
def test_fitted_walk_runs_in_the_consumer(fitted, consumer):
    run_in_consumer = _consumer(consumer)
    static = _static(fitted)
    for dof, (g, target, theta0, ref, rng) in fitted.items():
        theta = run_in_consumer(g, target, consumer, theta0=theta0)
        assert theta.shape == ref.shape and np.all(np.isfinite(theta))
        assert np.ptp(theta) > 0.3 * rng  # the joint moves through the motion in the consumer too
        diff = np.abs(theta - ref) / rng
        if dof in static:
            if consumer == "snntorch":
                assert diff.max() <= 0.01, (dof, diff.max())
            else:
                assert diff.mean() <= 0.05, (dof, diff.mean())
        else:  # the approximation of facilitation/PSI, run by the consumer as plain NIR
            plain = simulate_nir(g, target, theta0=theta0)["theta"]
            tol = 0.01 if consumer == "snntorch" else 0.05
            assert (np.abs(theta - plain) / rng).mean() <= tol, (dof, consumer)


def test_the_extension_is_exact_and_the_approximation_close(fitted):
    dynamic = [d for d, r in fitted.items() if "extensions" in r[0].metadata["snnctl"]]
    assert dynamic, "the fit gave no word with facilitation or PSI among the test DOFs"
    for dof in dynamic:
        g, target, theta0, ref, rng = fitted[dof]
        assert np.array_equal(simulate_nir(g, target, theta0=theta0, dynamic=True)["theta"], ref)
        approx = simulate_nir(g, target, theta0=theta0)["theta"]
        assert 0 < np.abs(approx - ref).mean() / rng <= 0.1, dof


def test_unknown_consumer_is_refused(fitted):
    from snnctl.errors import ExportError
    from snnctl.export.nir_consumers import run_in_consumer

    g, target, *_ = fitted["RightKnee.z"]
    with pytest.raises(ExportError, match="'lava' is unknown: allowed snntorch, spyx"):
        run_in_consumer(g, target, "lava")
