"""The Brian2 backend: network graph(s) → one :class:`brian2.Network`.

The model and the order of operations are those of :mod:`snnctl.sim.reference`
(read its docstring); this module maps them onto Brian2's schedule so that the
arithmetic is the same IEEE operations in the same order, and spikes agree step
for step. One Network holds a whole batch of controllers (so a search
generation pays Brian2's set-up cost once):

========================  =================================================================
object                    role
========================  =================================================================
``neurons``               one NeuronGroup with every eN, dN, PSI and MN of every controller
                          (variables ``u, v, isyn, h``; per-neuron constants ``du, dv, vth,
                          a_in, a_d, ctrl``; ``theta``/``theta_prev`` linked from ``joint``)
``joint``                 NeuronGroup of one θ per controller (the plant), with ``count``
``theta_d``               2-D :class:`~brian2.TimedArray` (time × controller), radians
``syn``                   Synapses eN→MN (motor), dN→eN (speed), eN→PSI (static); ``on_pre``
                          applies Eq. 3 and adds ``(W*f)*g`` to ``isyn_post``
``presyn``                Synapses PSI→eN; ``on_pre`` adds ``U_PSI`` to the eN's inhibition h
``act``                   Synapses MN→joint; ``on_pre`` counts ±1 per spike
========================  =================================================================

Schedule of one Brian2 time step *n* (``when``/``order``):

* ``groups``: ``neurons`` run_regularly — drives, ``u = u*du; u = u + isyn;
  u = u + I; isyn = 0; v = v*dv; v = v + u`` (step 1 of the reference)
* ``thresholds``: ``v >= vth``
* ``before_synapses``: ``h = h*d_PSI`` (neurons), ``f = f*dfac`` (syn)
* ``synapses``: ``presyn`` (order 0), ``syn`` (order 1), ``act`` (order 2) — step 2
* ``after_synapses``: ``joint``: ``theta_prev = theta; theta = theta + step*count;
  count = 0`` — step 3
* ``resets``: ``v = 0``

Every statement is a single binary operation so that Brian2's expression
rewriting (SymPy) cannot change the association of floating-point operations;
inputs to ``isyn`` are added in increasing presynaptic index, as in the reference.
For the Cython target the C++ compiler runs without ``-ffast-math`` and with
``-ffp-contract=off`` (no fused multiply-add), for the same reason.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from snnctl.errors import BackendError
from snnctl.sim.params import DEFAULT_PARAMS
from snnctl.sim.reference import Batch, compile_batch

if TYPE_CHECKING:  # (an import the standalone Brian2 script of snnctl.export need not provide)
    from snnctl.sim.params import Params

__all__ = ["build_network", "run_network", "simulate", "TARGETS", "cache_dir"]

#: Code-generation targets this backend supports.
TARGETS = ("numpy", "cython")

_NEURON_EQS = """
u : 1
v : 1
isyn : 1
h : 1
du : 1 (constant)
dv : 1 (constant)
vth : 1 (constant)
a_in : 1 (constant)
a_d : 1 (constant)
dpsi : 1 (constant)
ctrl : integer (constant)
theta_l : 1 (linked)
thetap_l : 1 (linked)
"""

_NEURON_UPDATE = """
e = theta_d_ta(t, ctrl) - theta_l
Ie = e*a_in
dth = theta_l - thetap_l
Id = dth*a_d
I = Ie + Id
u = u*du
u = u + isyn
u = u + I
isyn = 0
v = v*dv
v = v + u
"""

_SYN_EQS = """
W : 1 (constant)
f : 1
dfac : 1 (constant)
Ufac : 1 (constant)
fmax : 1 (constant)
gtop : 1 (constant)
m : 1 (constant)
"""

_SYN_ON_PRE = """
f = clip(f + Ufac, 0, fmax)
wf = W*f
hm = h_pre*m
g0 = gtop - hm
g = clip(g0, 0, inf)
weff = wf*g
isyn_post += weff
"""


def cache_dir() -> Path:
    """Brian2's Cython cache: ``$SNNCTL_CACHE`` or ``~/.cache/snnctl/brian2`` (never inside the repository).

    Examples
    --------
    >>> import os, tempfile
    >>> from unittest import mock
    >>> with tempfile.TemporaryDirectory() as tmp, mock.patch.dict(os.environ, {"SNNCTL_CACHE": tmp}):
    ...     path = cache_dir()
    ...     path.parent == Path(tmp), path.name, path.is_dir()
    (True, 'brian2', True)
    """
    base = os.environ.get("SNNCTL_CACHE")
    if base:
        path = Path(base) / "brian2"
    else:
        home = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
        path = home / "snnctl" / "brian2"
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        path = Path(tempfile.gettempdir()) / "snnctl-brian2"
        path.mkdir(parents=True, exist_ok=True)
    return path


def _set_prefs(b2: Any, target: str) -> None:
    if target not in TARGETS:
        raise BackendError(f"Brian2 code-generation target {target!r} is unknown: allowed {', '.join(TARGETS)}")
    b2.prefs.codegen.target = target
    b2.prefs.core.default_float_dtype = np.float64
    if target == "cython":
        b2.prefs.codegen.runtime.cython.cache_dir = str(cache_dir())
        # Exact IEEE arithmetic: no -ffast-math reassociation, no FMA contraction.
        b2.prefs.codegen.cpp.extra_compile_args_gcc = ["-w", "-O2", "-ffp-contract=off", "-fno-fast-math"]


def build_network(net: Batch | Sequence[Any], theta_d: Any, *, params: Params = DEFAULT_PARAMS, theta0: Any = None,
                  target: str = "numpy", record: Sequence[str] = ()) -> tuple[Any, dict[str, Any]]:
    """Build one :class:`brian2.Network` simulating a batch of controllers.

    ``net`` is a compiled :class:`~snnctl.sim.reference.Batch` (or a list of graphs, compiled here), compiled
    with ``params`` (:func:`snnctl.sim.simulate` refuses a batch of other parameters; this function, which the
    standalone scripts of :mod:`snnctl.export` also carry, reads both as given); ``theta_d`` has shape
    (B, n_steps). Returns ``(network, objects)``, where ``objects`` is a dict of the
    named objects above plus ``batch`` (the compiled layout) and the monitors ``spikemon``, ``thetamon``
    (and ``statemon`` when ``record``).

    Examples
    --------
    Brian2 is imported and its network built, so this example is not run by the doctests (a Brian2 import
    takes seconds); ``tests/sim/test_parity.py`` runs the same comparison.

    >>> from snnctl.network import genome_graph
    >>> from snnctl.sim import reference
    >>> net = reference.compile_batch([genome_graph([0, 0, 0, 0, 0, 1, 1])])
    >>> network, objects = build_network(net, np.full((1, 20), 0.5), theta0=0.0)  # doctest: +SKIP
    >>> sorted(objects)  # doctest: +SKIP
    ['act', 'batch', 'dt', 'joint', 'n_steps', 'neurons', 'spikemon', 'syn', 'theta_d', 'thetamon']
    """
    import brian2 as b2

    _set_prefs(b2, target)
    net_layout = net if isinstance(net, Batch) else compile_batch(net, params)
    theta_d = np.asarray(theta_d, dtype=np.float64)
    B, n_steps = theta_d.shape
    dt = params.dt * b2.second
    th0 = theta_d[:, 0] if theta0 is None else np.broadcast_to(np.asarray(theta0, dtype=np.float64), (B,))
    N = len(net_layout.ctrl)

    theta_d_ta = b2.TimedArray(np.ascontiguousarray(theta_d.T), dt=dt, name="theta_d_ta")
    joint = b2.NeuronGroup(B, "theta : 1\ntheta_prev : 1\ncount : 1\njstep : 1 (constant)", dt=dt,
                           name="joint")
    joint.theta = th0
    joint.theta_prev = th0
    joint.jstep = net_layout.joint_step
    # Two operations: in one code block Brian2's numpy target may alias theta_prev to theta.
    joint.run_regularly("theta_prev = theta", when="after_synapses", order=0, name="joint_prev")
    joint.run_regularly("sc = jstep*count\ntheta = theta + sc\ncount = 0", when="after_synapses", order=1,
                        name="joint_update")

    neurons = b2.NeuronGroup(N, _NEURON_EQS, threshold="v >= vth", reset="v = 0", dt=dt, name="neurons",
                             namespace={"theta_d_ta": theta_d_ta})
    neurons.du = net_layout.du
    neurons.dv = net_layout.dv
    neurons.vth = net_layout.vth
    neurons.a_in = net_layout.a_in
    neurons.a_d = net_layout.a_d
    neurons.ctrl = net_layout.ctrl
    dpsi = np.ones(N)
    dpsi[net_layout.psi_en] = params.d_PSI
    neurons.dpsi = dpsi
    neurons.theta_l = b2.linked_var(joint, "theta", index=net_layout.ctrl)
    neurons.thetap_l = b2.linked_var(joint, "theta_prev", index=net_layout.ctrl)
    neurons.run_regularly(_NEURON_UPDATE, when="groups", order=0, name="neurons_update")
    neurons.run_regularly("h = h*dpsi", when="before_synapses", order=0, name="psi_decay")
    objs = [joint, neurons]

    S = len(net_layout.syn_W)
    syn = None
    if S:
        syn = b2.Synapses(neurons, neurons, _SYN_EQS, on_pre=_SYN_ON_PRE, dt=dt, name="syn", order=1)
        syn.connect(i=net_layout.syn_pre, j=net_layout.syn_post)
        syn.W = net_layout.syn_W
        syn.f = net_layout.f_init
        syn.dfac = net_layout.dfac
        syn.Ufac = net_layout.Ufac
        syn.fmax = net_layout.fmax
        has_g = net_layout.syn_h >= 0
        syn.gtop = np.where(has_g, params.g_max, 1.0)
        syn.m = np.where(has_g, 1.0, 0.0)
        syn.run_regularly("f = f*dfac", when="before_synapses", order=1, name="fac_decay")
        objs.append(syn)
    if len(net_layout.psi_en):
        presyn = b2.Synapses(neurons, neurons, "Upsi : 1 (constant)", on_pre="h_post = h_post + Upsi", dt=dt,
                             name="presyn", order=0)
        presyn.connect(i=net_layout.psi_src, j=net_layout.psi_en)
        presyn.Upsi = params.U_PSI
        objs.append(presyn)
    act = b2.Synapses(neurons, joint, "sgn : 1 (constant)", on_pre="count_post += sgn", dt=dt, name="act",
                      order=2)
    act.connect(i=np.arange(net_layout.mn_lo, N), j=net_layout.ctrl[net_layout.mn_lo:])
    act.sgn = net_layout.mn_sign
    objs.append(act)

    spikemon = b2.SpikeMonitor(neurons, name="spikemon")
    thetamon = b2.StateMonitor(joint, "theta", record=True, when="start", order=0, name="thetamon")
    objs += [spikemon, thetamon]
    out = {"neurons": neurons, "joint": joint, "syn": syn, "act": act, "theta_d": theta_d_ta, "batch": net_layout,
           "spikemon": spikemon, "thetamon": thetamon, "n_steps": n_steps, "dt": dt}
    if record:
        statemon = b2.StateMonitor(neurons, list(record), record=True, when="end", order=0, name="statemon")
        objs.append(statemon)
        out["statemon"] = statemon
    network = b2.Network(*objs)
    return network, out


def run_network(network: Any, objects: dict[str, Any]) -> dict[str, Any]:
    """Run a network from :func:`build_network` for its ``n_steps``; return the reference-style dict.

    Examples
    --------
    Not run by the doctests (a Brian2 import takes seconds); ``tests/sim/test_parity.py`` runs the same.

    >>> from snnctl.network import genome_graph
    >>> from snnctl.sim import reference
    >>> net = reference.compile_batch([genome_graph([0, 0, 0, 0, 0, 1, 1])])
    >>> theta_d = np.full((1, 20), 0.5)
    >>> out = run_network(*build_network(net, theta_d, theta0=0.0))  # doctest: +SKIP
    >>> spec = reference.simulate(net, theta_d, theta0=0.0)
    >>> bool(np.array_equal(out["theta"], spec["theta"]))  # doctest: +SKIP
    True
    >>> bool(np.array_equal(out["spikes"], spec["spikes"]))  # doctest: +SKIP
    True
    """
    import brian2 as b2

    n_steps = objects["n_steps"]
    network.run(n_steps * objects["dt"], namespace={})
    net_layout = objects["batch"]
    N = len(net_layout.ctrl)
    spikemon = objects["spikemon"]
    steps = np.rint(np.asarray(spikemon.t / objects["dt"])).astype(np.int64)
    spikes = np.zeros((n_steps, N), dtype=bool)
    spikes[steps, np.asarray(spikemon.i, dtype=np.int64)] = True
    theta = np.array(objects["thetamon"].theta, dtype=np.float64)
    out: dict[str, Any] = {"theta": theta, "spikes": spikes}
    if "statemon" in objects:
        for name in objects["statemon"].record_variables:
            out[name] = np.array(getattr(objects["statemon"], name), dtype=np.float64).T
    del b2
    return out


def simulate(net: Batch | Sequence[Any], theta_d: Any, *, params: Params = DEFAULT_PARAMS, theta0: Any = None,
             record: Sequence[str] = (), target: str = "numpy") -> dict[str, Any]:
    """Build and run one Network for the batch; return the same dict as :func:`snnctl.sim.reference.simulate`.

    Examples
    --------
    Not run by the doctests (a Brian2 import takes seconds); ``tests/sim/test_parity.py`` runs the same.

    >>> from snnctl.network import genome_graph
    >>> from snnctl.sim import reference
    >>> net = reference.compile_batch([genome_graph([0, 0, 0, 0, 0, 1, 1])])
    >>> out = simulate(net, np.full((1, 20), 0.5), theta0=0.0, record=["v"])  # doctest: +SKIP
    >>> sorted(out), out["v"].shape  # doctest: +SKIP
    (['spikes', 'theta', 'v'], (20, 4))
    """
    import brian2 as b2

    b2.start_scope()
    network, objects = build_network(net, theta_d, params=params, theta0=theta0, target=target, record=record)
    return run_network(network, objects)
