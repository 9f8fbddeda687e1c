"""Run an exported controller graph in another NIR simulator: snnTorch (PyTorch) or Spyx (JAX).

Each simulator imports every neuron and weight node of the graph through its own NIR import
(:func:`snntorch.import_nir.import_from_nir`, :func:`spyx.nir.from_nir`) and steps it with its own
arithmetic (float32). Neither importer wires a whole closed loop: snnTorch's maps no Integrator or Delay
node, Spyx's builds a chain from ``input`` to ``output`` only. So :func:`run_in_consumer` does the wiring
NIR defines (docs/nir.md): the nodes in :func:`snnctl.export.nir.step_order`, each taking the sum of its
incoming edges, a Delay handing on last step's value, the Integrator summing its input; everything else
is the simulator's.

What each simulator reads differently from :mod:`snnctl.export.nir`'s semantics, measured in docs/nir.md:

* snnTorch's importer steps with ``dt = 0.1 ms`` whatever the graph's ``dt``; it is given the graph with its
  time constants scaled by ``0.1 ms / dt``, the same discrete system. It spikes where ``v > v_threshold``
  (``>=`` here) and resets to zero: otherwise the same step.
* Spyx's CuBaLIF and LIF emit the spike of the *previous* state and reset by subtracting the threshold, so
  every neuron adds one step of delay and keeps what it had above threshold.

The graph runs in coordinates relative to θ0 (NIR's states start at 0): input ``θd - θ0``, output
``θ - θ0``.

Examples
--------
>>> import numpy as np
>>> from snnctl.network import genome_graph
>>> from snnctl.export.nir import controller_to_nir
>>> g = controller_to_nir(genome_graph([0, 0, 0, 0, 0, 20, 20]))
>>> theta = run_in_consumer(g, np.full(300, 0.5), "snntorch", theta0=0.0)  # doctest: +SKIP
>>> bool(0.4 < theta[-1] < 0.6)  # doctest: +SKIP
True
"""

from __future__ import annotations

import contextlib
import copy
import io
from typing import Any, Callable

import numpy as np

from snnctl.errors import ExportError

__all__ = ["CONSUMERS", "run_in_consumer", "consumer_version"]

#: The NIR simulators :func:`run_in_consumer` runs a graph in, and the package each is.
CONSUMERS = {"snntorch": "snntorch", "spyx": "spyx"}

#: The time step snnTorch's NIR import assumes (snntorch.import_nir: ``dt = 1e-4``).
_SNNTORCH_DT = 1e-4


def consumer_version(consumer: str) -> str:
    """The installed version of a consumer's package.

    Examples
    --------
    >>> consumer_version("snntorch")  # doctest: +SKIP
    '1.0.0'
    """
    from importlib.metadata import version

    return version(CONSUMERS[consumer])


def _snntorch_factory(dt: float) -> Callable[[Any], Callable[[np.ndarray], np.ndarray]]:
    import nir
    import torch
    from snntorch.import_nir import import_from_nir

    def make(node: Any) -> Callable[[np.ndarray], np.ndarray]:
        node = copy.deepcopy(node)
        node.metadata = {}
        scale = _SNNTORCH_DT / dt
        if isinstance(node, nir.CubaLIF):
            node.tau_syn, node.tau_mem = node.tau_syn * scale, node.tau_mem * scale
        elif isinstance(node, nir.LIF):
            node.tau = node.tau * scale
        with contextlib.redirect_stdout(io.StringIO()):  # the importer prints its progress
            module = import_from_nir(nir.NIRGraph.from_list(node, type_check=False))

        def step(x: np.ndarray) -> np.ndarray:
            with torch.no_grad():
                out = module(torch.as_tensor(x, dtype=torch.float32)[None])
            y = out[0] if isinstance(out, tuple) else out
            return np.asarray(y.detach().numpy(), dtype=np.float64)[0]

        return step

    return make


def _spyx_factory(dt: float) -> Callable[[Any], Callable[[np.ndarray], np.ndarray]]:
    import jax
    import jax.numpy as jnp
    import nir
    from flax import nnx
    from spyx.nir import from_nir

    def make(node: Any) -> Callable[[np.ndarray], np.ndarray]:
        node = copy.deepcopy(node)
        node.metadata = {}
        n_in = int(np.asarray(node.weight).shape[1]) if hasattr(node, "weight") else len(node.v_threshold)
        model, _ = from_nir(nir.NIRGraph.from_list(node, type_check=False), jnp.zeros((1, 1, n_in)), dt=dt)
        graphdef, params = nnx.split(model)
        call = jax.jit(lambda p, x, s: nnx.merge(graphdef, p)(x, s))
        box = {"state": model.initial_state(1)}

        def step(x: np.ndarray) -> np.ndarray:
            y, box["state"] = call(params, jnp.asarray(x, dtype=jnp.float32)[None], box["state"])
            return np.asarray(y, dtype=np.float64)[0]

        return step

    return make


_FACTORIES = {"snntorch": _snntorch_factory, "spyx": _spyx_factory}


def run_in_consumer(graph: Any, theta_d: Any, consumer: str, *, theta0: float | None = None) -> np.ndarray:
    """θ (radians, one per step) of a controller's NIR graph run in ``consumer`` (one of :data:`CONSUMERS`).

    Parameters
    ----------
    graph : nir.NIRGraph
        From :func:`snnctl.export.nir.controller_to_nir` or :func:`nir.read`; its plain nodes are run (an
        extension in its metadata is not: the simulators do not read it).
    theta_d : array_like, shape (n_steps,)
        Desired angle (radians) per step.
    consumer : str
        ``"snntorch"`` or ``"spyx"``.
    theta0 : float, optional
        The initial angle (default ``theta_d[0]``).

    Raises
    ------
    ExportError
        For an unknown consumer or a node type the wiring does not know.

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> from snnctl.export.nir import controller_to_nir
    >>> g = controller_to_nir(genome_graph([0, 0, 0, 0, 0, 1, 1]))
    >>> run_in_consumer(g, np.zeros(10), "norse")
    Traceback (most recent call last):
    ...
    snnctl.errors.ExportError: NIR consumer 'norse' is unknown: allowed snntorch, spyx
    """
    import nir

    from snnctl.export.nir import _meta, step_order

    if consumer not in _FACTORIES:
        raise ExportError(f"NIR consumer {consumer!r} is unknown: allowed {', '.join(_FACTORIES)}")
    dt = float(_meta(graph)["dt"])
    make = _FACTORIES[consumer](dt)
    theta_d = np.asarray(theta_d, dtype=np.float64).ravel()
    th0 = float(theta_d[0] if theta0 is None else theta0)
    nodes = graph.nodes
    inputs = {k: [a for a, b in graph.edges if b == k] for k in nodes}
    order = step_order(graph)
    steppers: dict = {}
    state: dict = {}
    for k, v in nodes.items():
        if isinstance(v, nir.Delay):
            state[k] = np.zeros(len(np.atleast_1d(v.delay)))
        elif isinstance(v, nir.I):
            state[k] = np.zeros(len(np.atleast_1d(v.r)))
        elif isinstance(v, (nir.CubaLIF, nir.LIF, nir.Linear, nir.Affine)):
            steppers[k] = make(v)
        elif not isinstance(v, (nir.Input, nir.Output)):
            raise ExportError(f"node {k!r} ({type(v).__name__}) has no wiring for {consumer}")
    out_node = next(k for k, v in nodes.items() if isinstance(v, nir.Output))
    theta = np.empty(len(theta_d))
    for n in range(len(theta_d)):
        val: dict = {k: state[k] for k, v in nodes.items() if isinstance(v, nir.Delay)}
        for k in order:
            v = nodes[k]
            if isinstance(v, nir.Delay):
                continue
            if isinstance(v, nir.Input):
                val[k] = np.array([theta_d[n] - th0])
                continue
            x = sum((val[a] for a in inputs[k][1:]), val[inputs[k][0]])
            if isinstance(v, nir.I):
                state[k] = state[k] + (dt / np.asarray(v.r, dtype=np.float64)) * x
                val[k] = state[k]
            elif isinstance(v, nir.Output):
                val[k] = x
            else:
                val[k] = steppers[k](x)
        theta[n] = val[out_node][0] + th0
        for k, v in nodes.items():
            if isinstance(v, nir.Delay):
                state[k] = val[inputs[k][0]].copy()
    return theta
