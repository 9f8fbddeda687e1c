r"""NIR export: a controller as a graph of the Neuromorphic Intermediate Representation (:mod:`nir`).

One controller (one DOF) becomes one :class:`nir.NIRGraph`, closed loop included: the input is the desired
angle θd (radians), the output the joint angle θ (radians). Nodes:

=================================  ==========================================================================
node                               role
=================================  ==========================================================================
``theta_d`` (Input)                the desired angle, shape (1,)
``eN``, ``dN``, ``PSI``, ``MN``    one CubaLIF per neuron kind (a LIF when the kind has no current decay),
                                   neurons in the order of :func:`snnctl.sim.reference.compile_batch`
``err_d``, ``err_theta`` (Linear)  +θd and -θ, summed into ``drive_eN`` (Linear, :math:`k_{in} g \sigma / c`
                                   per eN): Eq. 1's analog eN drive
``dtheta_now``, ``dtheta_prev``    +θ and -θ(n-1), summed into ``drive_dN`` (Linear, :math:`\sigma k_d / (dt\,c)`
                                   per dN)
``theta_prev`` (Delay)             θ one step late (delay = dt)
``speed``, ``static``, ``motor``   the static synapses dN→eN, eN→PSI, eN→MN (Linear, post × pre)
``actuation`` (Linear)             ±1 per MN: the push-pull spike count
``joint_step`` (Linear)            Δ, radians per counted spike
``theta`` (I, Integrator)          the joint, ``r = dt``
``theta_out`` (Output)             θ, shape (1,)
=================================  ==========================================================================

Discrete-time semantics (``metadata["snnctl"]["semantics"] == "snnctl-discrete-1"``)
--------------------------------------------------------------------------------------
NIR defines its nodes by ODEs; a controller is a discrete-time model (§3.4), so the file states how to step
it with the time step ``dt`` of the graph's metadata. With decays :math:`d_{syn} = e^{-dt/\tau_{syn}}`,
:math:`d_{mem} = e^{-dt/\tau_{mem}}` (the exported τ are chosen so that these round-trip to the model's
``du``, ``dv`` exactly), step *n* is:

1. **Neurons**, all together, from the state at the step's start: a node's input *x* is the sum of its
   incoming edges **in the order of the graph's edge list**, each edge's value evaluated through the static
   nodes (a Linear's output is :math:`\sum_j W_{ij} x_j` summed over *j* in increasing order); an edge from a
   neuron node carries that node's spikes *of the previous step*. CubaLIF: ``I = I*d_syn``, then
   ``I = I + w_in*x_k`` edge by edge; ``v = v*d_mem + r*I``; spike ``s = v >= v_threshold``; ``v = v_reset``
   where spiking (``v_leak = 0``). LIF is the same with ``I = x``.
2. **Joint and delay**, from the neurons' new spikes: the Delay takes the integrator's value at the step's
   start; the integrator adds ``(dt/r) * input``.

θd enters at step *n* as θd(n); the integrator and the delay start at θ0 (the first θd unless given), the
other states at 0. This is exactly :mod:`snnctl.sim.reference`'s step, written as a graph; the reference
simulator of these semantics, :func:`simulate_nir`, reproduces snnctl's θ and spikes bit for bit (on a
controller with dynamic synapses too, with their extension below).

Dynamic synapses
----------------
Facilitation (Eq. 3) and presynaptic inhibition (Eq. 4) have no NIR node. :func:`controller_to_nir` refuses
them (:class:`~snnctl.errors.ExportError` naming the controller) unless ``extensions=True``, which records
them as metadata of the ``motor`` node under ``"snnctl_dynamic"`` (``fac``: mask post × pre, ``d_fac``,
``U_fac``, ``f_max``, ``f0``; ``psi``: index of the PSI gating each pre eN or -1, ``d_PSI``, ``U_PSI``,
``g_max``) — a NIR reader that ignores metadata then simulates the controller without them;
``simulate_nir(..., dynamic=True)`` simulates them: after the joint, from the step's new spikes,
``h = h*d_PSI``, ``h = h + U_PSI*s_PSI``; ``f = f*d_fac``, ``f = min(f + U_fac, f_max)`` where the pre eN
spiked; the ``motor`` weights of the next step are ``(W*f)*max(g_max - h, 0)`` (the factor on gated pre eNs
only).

Examples
--------
>>> import numpy as np
>>> from snnctl.network import genome_graph
>>> g = controller_to_nir(genome_graph([0, 0, 0, 0, 0, 20, 20]))
>>> sorted(g.nodes)[:4], type(g.nodes["MN"]).__name__
(['MN', 'actuation', 'drive_eN', 'eN'], 'CubaLIF')
>>> out = simulate_nir(g, np.full(400, 0.5), theta0=0.0)
>>> bool(0.45 < out["theta"][-1] < 0.55)
True
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from snnctl.errors import ExportError
from snnctl.sim.params import DEFAULT_PARAMS, Params

__all__ = ["SEMANTICS", "controller_to_nir", "simulate_nir", "write_nir", "nir_bytes", "read_nir", "tau_for_decay"]

#: The name of the discrete-time semantics this module writes and :func:`simulate_nir` implements.
SEMANTICS = "snnctl-discrete-1"

_KINDS = ("eN", "dN", "PSI", "MN")


def tau_for_decay(decay: float, dt: float) -> float:
    """A time constant τ with ``exp(-dt/τ) == decay`` exactly in float64 (0 for a decay of 0).

    >>> tau = tau_for_decay(0.98, 0.001)
    >>> float(np.exp(-0.001 / tau)) == 0.98
    True
    """
    decay, dt = float(decay), float(dt)
    if decay == 0.0:
        return 0.0
    if not 0.0 < decay < 1.0:
        raise ExportError(f"decay {decay!r} is not in [0, 1): NIR time constants need a decaying state")
    tau = -dt / math.log(decay)
    cands = [tau]
    lo = hi = tau
    for _ in range(200):
        lo, hi = np.nextafter(lo, 0.0), np.nextafter(hi, np.inf)
        cands += [float(hi), float(lo)]
    for c in cands:
        if float(np.exp(-dt / c)) == decay:
            return float(c)
    raise ExportError(f"no float64 time constant gives the decay {decay!r} exactly with dt = {dt!r}")


def _decay(tau: Any, dt: float) -> np.ndarray:
    tau = np.asarray(tau, dtype=float)
    with np.errstate(divide="ignore"):
        return np.where(tau > 0, np.exp(-dt / np.where(tau > 0, tau, 1.0)), 0.0)


def _neuron_node(nir: Any, du: np.ndarray, dv: np.ndarray, vth: np.ndarray, dt: float) -> Any:
    n = len(du)
    tau_mem = np.array([tau_for_decay(x, dt) for x in dv])
    one, zero = np.ones(n), np.zeros(n)
    if np.all(du == 0):
        return nir.LIF(tau=tau_mem, r=one, v_leak=zero, v_threshold=vth.copy(), v_reset=zero.copy())
    tau_syn = np.array([tau_for_decay(x, dt) for x in du])
    return nir.CubaLIF(tau_syn=tau_syn, tau_mem=tau_mem, r=one, v_leak=zero, v_threshold=vth.copy(),
                       v_reset=zero.copy(), w_in=one.copy())


def controller_to_nir(graph: Any, params: Params = DEFAULT_PARAMS, *, name: str = "controller",
                      extensions: bool = False, metadata: dict | None = None) -> Any:
    """The :class:`nir.NIRGraph` of one controller's network graph (see the module docstring).

    Parameters
    ----------
    graph : networkx.DiGraph
        A schema-1 graph from :func:`snnctl.network.word_to_graph`.
    params : Params
        The model parameters the controller runs with.
    name : str
        What the controller is called in error messages and the metadata (its DOF).
    extensions : bool
        Record facilitation and presynaptic inhibition as ``motor`` metadata instead of refusing them.
    metadata : dict, optional
        More entries for ``metadata["snnctl"]`` (word, genes, ...).

    Raises
    ------
    ExportError
        If the controller has dynamic synapses and ``extensions`` is false.
    """
    import nir

    from snnctl.sim.reference import compile_batch

    net = compile_batch([graph], params)
    dt = float(params.dt)
    E, D, lo, N = net.n_en, net.n_dn, net.mn_lo, len(net.kind)
    dynamic = bool(np.any(net.syn_fac)) or len(net.psi_en) > 0
    if dynamic and not extensions:
        what = [w for w, on in (("facilitation", np.any(net.syn_fac)), ("presynaptic inhibition",
                                                                        len(net.psi_en) > 0)) if on]
        raise ExportError(f"controller {name!r} uses {' and '.join(what)}, which NIR has no node for; export "
                          "it with extensions (snnctl export --nir-extensions; extensions=True in Python) to "
                          "record them as metadata, or choose a word without fac/adapt")
    spans = {"eN": (0, E), "dN": (E, E + D), "PSI": (E + D, lo), "MN": (lo, N)}
    nodes: dict = {"theta_d": nir.Input(input_type={"input": np.array([1])}),
                   "theta_out": nir.Output(output_type={"output": np.array([1])})}
    edges: list = []
    for k in _KINDS:
        a, b = spans[k]
        if b > a:
            nodes[k] = _neuron_node(nir, net.du[a:b], net.dv[a:b], net.vth[a:b], dt)
            nodes[k].metadata = {"neurons": [str(net.node_ids[0][list(net.local[0]).index(i)])
                                             for i in range(a, b)]}

    def mat(kind_code: int, post: str, pre: str) -> np.ndarray | None:
        (pa, pb), (qa, qb) = spans[post], spans[pre]
        sel = net.syn_kind == kind_code
        if not np.any(sel):
            return None
        W = np.zeros((pb - pa, qb - qa))
        W[net.syn_post[sel] - pa, net.syn_pre[sel] - qa] = net.syn_W[sel]
        return W

    # the joint first: every later edge order below is the order the semantics sum in
    nodes["theta"] = nir.I(r=np.array([dt]))
    nodes["theta_prev"] = nir.Delay(delay=np.array([dt]))
    edges += [("theta", "theta_out"), ("theta", "theta_prev")]
    speed = mat(1, "eN", "dN") if D else None
    if speed is not None:
        nodes["speed"] = nir.Linear(weight=speed)
        edges += [("dN", "speed"), ("speed", "eN")]
    nodes["err_d"] = nir.Linear(weight=np.array([[1.0]]))
    nodes["err_theta"] = nir.Linear(weight=np.array([[-1.0]]))
    nodes["drive_eN"] = nir.Linear(weight=net.a_in[:E, None].copy())
    edges += [("theta_d", "err_d"), ("theta", "err_theta"), ("err_d", "drive_eN"), ("err_theta", "drive_eN"),
              ("drive_eN", "eN")]
    if D:
        nodes["dtheta_now"] = nir.Linear(weight=np.array([[1.0]]))
        nodes["dtheta_prev"] = nir.Linear(weight=np.array([[-1.0]]))
        nodes["drive_dN"] = nir.Linear(weight=net.a_d[E:E + D, None].copy())
        edges += [("theta", "dtheta_now"), ("theta_prev", "dtheta_prev"), ("dtheta_now", "drive_dN"),
                  ("dtheta_prev", "drive_dN"), ("drive_dN", "dN")]
    static = mat(2, "PSI", "eN") if lo > E + D else None
    if static is not None:
        nodes["static"] = nir.Linear(weight=static)
        edges += [("eN", "static"), ("static", "PSI")]
    nodes["motor"] = nir.Linear(weight=mat(0, "MN", "eN"))
    edges += [("eN", "motor"), ("motor", "MN")]
    if dynamic:
        m = net.syn_kind == 0
        fac = np.zeros((N - lo, E), dtype=bool)
        fac[net.syn_post[m] - lo, net.syn_pre[m]] = net.syn_fac[m]
        psi = np.full(E, -1, dtype=np.int64)
        psi[net.psi_en] = net.psi_src - (E + D)
        nodes["motor"].metadata = {"snnctl_dynamic": {
            "fac": fac.astype(np.int64), "d_fac": params.d_fac, "U_fac": params.U_fac, "f_max": params.f_max,
            "f0": params.f0, "psi": psi, "d_PSI": params.d_PSI, "U_PSI": params.U_PSI, "g_max": params.g_max}}
    nodes["actuation"] = nir.Linear(weight=net.mn_sign[None, :].copy())
    nodes["joint_step"] = nir.Linear(weight=np.array([[float(net.joint_step[0])]]))
    edges += [("MN", "actuation"), ("actuation", "joint_step"), ("joint_step", "theta")]
    meta = {"semantics": SEMANTICS, "dt": dt, "name": str(name), "dynamic_synapses": int(dynamic),
            "input_units": "rad", "output_units": "rad"}
    meta.update(metadata or {})
    return nir.NIRGraph(nodes=nodes, edges=edges, metadata={"snnctl": meta}, type_check=False)


def _check_text(value: Any, where: str) -> None:
    """Refuse text an HDF5 string cannot hold (a NUL character, text that is not valid Unicode) before writing."""
    if isinstance(value, dict):
        for k, v in value.items():
            _check_text(k, f"{where} key")
            _check_text(v, f"{where}[{k!r}]")
    elif isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray) and value.dtype.kind in "OUS"):
        for v in value:
            _check_text(v, where)
    elif isinstance(value, str):
        if "\0" in value:
            raise ExportError(f"{where} = {value!r} holds a NUL character, which a NIR file (HDF5 text) cannot "
                              "store; give the DOF another name")
        try:
            value.encode("utf-8")
        except UnicodeEncodeError:
            raise ExportError(f"{where} = {value!r} is not valid Unicode text (a byte of a non-UTF-8 name?), "
                              "which a NIR file cannot store; give the DOF another name") from None


def nir_bytes(graph: Any) -> bytes:
    """The bytes of the NIR file of ``graph`` (HDF5, as :func:`nir.write` writes it), made in memory.

    Everything a file holds is checked here, before anything is written: a DOF name, a motion name or any other
    text of the metadata that HDF5 cannot store raises :class:`~snnctl.errors.ExportError` naming it.
    """
    import io

    import nir

    name = _meta_name(graph)
    where = "" if name is None else f"controller {name!r}: "
    _check_text(dict(graph.metadata or {}), f"{where}metadata")
    for key, node in graph.nodes.items():
        _check_text(key, f"{where}node name")
        _check_text(dict(getattr(node, "metadata", None) or {}), f"{where}node {key!r} metadata")
    buf = io.BytesIO()
    try:
        nir.write(buf, graph)
    except (TypeError, ValueError) as exc:
        raise ExportError(f"cannot write the NIR graph of controller {name!r} ({exc})") from None
    return buf.getvalue()


def _meta_name(graph: Any) -> Any:
    return dict(dict(graph.metadata or {}).get("snnctl") or {}).get("name")


def write_nir(path: Any, graph: Any) -> None:
    """Write a NIR graph to ``path`` (HDF5, :func:`nir.write`) atomically: a finished file or none."""
    from snnctl._io import atomic_write_bytes

    atomic_write_bytes(path, nir_bytes(graph))


def read_nir(path: Any) -> Any:
    """Read a NIR file (:func:`nir.read`)."""
    import nir

    return nir.read(str(path), type_check=False)


def _meta(graph: Any) -> dict:
    meta = dict(graph.metadata or {}).get("snnctl")
    if not isinstance(meta, dict) or meta.get("semantics") != SEMANTICS:
        raise ExportError(f"not a graph of the {SEMANTICS} semantics (no metadata['snnctl']['semantics'])")
    return meta


def simulate_nir(graph: Any, theta_d: Any, *, theta0: float | None = None, dynamic: bool = False) -> dict:
    """Run a controller's NIR graph with the discrete-time semantics of the module docstring.

    A reference of the semantics, written from the NIR nodes alone (it does not use snnctl's simulator).

    Parameters
    ----------
    graph : nir.NIRGraph
        From :func:`controller_to_nir` or :func:`read_nir`.
    theta_d : array_like, shape (n_steps,)
        Desired angle (radians) per step.
    theta0 : float, optional
        Initial joint angle (default ``theta_d[0]``).
    dynamic : bool
        Also simulate the ``snnctl_dynamic`` extension (facilitation and presynaptic inhibition of the
        ``motor`` synapses, updated from each step's new spikes like the joint; see the module docstring);
        without it such a graph is refused.

    Returns
    -------
    dict
        ``theta`` (n_steps,) — θ(n) as used in step *n* — and ``spikes``: per neuron node, (n_steps, n) bool.
    """
    import nir

    meta = _meta(graph)
    dt = float(meta["dt"])
    motor = graph.nodes.get("motor")
    dyn = dict((motor.metadata or {}).get("snnctl_dynamic", {})) if motor is not None else {}
    if dyn and not dynamic:
        raise ExportError(f"graph {meta.get('name')!r} has dynamic synapses (snnctl_dynamic metadata); "
                          "simulate them with dynamic=True")
    theta_d = np.asarray(theta_d, dtype=np.float64).ravel()
    nodes, edges = graph.nodes, [tuple(e) for e in graph.edges]
    inputs: dict = {k: [a for a, b in edges if b == k] for k in nodes}
    neuron = [k for k, v in nodes.items() if isinstance(v, (nir.CubaLIF, nir.LIF))]
    integ = [k for k, v in nodes.items() if isinstance(v, nir.I)]
    delay = [k for k, v in nodes.items() if isinstance(v, nir.Delay)]
    size = {k: len(np.atleast_1d(nodes[k].v_threshold)) for k in neuron}
    st = {k: {"I": np.zeros(size[k]), "v": np.zeros(size[k]), "s": np.zeros(size[k])} for k in neuron}
    th0 = float(theta_d[0] if theta0 is None else theta0)
    x = {k: np.array([th0]) for k in integ}
    dl = {k: np.array([th0]) for k in delay}
    n_steps = len(theta_d)
    theta = np.empty(n_steps)
    spikes = {k: np.zeros((n_steps, size[k]), dtype=bool) for k in neuron}
    out_src = inputs[next(k for k, v in nodes.items() if isinstance(v, nir.Output))][0]
    weights = {k: np.asarray(v.weight, dtype=np.float64) for k, v in nodes.items()
               if isinstance(v, (nir.Linear, nir.Affine))}
    if dyn:
        W0 = weights["motor"]
        fac = np.asarray(dyn["fac"]).astype(bool)
        psi = np.asarray(dyn["psi"], dtype=np.int64)
        dfac = np.where(fac, float(dyn["d_fac"]), 1.0)
        Ufac = np.where(fac, float(dyn["U_fac"]), 0.0)
        fmax = np.where(fac, float(dyn["f_max"]), 1.0)
        f = np.where(fac, float(dyn["f0"]), 1.0)
        h = np.zeros(len(psi))
        gated = psi >= 0
        motor_pre = inputs["motor"][0]

    def value(k: str, n: int, spk: dict) -> np.ndarray:
        node = nodes[k]
        if isinstance(node, nir.Input):
            return np.array([theta_d[n]])
        if k in spk:
            return spk[k]
        if k in x:
            return x[k]
        if k in dl:
            return dl[k]
        if isinstance(node, (nir.Linear, nir.Affine)):
            xin = summed(k, n, spk)
            W = weights[k]
            y = np.zeros(W.shape[0])
            for j in range(W.shape[1]):
                y = y + W[:, j] * xin[j]
            if isinstance(node, nir.Affine):
                y = y + np.asarray(node.bias, dtype=np.float64)
            return y
        raise ExportError(f"node {k!r} ({type(node).__name__}) is not part of the {SEMANTICS} semantics")

    def summed(k: str, n: int, spk: dict) -> np.ndarray:
        vals = [value(a, n, spk) for a in inputs[k]]
        total = vals[0]
        for v in vals[1:]:
            total = total + v
        return total

    for n in range(n_steps):
        theta[n] = value(out_src, n, {k: st[k]["s"] for k in neuron})[0]
        prev = {k: st[k]["s"] for k in neuron}
        new = {}
        for k in neuron:
            node, s = nodes[k], st[k]
            vals = [value(a, n, prev) for a in inputs[k]]
            dmem = _decay(node.tau if isinstance(node, nir.LIF) else node.tau_mem, dt)
            if isinstance(node, nir.CubaLIF):
                cur = s["I"] * _decay(node.tau_syn, dt)
                w_in = np.asarray(node.w_in, dtype=np.float64)
                for v in vals:
                    cur = cur + w_in * v
            else:
                cur = vals[0]
                for v in vals[1:]:
                    cur = cur + v
            vm = s["v"] * dmem + np.asarray(node.r, dtype=np.float64) * cur
            spk = vm >= np.asarray(node.v_threshold, dtype=np.float64)
            reset = np.zeros(size[k]) if node.v_reset is None else np.asarray(node.v_reset, dtype=np.float64)
            new[k] = {"I": cur, "v": np.where(spk, reset, vm), "s": spk.astype(np.float64)}
            spikes[k][n] = spk
        st = new
        spk_now = {k: st[k]["s"] for k in neuron}
        for k in delay:
            dl[k] = summed(k, n, spk_now).copy()
        for k in integ:
            r = float(np.asarray(nodes[k].r, dtype=np.float64).ravel()[0])
            x[k] = x[k] + (dt / r) * summed(k, n, spk_now)
        if dyn:  # Eq. 4 then Eq. 3 from the new spikes; the motor weights of the next step are (W*f)*g
            h = h * float(dyn["d_PSI"])
            h = h + float(dyn["U_PSI"]) * np.where(gated, spk_now["PSI"][np.maximum(psi, 0)] if gated.any()
                                                  else 0.0, 0.0)
            pre = spk_now[motor_pre].astype(bool)[None, :]
            f = f * dfac
            f = np.where(pre, np.minimum(f + Ufac, fmax), f)
            w = W0 * f
            g = np.maximum(float(dyn["g_max"]) - h, 0.0)
            w[:, gated] = w[:, gated] * g[gated][None, :]
            weights["motor"] = w
    return {"theta": theta, "spikes": spikes}
