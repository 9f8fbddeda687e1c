r"""NIR export: a controller as a graph of the Neuromorphic Intermediate Representation (:mod:`nir`).

One controller (one DOF) becomes one :class:`nir.NIRGraph` of NIR's own nodes, closed loop included: the
input is the desired angle θd (radians), the output the joint angle θ (radians). ``docs/nir.md`` gives the
mapping, what a simulator needs to run it and the errors measured in snnTorch and Spyx.

=================================  ==========================================================================
node                               role
=================================  ==========================================================================
``theta_d`` (Input)                the desired angle, shape (1,)
``eN``, ``dN``, ``PSI``, ``MN``    one CubaLIF per neuron kind (a LIF when the kind has no current decay),
                                   neurons in the order of :func:`snnctl.sim.reference.compile_batch`
``eN_prev``, ``dN_prev``,          Delay (one step, ``dt``): a spike reaches its synapses one step later
``MN_prev``                        (Eq. 1's ``isyn(n)`` from ``s(n-1)``)
``speed``, ``static``, ``motor``   the synapses dN→eN, eN→PSI, eN→MN (Linear, post × pre)
``err_d``, ``err_theta`` (Linear)  +θd and -θ, summed into ``drive_eN`` (Linear, :math:`k_{in} g \sigma / c`
                                   per eN): Eq. 1's analog eN drive
``dtheta_now``, ``dtheta_prev``    +θ and -θ(n-1), summed into ``drive_dN`` (Linear, :math:`\sigma k_d / (dt\,c)`
                                   per dN)
``theta_prev`` (Delay)             θ one step late
``actuation`` (Linear)             ±1 per MN: the push-pull spike count
``joint_step`` (Linear)            Δ, radians per counted spike
``theta`` (I, Integrator)          the joint, ``r = dt``
``theta_out`` (Output)             θ, shape (1,)
=================================  ==========================================================================

Semantics (``metadata["snnctl"]["semantics"] == "nir-euler-1"``)
------------------------------------------------------------------
NIR's ODEs stepped by forward Euler with the time step ``dt`` of the graph's metadata, the discretisation
snnTorch, Spyx and Norse use (a decay ``1 - dt/τ`` per step). Step *n*: every Delay outputs the value it took
in at step *n-1* (0 at step 0); the other nodes, in the order of the graph with the Delays cut (it has no
other cycle), each take the sum of their incoming edges and output their new state:

* CubaLIF: ``I ← I·(1 - dt/τ_syn) + (dt/τ_syn)·w_in·x``; ``v ← v·(1 - dt/τ_mem) + (dt/τ_mem)·r·I``; spike
  where ``v ≥ v_threshold``, then ``v ← v_reset`` (0); LIF the same with ``I = x``;
* Integrator: ``θ ← θ + (dt/r)·x``; Linear: ``W·x``;

then every Delay takes in its input. The exported time constants are ``τ = dt/(1 - d)`` for each of the
model's decays *d*, and ``w_in = τ_syn/dt``, ``r = τ_mem/dt``, each nudged to the float64 value for which
``1 - dt/τ == d`` and ``(dt/τ)·w_in == 1`` exactly: so these steps *are* Eq. 1 (``u ← u·d_u + isyn + I``,
``v ← v·d_v + u``) and the joint's ``θ(n+1) = θ(n) + Δ·count(n)``, and :func:`simulate_nir`, a float64
reference of the semantics written from the NIR nodes alone, reproduces snnctl's θ and spikes bit for bit.

NIR's states start at 0, so a simulator that cannot set an initial state runs the graph in coordinates
relative to the first angle: input ``θd - θ0``, output ``θ - θ0`` (the controller depends on θ only through
``θd - θ`` and ``θ(n) - θ(n-1)``). ``simulate_nir(..., theta0=)`` starts the integrator and ``theta_prev`` at
θ0 instead, which is the same run shifted by θ0.

Dynamic synapses
----------------
Facilitation (Eq. 3) and presynaptic inhibition (Eq. 4) multiply a synapse's weight by a state of its
presynaptic eN (``w = (W·f)·g``), a product of two signals that no NIR node computes. With ``extensions=True``
(``snnctl export`` always) the plain graph carries their **standard-node approximation**: the ``motor``
weights are ``W`` times each synapse's mean factor ``f·g`` at its eN's spikes over the fitted motion (given as
``theta_d``; without it ``f = 1``, ``g = g_max``), so every synapse transmits the same total weight over that
motion as in snnctl; and the exact model as the extension ``snnctl_dynamic``, metadata of the ``motor`` node
(``W``: the static weights, ``fac``: mask post × pre, ``d_fac``, ``U_fac``, ``f_max``, ``f0``; ``psi``: index
of the PSI gating each pre eN or -1, ``d_PSI``, ``U_PSI``, ``g_max``), named in
``metadata["snnctl"]["extensions"]`` (names, space-separated) with a one-line ``note``.
``simulate_nir(..., dynamic=True)`` simulates the extension: after the step, from its new spikes,
``h = h*d_PSI``, ``h = h + U_PSI*s_PSI``; ``f = f*d_fac``, ``f = min(f + U_fac, f_max)`` where the pre eN
spiked; the ``motor`` weights of the next step are ``(W*f)*max(g_max - h, 0)`` (the factor on gated pre eNs
only). Without ``extensions`` such a controller is refused.

Examples
--------
>>> import numpy as np
>>> from snnctl.network import genome_graph
>>> g = controller_to_nir(genome_graph([0, 0, 0, 0, 0, 20, 20]))
>>> sorted(g.nodes)[:4], type(g.nodes["MN"]).__name__
(['MN', 'MN_prev', 'actuation', 'drive_eN'], 'CubaLIF')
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

__all__ = ["SEMANTICS", "EXTENSION", "controller_to_nir", "simulate_nir", "step_order", "write_nir", "nir_bytes",
           "read_nir", "tau_for_decay", "euler_tau", "dynamic_factors"]

#: The name of the semantics this module writes and :func:`simulate_nir` implements.
SEMANTICS = "nir-euler-1"

#: The name of the extension that holds facilitation and presynaptic inhibition (metadata of ``motor``).
EXTENSION = "snnctl_dynamic"

_KINDS = ("eN", "dN", "PSI", "MN")

_NOTE = ("facilitation and presynaptic inhibition are the extension snnctl_dynamic (metadata of node 'motor'); "
         "the plain graph approximates them by constant motor weights, W times each synapse's mean f*g at its "
         "eN's spikes over {what}")


def tau_for_decay(decay: float, dt: float) -> float:
    """A time constant τ with ``exp(-dt/τ) == decay`` exactly in float64 (0 for a decay of 0).

    The exact (exponential) reading of a decay, for simulators that discretise NIR that way (see docs/nir.md).

    Examples
    --------
    >>> tau = tau_for_decay(0.98, 0.001)
    >>> float(np.exp(-0.001 / tau)) == 0.98
    True
    """
    decay, dt = float(decay), float(dt)
    if decay == 0.0:
        return 0.0
    if not 0.0 < decay < 1.0:
        raise ExportError(f"decay {decay!r} is not in [0, 1): NIR time constants need a decaying state")
    return _nudge(-dt / math.log(decay), lambda c: float(np.exp(-dt / c)) == decay,
                  f"no float64 time constant gives the decay {decay!r} exactly with dt = {dt!r}")


def _nudge(x: float, ok: Any, message: str | None) -> float:
    """The float64 nearest to ``x`` (within 200 steps either way) for which ``ok`` holds (else ``x`` itself,
    or an :class:`~snnctl.errors.ExportError` with ``message``)."""
    lo = hi = float(x)
    if ok(hi):
        return hi
    for _ in range(200):
        lo, hi = float(np.nextafter(lo, 0.0)), float(np.nextafter(hi, np.inf))
        for c in (hi, lo):
            if c > 0 and ok(c):
                return c
    if message is None:
        return float(x)
    raise ExportError(message)


def euler_tau(decay: float, dt: float) -> tuple[float, float]:
    """The time constant τ and input gain *r* whose forward-Euler step at ``dt`` is ``x ← x·decay + input``.

    Exactly in float64, ``1 - dt/τ == decay`` and ``(dt/τ)·r == 1``, wherever a float64 τ and *r* give that
    (every decay from 0.5 up; below, ``1 - dt/τ`` may be one rounding step off ``decay``).

    Examples
    --------
    >>> tau, r = euler_tau(0.98, 0.001)
    >>> 1 - 0.001 / tau == 0.98, (0.001 / tau) * r == 1.0
    (True, True)
    """
    decay, dt = float(decay), float(dt)
    if not 0.0 <= decay < 1.0:
        raise ExportError(f"decay {decay!r} is not in [0, 1): a forward-Euler NIR time constant needs a leak "
                          "(a decay of 1 would need τ = ∞)")
    tau = _nudge(dt / (1.0 - decay), lambda c: 1.0 - dt / c == decay, None)
    q = dt / tau
    r = _nudge(1.0 / q, lambda c: q * c == 1.0, None)
    return tau, r


def _neuron_node(nir: Any, du: np.ndarray, dv: np.ndarray, vth: np.ndarray, dt: float) -> Any:
    n = len(du)
    mem = [euler_tau(x, dt) for x in dv]
    tau_mem, r = np.array([t for t, _ in mem]), np.array([g for _, g in mem])
    zero = np.zeros(n)
    if np.all(du == 0):
        return nir.LIF(tau=tau_mem, r=r, v_leak=zero, v_threshold=vth.copy(), v_reset=zero.copy())
    syn = [euler_tau(x, dt) for x in du]
    return nir.CubaLIF(tau_syn=np.array([t for t, _ in syn]), tau_mem=tau_mem, r=r, v_leak=zero,
                       v_threshold=vth.copy(), v_reset=zero.copy(), w_in=np.array([g for _, g in syn]))


def dynamic_factors(graph: Any, params: Params = DEFAULT_PARAMS, theta_d: Any = None, *,
                    theta0: float | None = None) -> np.ndarray:
    """Each motor synapse's mean factor ``f·g`` at its presynaptic eN's spikes, snnctl running ``theta_d``.

    The standard-node approximation of facilitation and presynaptic inhibition: a synapse with weight
    ``W·factor`` transmits as much over that run as the dynamic one. Shape (n_MN, n_eN), in the order of
    the ``motor`` node; 1 for static synapses and where the eN never spikes. Without ``theta_d``, ``f = 1``
    and ``g = g_max``.

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> m = dynamic_factors(genome_graph([1, 0, 1, 1, 0, 5, 5]), theta_d=np.linspace(0, 0.5, 300))
    >>> m.shape, bool(np.all(m > 0))
    ((10, 2), True)
    """
    from snnctl.sim.reference import compile_batch, simulate

    net = compile_batch([graph], params)
    E, lo, N = net.n_en, net.mn_lo, len(net.kind)
    m = net.syn_kind == 0
    fac = np.zeros((N - lo, E), dtype=bool)
    fac[net.syn_post[m] - lo, net.syn_pre[m]] = net.syn_fac[m]
    gated = np.zeros(E, dtype=bool)
    gated[net.psi_en] = True
    if theta_d is None:
        return np.where(gated[None, :], float(params.g_max), 1.0) * np.ones((N - lo, E))
    td = np.asarray(theta_d, dtype=np.float64).ravel()
    s = simulate(net, td[None], theta0=theta0)["spikes"]
    f = np.full(E, float(params.f0))
    h = np.zeros(E)
    psi_of = np.full(E, -1, dtype=np.int64)
    psi_of[net.psi_en] = net.psi_src
    sum_f = np.zeros(E)
    sum_g = np.zeros(E)
    sum_fg = np.zeros(E)
    count = np.zeros(E)
    for n in range(len(td)):  # Eq. 3 and 4 from each step's spikes, as the reference updates them
        h = h * params.d_PSI
        h = h + params.U_PSI * np.where(gated, s[n, np.maximum(psi_of, 0)], 0.0)
        pre = s[n, :E]
        f = f * params.d_fac
        f = np.where(pre, np.minimum(f + params.U_fac, params.f_max), f)
        g = np.where(gated, np.maximum(params.g_max - h, 0.0), 1.0)
        sum_f += pre * f
        sum_g += pre * g
        sum_fg += pre * f * g
        count += pre
    k = np.maximum(count, 1)
    mf, mg, mfg = sum_f / k, sum_g / k, sum_fg / k
    out = np.where(fac, np.where(gated[None, :], mfg[None, :], mf[None, :]),
                   np.where(gated[None, :], mg[None, :], 1.0))
    return np.where(count[None, :] > 0, out, 1.0)


def controller_to_nir(graph: Any, params: Params = DEFAULT_PARAMS, *, name: str = "controller",
                      extensions: bool = False, metadata: dict | None = None, theta_d: Any = None,
                      theta0: float | None = None) -> Any:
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
        Export facilitation and presynaptic inhibition as the extension :data:`EXTENSION` plus their
        standard-node approximation in the ``motor`` weights, instead of refusing them.
    metadata : dict, optional
        More entries for ``metadata["snnctl"]`` (word, genes, ...).
    theta_d : array_like, optional
        The drive (radians per step) the approximation of dynamic synapses is measured on: the fitted motion's.
    theta0 : float, optional
        The initial angle of that run (default ``theta_d[0]``).

    Raises
    ------
    ExportError
        If the controller has dynamic synapses and ``extensions`` is false.

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> g = controller_to_nir(genome_graph([1, 0, 1, 1, 0, 5, 5]), extensions=True)
    >>> g.metadata["snnctl"]["extensions"], sorted(g.nodes["motor"].metadata["snnctl_dynamic"])[:3]
    ('snnctl_dynamic', ['U_PSI', 'U_fac', 'W'])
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
        raise ExportError(f"controller {name!r} uses {' and '.join(what)}, which no NIR node computes; export "
                          "it with extensions (extensions=True; snnctl export always does) to get the "
                          f"{EXTENSION} extension and its standard-node approximation")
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
            if k != "PSI":  # PSI spikes act only through the extension, from the step's new spikes
                nodes[f"{k}_prev"] = nir.Delay(delay=np.full(b - a, dt))
                edges.append((k, f"{k}_prev"))

    def mat(kind_code: int, post: str, pre: str) -> np.ndarray | None:
        (pa, pb), (qa, qb) = spans[post], spans[pre]
        sel = net.syn_kind == kind_code
        if not np.any(sel):
            return None
        W = np.zeros((pb - pa, qb - qa))
        W[net.syn_post[sel] - pa, net.syn_pre[sel] - qa] = net.syn_W[sel]
        return W

    # the joint first: the edge order below is the order in which a node's inputs are summed
    nodes["theta"] = nir.I(r=np.array([dt]))
    nodes["theta_prev"] = nir.Delay(delay=np.array([dt]))
    nodes["actuation"] = nir.Linear(weight=net.mn_sign[None, :].copy())
    nodes["joint_step"] = nir.Linear(weight=np.array([[float(net.joint_step[0])]]))
    edges += [("MN_prev", "actuation"), ("actuation", "joint_step"), ("joint_step", "theta"),
              ("theta", "theta_out"), ("theta", "theta_prev")]
    speed = mat(1, "eN", "dN") if D else None
    if speed is not None:
        nodes["speed"] = nir.Linear(weight=speed)
        edges += [("dN_prev", "speed"), ("speed", "eN")]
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
        edges += [("eN_prev", "static"), ("static", "PSI")]
    W = mat(0, "MN", "eN")
    assert W is not None  # every controller has motor synapses (check_graph)
    nodes["motor"] = nir.Linear(weight=W)
    edges += [("eN_prev", "motor"), ("motor", "MN")]
    meta = {"semantics": SEMANTICS, "dt": dt, "name": str(name), "dynamic_synapses": int(dynamic),
            "input_units": "rad", "output_units": "rad"}
    if dynamic:
        m = net.syn_kind == 0
        fac = np.zeros((N - lo, E), dtype=bool)
        fac[net.syn_post[m] - lo, net.syn_pre[m]] = net.syn_fac[m]
        psi = np.full(E, -1, dtype=np.int64)
        psi[net.psi_en] = net.psi_src - (E + D)
        factors = dynamic_factors(graph, params, theta_d, theta0=theta0)
        source = "the fitted motion" if theta_d is not None else "no motion (f = 1, g = g_max)"
        nodes["motor"] = nir.Linear(weight=W * factors)
        nodes["motor"].metadata = {EXTENSION: {
            "W": W, "fac": fac.astype(np.int64), "d_fac": params.d_fac, "U_fac": params.U_fac,
            "f_max": params.f_max, "f0": params.f0, "psi": psi, "d_PSI": params.d_PSI, "U_PSI": params.U_PSI,
            "g_max": params.g_max}}
        meta.update({"extensions": EXTENSION, "note": _NOTE.format(what=source)})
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

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> data = nir_bytes(controller_to_nir(genome_graph([0, 0, 0, 0, 0, 1, 1])))
    >>> data[1:4], len(data) > 1000
    (b'HDF', True)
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
    """Write a NIR graph to ``path`` (HDF5, :func:`nir.write`) atomically: a finished file or none.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from snnctl.network import genome_graph
    >>> d = tempfile.TemporaryDirectory()
    >>> p = pathlib.Path(d.name) / "b1.nir"
    >>> write_nir(p, controller_to_nir(genome_graph([0, 0, 0, 0, 0, 1, 1]), name="knee"))
    >>> read_nir(p).metadata["snnctl"]["name"]
    'knee'
    >>> d.cleanup()
    """
    from snnctl._io import atomic_write_bytes

    atomic_write_bytes(path, nir_bytes(graph))


def read_nir(path: Any) -> Any:
    """Read a NIR file (:func:`nir.read`).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from snnctl.network import genome_graph
    >>> d = tempfile.TemporaryDirectory()
    >>> p = pathlib.Path(d.name) / "b1.nir"
    >>> g = controller_to_nir(genome_graph([0, 0, 0, 0, 0, 1, 1]))
    >>> write_nir(p, g)
    >>> sorted(read_nir(p).nodes) == sorted(g.nodes)
    True
    >>> d.cleanup()
    """
    import nir

    return nir.read(str(path), type_check=False)


def _meta(graph: Any) -> dict:
    meta = dict(graph.metadata or {}).get("snnctl")
    if not isinstance(meta, dict) or meta.get("semantics") != SEMANTICS:
        raise ExportError(f"not a graph of the {SEMANTICS} semantics (no metadata['snnctl']['semantics'])")
    return meta


def step_order(graph: Any) -> list[str]:
    """The nodes of ``graph`` in the order one step evaluates them: topological, with every Delay cut.

    Raises :class:`~snnctl.errors.ExportError` if a cycle has no Delay (NIR then has no step to take).

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> order = step_order(controller_to_nir(genome_graph([0, 0, 0, 0, 0, 1, 1])))
    >>> order[0], order[-1]
    ('theta_d', 'theta_prev')
    >>> order.index("err_d") < order.index("drive_eN") < order.index("eN")
    True
    """
    import nir

    nodes = graph.nodes
    delays = {k for k, v in nodes.items() if isinstance(v, nir.Delay)}
    deps: dict = {k: [a for a, b in graph.edges if b == k and a not in delays] for k in nodes}
    order: list = []
    state: dict = {}

    def visit(k: str) -> None:
        if state.get(k) == 2:
            return
        if state.get(k) == 1:
            raise ExportError(f"node {k!r} lies on a cycle with no Delay: the graph has no step")
        state[k] = 1
        for a in deps[k]:
            visit(a)
        state[k] = 2
        order.append(k)

    for k in nodes:
        visit(k)
    return order


def simulate_nir(graph: Any, theta_d: Any, *, theta0: float | None = None, dynamic: bool = False) -> dict:
    """Run a controller's NIR graph with the semantics of the module docstring, in float64.

    A reference of the semantics, written from the NIR nodes alone (it does not use snnctl's simulator).

    Parameters
    ----------
    graph : nir.NIRGraph
        From :func:`controller_to_nir` or :func:`read_nir`.
    theta_d : array_like, shape (n_steps,)
        Desired angle (radians) per step.
    theta0 : float, optional
        Initial joint angle (default ``theta_d[0]``): the state of the Integrator and of the Delay of θ.
    dynamic : bool
        Simulate the :data:`EXTENSION` (facilitation and presynaptic inhibition of the ``motor`` synapses,
        updated from each step's new spikes; see the module docstring) instead of the plain graph's
        approximation of it.

    Returns
    -------
    dict
        ``theta`` (n_steps,) — θ(n) as used in step *n* — and ``spikes``: per neuron node, (n_steps, n) bool.

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> out = simulate_nir(controller_to_nir(genome_graph([0, 0, 0, 0, 0, 5, 5])), np.full(200, 0.1))
    >>> out["theta"].shape, sorted(out["spikes"])
    ((200,), ['MN', 'eN'])
    """
    import nir

    meta = _meta(graph)
    dt = float(meta["dt"])
    theta_d = np.asarray(theta_d, dtype=np.float64).ravel()
    nodes, edges = graph.nodes, [tuple(e) for e in graph.edges]
    motor = nodes.get("motor")
    dyn = dict((motor.metadata or {}).get(EXTENSION, {})) if (dynamic and motor is not None) else {}
    if dynamic and not dyn:
        raise ExportError(f"graph {meta.get('name')!r} has no {EXTENSION} extension to simulate")
    inputs: dict = {k: [a for a, b in edges if b == k] for k in nodes}
    order = step_order(graph)
    neuron = [k for k, v in nodes.items() if isinstance(v, (nir.CubaLIF, nir.LIF))]
    size = {k: len(np.atleast_1d(nodes[k].v_threshold)) for k in neuron}
    th0 = float(theta_d[0] if theta0 is None else theta0)
    state: dict = {}
    for k, v in nodes.items():
        if isinstance(v, (nir.CubaLIF, nir.LIF)):
            state[k] = {"I": np.zeros(size[k]), "v": np.zeros(size[k])}
        elif isinstance(v, nir.I):
            state[k] = np.array([th0])
        elif isinstance(v, nir.Delay):  # the Delay of θ holds θ0; spike Delays hold "no spike"
            src = inputs[k][0]
            state[k] = np.array([th0]) if isinstance(nodes[src], nir.I) else np.zeros(len(np.atleast_1d(v.delay)))
    consts: dict = {}
    for k in neuron:
        node = nodes[k]
        if isinstance(node, nir.CubaLIF):
            q_syn = dt / np.asarray(node.tau_syn, dtype=np.float64)
            q_mem = dt / np.asarray(node.tau_mem, dtype=np.float64)
            consts[k] = (1.0 - q_syn, q_syn * np.asarray(node.w_in, dtype=np.float64), 1.0 - q_mem,
                         q_mem * np.asarray(node.r, dtype=np.float64))
        else:
            q_mem = dt / np.asarray(node.tau, dtype=np.float64)
            consts[k] = (None, None, 1.0 - q_mem, q_mem * np.asarray(node.r, dtype=np.float64))
    weights = {k: np.asarray(v.weight, dtype=np.float64) for k, v in nodes.items()
               if isinstance(v, (nir.Linear, nir.Affine))}
    n_steps = len(theta_d)
    theta = np.empty(n_steps)
    spikes = {k: np.zeros((n_steps, size[k]), dtype=bool) for k in neuron}
    out_node = next(k for k, v in nodes.items() if isinstance(v, nir.Output))
    if dyn:
        W0 = np.asarray(dyn["W"], dtype=np.float64)
        weights["motor"] = W0.copy()
        fac = np.asarray(dyn["fac"]).astype(bool)
        psi = np.asarray(dyn["psi"], dtype=np.int64)
        dfac = np.where(fac, float(dyn["d_fac"]), 1.0)
        Ufac = np.where(fac, float(dyn["U_fac"]), 0.0)
        fmax = np.where(fac, float(dyn["f_max"]), 1.0)
        f = np.where(fac, float(dyn["f0"]), 1.0)
        h = np.zeros(len(psi))
        gated = psi >= 0
        pre_neuron = inputs["motor"][0]  # the eN, behind its Delay
        if isinstance(nodes[pre_neuron], nir.Delay):
            pre_neuron = inputs[pre_neuron][0]

    for n in range(n_steps):
        val: dict = {k: state[k] for k, v in nodes.items() if isinstance(v, nir.Delay)}
        for k in order:
            node = nodes[k]
            if isinstance(node, nir.Delay):
                continue
            if isinstance(node, nir.Input):
                val[k] = np.array([theta_d[n]])
                continue
            xs = [val[a] for a in inputs[k]]
            if isinstance(node, (nir.Linear, nir.Affine)):
                x = xs[0]
                for v in xs[1:]:
                    x = x + v
                Wk = weights[k]
                y = np.zeros(Wk.shape[0])
                for j in range(Wk.shape[1]):
                    y = y + Wk[:, j] * x[j]
                if isinstance(node, nir.Affine):
                    y = y + np.asarray(node.bias, dtype=np.float64)
                val[k] = y
            elif isinstance(node, nir.I):
                x = xs[0]
                for v in xs[1:]:
                    x = x + v
                r = float(np.asarray(node.r, dtype=np.float64).ravel()[0])
                state[k] = state[k] + (dt / r) * x
                val[k] = state[k]
            elif k in consts:
                d_syn, g_syn, d_mem, g_mem = consts[k]
                st = state[k]
                if d_syn is not None:
                    cur = st["I"] * d_syn
                    for v in xs:
                        cur = cur + g_syn * v
                else:
                    cur = xs[0]
                    for v in xs[1:]:
                        cur = cur + v
                vm = st["v"] * d_mem + g_mem * cur
                spk = vm >= np.asarray(node.v_threshold, dtype=np.float64)
                reset = np.zeros(size[k]) if node.v_reset is None else np.asarray(node.v_reset, dtype=np.float64)
                state[k] = {"I": cur, "v": np.where(spk, reset, vm)}
                spikes[k][n] = spk
                val[k] = spk.astype(np.float64)
            elif isinstance(node, nir.Output):
                val[k] = xs[0]
            else:
                raise ExportError(f"node {k!r} ({type(node).__name__}) is not part of the {SEMANTICS} semantics")
        theta[n] = val[out_node][0]
        for k, v in nodes.items():
            if isinstance(v, nir.Delay):
                state[k] = val[inputs[k][0]].copy()
        if dyn:  # Eq. 4 then Eq. 3 from the new spikes; the motor weights of the next step are (W*f)*g
            s_psi = val["PSI"] if "PSI" in val else np.zeros(1)
            h = h * float(dyn["d_PSI"])
            h = h + float(dyn["U_PSI"]) * np.where(gated, s_psi[np.maximum(psi, 0)] if gated.any() else 0.0, 0.0)
            pre = val[pre_neuron].astype(bool)[None, :]
            f = f * dfac
            f = np.where(pre, np.minimum(f + Ufac, fmax), f)
            w = W0 * f
            g = np.maximum(float(dyn["g_max"]) - h, 0.0)
            w[:, gated] = w[:, gated] * g[gated][None, :]
            weights["motor"] = w
    return {"theta": theta, "spikes": spikes}
