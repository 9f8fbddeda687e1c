"""The simulator backends, chosen by name from one registry (as Brian2 chooses devices).

A backend is a function ``run(net, theta_d, *, params, theta0, record, spikes) -> dict`` over a compiled
:class:`~snnctl.sim.reference.Batch` (both backends read the same layout), returning ``theta`` (B, n_steps),
``spikes`` (n_steps, N) bool over the batch's neuron layout (or ``None`` when ``spikes`` is false and the
backend can skip them) and one (n_steps, N) array per recorded variable. :func:`snnctl.sim.simulate` wraps the
result in a :class:`~snnctl.sim.SimResult`.

Examples
--------
>>> available_backends()
('reference', 'brian2', 'brian2-cython')
>>> get_backend("nest")
Traceback (most recent call last):
...
snnctl.errors.BackendError: unknown simulator backend 'nest': allowed 'reference', 'brian2', 'brian2-cython'
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Protocol

from snnctl.errors import BackendError

if TYPE_CHECKING:
    from snnctl.sim.params import Params
    from snnctl.sim.reference import Batch

__all__ = ["BackendRun", "register_backend", "get_backend", "available_backends"]


class BackendRun(Protocol):
    """The run function of a backend: a compiled batch and its inputs in, the reference-style dict out.

    Examples
    --------
    >>> run = get_backend("reference")
    >>> import numpy as np
    >>> from snnctl.network import genome_graph
    >>> from snnctl.sim import DEFAULT_PARAMS
    >>> from snnctl.sim.reference import compile_batch
    >>> out = run(compile_batch([genome_graph([0, 0, 0, 0, 0, 1, 1])]), np.full((1, 50), 0.5),
    ...           params=DEFAULT_PARAMS, theta0=0.0, record=(), spikes=True)
    >>> out["theta"].shape, out["spikes"].shape
    ((1, 50), (50, 4))
    """

    def __call__(self, net: Batch, theta_d: Any, *, params: Params, theta0: Any, record: Sequence[str],
                 spikes: bool) -> dict[str, Any]: ...


_REGISTRY: dict[str, BackendRun] = {}


def register_backend(name: str, run: BackendRun) -> BackendRun:
    """Register ``run`` under ``name`` (replacing an earlier registration of that name).

    Examples
    --------
    >>> run = get_backend("reference")
    >>> register_backend("reference", run) is run  # registering again replaces, keeping the order
    True
    >>> available_backends()
    ('reference', 'brian2', 'brian2-cython')
    """
    _REGISTRY[str(name)] = run
    return run


def get_backend(name: str) -> BackendRun:
    """Return the run function of backend ``name``; :class:`~snnctl.errors.BackendError` if unknown.

    Examples
    --------
    >>> get_backend("brian2").__name__
    'brian2_numpy'
    >>> get_backend(None)
    Traceback (most recent call last):
    ...
    snnctl.errors.BackendError: unknown simulator backend None: allowed 'reference', 'brian2', 'brian2-cython'
    """
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        allowed = ", ".join(repr(k) for k in _REGISTRY)
        raise BackendError(f"unknown simulator backend {name!r}: allowed {allowed}") from None


def available_backends() -> tuple[str, ...]:
    """Names of the registered backends, in registration order.

    Examples
    --------
    >>> "reference" in available_backends()
    True
    """
    return tuple(_REGISTRY)


def _reference(net: Batch, theta_d: Any, *, params: Params, theta0: Any, record: Sequence[str],
               spikes: bool) -> dict[str, Any]:
    from snnctl.sim import reference

    return reference.simulate(net, theta_d, theta0=theta0, record=record, spikes=spikes)


def _brian2(target: str) -> BackendRun:
    def run(net: Batch, theta_d: Any, *, params: Params, theta0: Any, record: Sequence[str],
            spikes: bool) -> dict[str, Any]:  # Brian2 always monitors spikes
        from snnctl.sim import brian2_backend

        return brian2_backend.simulate(net, theta_d, params=params, theta0=theta0, record=record, target=target)

    run.__name__ = f"brian2_{target}"
    return run


register_backend("reference", _reference)
register_backend("brian2", _brian2("numpy"))
register_backend("brian2-cython", _brian2("cython"))
