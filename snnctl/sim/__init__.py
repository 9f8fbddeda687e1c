"""Simulation of controller networks: one model, two backends (reference NumPy and Brian2).

>>> import numpy as np
>>> from snnctl.sim import simulate, DEFAULT_PARAMS
>>> from snnctl.lang import genome_to_word
>>> from snnctl.network import word_to_graph
>>> res = simulate([word_to_graph(genome_to_word([0, 0, 0, 0, 0, 5, 5]))], np.full(200, 0.3), theta0=0.0)
>>> res.theta.shape, res.t.shape
((1, 200), (200,))
>>> sorted(res.spikes[0])[:2]
['+/MN0', '+/MN1']
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from snnctl.errors import ParameterError
from snnctl.sim.backends import available_backends, get_backend, register_backend
from snnctl.sim.inputs import check_theta0, check_theta_d, input_from_spec, read_angle_csv
from snnctl.sim.params import ABSOLUTE_PARAMS, DEFAULT_PARAMS, Params, param_table, params_difference
from snnctl.sim.reference import RECORDABLE, Batch, compile_batch

__all__ = ["simulate", "SimResult", "Params", "DEFAULT_PARAMS", "ABSOLUTE_PARAMS", "param_table", "get_backend",
           "available_backends", "register_backend", "input_from_spec", "read_angle_csv", "RECORDABLE"]


@dataclass(frozen=True)
class SimResult:
    """What a simulation produced; the same shape and meaning from every backend.

    Attributes
    ----------
    t : ndarray (n_steps,)
        Time of each step, s.
    theta : ndarray (B, n_steps)
        Joint angle θ(n) used in step n, rad.
    theta_d : ndarray (B, n_steps)
        The desired angle, rad.
    spikes : tuple of dict, or None
        Per controller, node id → int array of the steps at which that neuron spiked (``None`` when
        :func:`simulate` was asked for ``spikes=False``).
    nodes : tuple of tuple
        Per controller, its neuron node ids in the order of the ``states`` columns.
    states : dict
        Recorded variable name → tuple (per controller) of (n_steps, n_neurons) arrays (value after the step).
    backend : str
    params : Params

    Examples
    --------
    >>> import numpy as np
    >>> from snnctl.network import genome_graph
    >>> res = simulate(genome_graph([0, 0, 0, 0, 0, 1, 1]), np.full(50, 0.5), theta0=0.0, record=["v"])
    >>> res.nodes[0], res.states["v"][0].shape, res.t[:3].tolist()
    (('+/eN0', '-/eN0', '+/MN0', '-/MN0'), (50, 4), [0.0, 0.001, 0.002])
    """

    t: np.ndarray
    theta: np.ndarray
    theta_d: np.ndarray
    spikes: tuple[dict[str, np.ndarray], ...] | None
    nodes: tuple[tuple[str, ...], ...]
    states: dict[str, tuple[np.ndarray, ...]] = field(default_factory=dict)
    backend: str = "reference"
    params: Params = DEFAULT_PARAMS

    @property
    def n_ctrl(self) -> int:
        """Number of controllers simulated (the rows of ``theta``).

        Examples
        --------
        >>> import numpy as np
        >>> from snnctl.network import genome_graph
        >>> g = genome_graph([0, 0, 0, 0, 0, 1, 1])
        >>> simulate([g, g, g], np.zeros(5), spikes=False).n_ctrl
        3
        """
        return int(self.theta.shape[0])


def simulate(graphs: Any, theta_d: ArrayLike, *, params: Params = DEFAULT_PARAMS, backend: str = "reference",
             theta0: ArrayLike | None = None, record: Iterable[str] = (), spikes: bool = True) -> SimResult:
    """Simulate one or many controller graphs.

    Parameters
    ----------
    graphs : networkx.DiGraph, list of them, or Batch
        Schema-1 network graphs (``snnctl.network.word_to_graph``), or a batch already compiled with
        :func:`snnctl.sim.reference.compile_batch` / :func:`~snnctl.sim.reference.assemble` for ``params``
        (a batch compiled with other parameters is refused with :class:`~snnctl.errors.ParameterError`).
    theta_d : array_like, (n_steps,) or (B, n_steps)
        Desired angle per step, rad; one row per controller or one for all.
    params : Params
    backend : str
        A name from :func:`available_backends`.
    theta0 : float or array (B,), optional
        Initial joint angle; default the first desired angle.
    record : sequence of str
        Neuron variables to record, from ``RECORDABLE``.
    spikes : bool
        Collect spike trains (default). ``False`` skips them — the search and reconstruction need θ only — and
        leaves the arithmetic, hence θ, exactly the same.

    Returns
    -------
    SimResult

    Examples
    --------
    >>> import numpy as np
    >>> from snnctl.network import genome_graph
    >>> graphs = [genome_graph([0, 0, 0, 0, 0, n, n]) for n in (1, 5)]
    >>> res = simulate(graphs, np.full(50, 0.5), theta0=0.0, spikes=False)
    >>> res.theta[:, -1].round(4).tolist()  # the pool of 5 moves the joint faster than the pool of 1
    [0.0094, 0.0276]
    >>> res.spikes is None, res.backend
    (True, 'reference')
    >>> simulate(graphs, np.zeros(5), params={"dt": 0.001})
    Traceback (most recent call last):
    ...
    snnctl.errors.ParameterError: params is a dict: allowed a snnctl.sim.Params (Params.from_dict for a mapping)
    """
    run = get_backend(backend)
    if not isinstance(params, Params):
        raise ParameterError(f"params is a {type(params).__name__}: allowed a snnctl.sim.Params "
                             "(Params.from_dict for a mapping)")
    record = tuple(record)  # once: an iterator would be empty the second time it is read
    if isinstance(graphs, Batch):
        net = graphs
        if net.params is not params and net.params != params:
            raise ParameterError(f"the Batch was compiled with other parameters than it is run with "
                                 f"({params_difference(net.params, params)}, compiled against run): run it with "
                                 "params=batch.params, or compile the graphs with these params")
    else:
        if hasattr(graphs, "nodes"):
            graphs = [graphs]
        graphs = list(graphs)
        if not graphs:
            raise ParameterError("graphs is empty: allowed one or more network graphs")
        _check_steps(theta_d)
        net = compile_batch(graphs, params)
    n_ctrl = net.n_ctrl
    _check_size(net, theta_d, spikes, len(record))
    for name in record:
        if name not in RECORDABLE:
            raise ParameterError(f"record: {name!r} is not recordable: allowed {', '.join(RECORDABLE)}")
    td = check_theta_d(theta_d, n_ctrl)
    if theta0 is not None:
        theta0 = check_theta0(theta0, n_ctrl)
    out = run(net, td, params=params, theta0=theta0, record=record, spikes=spikes)
    layout = net
    trains = None
    if spikes:
        spk = out["spikes"]
        steps, cols = np.nonzero(spk)
        order = np.lexsort((steps, cols))
        steps, cols = steps[order], cols[order]
        per_neuron = np.split(steps, np.searchsorted(cols, np.arange(1, spk.shape[1])))
        trains = tuple({nid: per_neuron[i].astype(np.int64) for i, nid in zip(layout.local[b], layout.node_ids[b])}
                       for b in range(n_ctrl))
    states = {name: tuple(np.ascontiguousarray(out[name][:, layout.local[b]]) for b in range(n_ctrl))
              for name in record}
    n = td.shape[1]
    return SimResult(t=np.arange(n) * params.dt, theta=out["theta"], theta_d=td, spikes=trains,
                     nodes=layout.node_ids, states=states, backend=backend,
                     params=params)


def _check_steps(theta_d: ArrayLike) -> int:
    from snnctl.limits import MAX_STEPS, check_limit

    n_steps = int(np.shape(theta_d)[-1]) if np.ndim(theta_d) else 1
    check_limit("time steps of the simulation", n_steps, MAX_STEPS, "simulate a shorter time (docs/limits.md)")
    return n_steps


def _check_size(net: Batch, theta_d: ArrayLike, spikes: bool, n_variables: int) -> None:
    """Refuse a run over the limits of :mod:`snnctl.limits` before anything is allocated."""
    from snnctl.limits import MAX_RECORD_BYTES, check_limit, record_bytes

    n_steps = _check_steps(theta_d)
    n_neurons = len(net.ctrl)
    need = record_bytes(net.n_ctrl, n_steps, n_neurons, spikes=spikes, n_variables=n_variables)
    check_limit(f"bytes recorded ({n_steps:,} steps x {n_neurons:,} neurons)", need, MAX_RECORD_BYTES,
                "simulate a shorter time, a smaller word, or without spikes (docs/limits.md)")
