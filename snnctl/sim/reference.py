r"""The reference simulator: a batched, fixed-step NumPy implementation of the controller model.

It is the checker of the Brian2 backend (both compute exactly the same
floating-point operations, so spikes agree step for step) and the fast engine of
the search: one call simulates a whole batch of controllers (different words,
pool sizes and inputs), laid out as flat structure-of-arrays with every
controller's neurons contiguous.

The model (Polykretis et al. 2023, §3.4)
----------------------------------------
Time is discrete, :math:`t_n = n\,dt`. For every neuron *i* (eN, dN, PSI, MN),
Eq. 1 with an analog drive :math:`I_i`:

.. math::

    u_i(n) &= u_i(n-1)\,d_u + \mathrm{isyn}_i(n) + I_i(n), \qquad
    \mathrm{isyn}_i(n) = \sum_j w_{ij}(n)\,s_j(n-1) \\
    v_i(n) &= v_i(n-1)\,d_v + u_i(n); \qquad s_i(n) = [v_i(n) \ge v_{th}], \text{ then } v_i \leftarrow 0

(:math:`d_u, d_v, v_{th}` per neuron kind). Drives, with :math:`\sigma = \pm 1` the bus sign:

.. math::

    I_{eN}(n) = (\theta_d(n) - \theta(n))\,(k_{in}\sigma), \qquad
    I_{dN}(n) = (\theta(n) - \theta(n-1))\,(\sigma k_d / dt)

and 0 for PSI and MN. Static weights: motor ``W ~ U(0,1)`` (times ``w_motor``),
speed dN→eN ``-w_speed``, static eN→PSI ``w_static``. Motor synapses (Eq. 2):
:math:`w = (W f) g`, with facilitation (Eq. 3, per synapse, :math:`f \equiv 1`
without ``fac``; :math:`f(0) = f_0`)

.. math:: f(n) = \min(f(n-1)\,d_{fac} + U_{fac}\,s_{pre}(n-1),\; f_{max})

and presynaptic inhibition (Eq. 4, per PSI, :math:`g \equiv 1` without ``psi``):

.. math:: h(n) = h(n-1)\,d_{PSI} + U_{PSI}\,s_{PSI}(n-1), \qquad g(n) = \max(g_{max} - h(n), 0).

*Our reading of Eq. 4.* As printed, :math:`g = g_{max} - [g\,d_{PSI} + U_{PSI} s]`
would make g oscillate around :math:`g_{max}/(1+d_{PSI})` even without PSI
spikes. The text says what g should do: drop by :math:`U_{PSI}` with each PSI
spike and otherwise recover towards :math:`g_{max}` with factor :math:`d_{PSI}`.
The bracket is therefore the *inhibition* :math:`h = g_{max} - g`, which decays
with :math:`d_{PSI}` and grows by :math:`U_{PSI}` per spike; g is clipped at 0
(the divisive effect cannot turn a synapse negative).

The joint (push-pull plant): :math:`\theta(n+1) = \theta(n) + \mathrm{step}\cdot
(\sum_{MN\in +} s(n) - \sum_{MN\in -} s(n))`, :math:`\theta(0) = \theta_{-1} = \theta_0`
(the first desired angle unless given).

Order of operations within step *n*
-----------------------------------
1. **Neurons** (all at once): drives from :math:`\theta(n)`, :math:`\theta(n-1)`,
   :math:`\theta_d(n)`; ``u = u*d_u``; ``u = u + isyn``; ``u = u + I``;
   ``v = v*d_v``; ``v = v + u``; spikes ``s(n) = v >= v_th``; ``v = 0`` where spiking.
2. **Synapses**, from ``s(n)``: ``h = h*d_PSI``, then ``h = h + U_PSI*s_PSI``;
   ``f = f*d_fac``, then ``f = min(f + U_fac, f_max)`` where the eN spiked;
   ``g = max(g_max - h, 0)``; the weights ``(W*f)*g`` of spiking synapses are
   summed into ``isyn(n+1)`` of each neuron in increasing order of the presynaptic
   neuron (0 + c_first + c_second ...).
3. **Joint**: ``count = Σ sign*s`` over MNs (exact integers); ``θ_prev = θ``;
   ``θ = θ + step*count``.

So a transmission at step *n+1* uses the spikes of step *n* and f, g already
updated by those spikes (Eq. 1–3 index them so), and θ moves one step after the
MN spikes. Every expression above is one IEEE operation in this order in both
backends, which is why they agree bit for bit.

Examples
--------
>>> import numpy as np
>>> from snnctl.sim._fixtures import graph_from_genome
>>> from snnctl.sim.params import DEFAULT_PARAMS
>>> net = compile_batch([graph_from_genome([0, 0, 0, 0, 0, 5, 5])], DEFAULT_PARAMS)
>>> out = simulate(net, np.full((1, 300), 0.5), theta0=0.0)
>>> bool(0.3 < out["theta"][0, -1] < 0.6)
True
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from snnctl.errors import GraphError
from snnctl.sim.params import DEFAULT_PARAMS, NEURON_KINDS

__all__ = ["Batch", "State", "compile_batch", "init_state", "step", "simulate", "RECORDABLE"]

#: State variables that ``simulate(record=...)`` can record (per neuron, after the step).
RECORDABLE = ("u", "v", "isyn")

_KIND_CODE = {k: i for i, k in enumerate(NEURON_KINDS)}


class Batch(NamedTuple):
    """A compiled batch of controllers (flat structure of arrays).

    Neurons of controller *b* occupy ``offsets[b]:offsets[b+1]``, ordered by kind
    (eN, dN, PSI, MN), bus (+, -) and index. Synapses are the neuron-to-neuron
    edges (motor, speed, static), sorted by (post, pre).
    """

    n_ctrl: int
    node_ids: tuple          # per controller, tuple of neuron node ids (local order)
    offsets: np.ndarray      # (B+1,)
    ctrl: np.ndarray         # (N,) controller of each neuron
    kind: np.ndarray         # (N,) index into NEURON_KINDS
    du: np.ndarray
    dv: np.ndarray
    vth: np.ndarray
    a_in: np.ndarray         # (N,) k_in*sign for eN, else 0
    a_d: np.ndarray          # (N,) sign*k_d/dt for dN, else 0
    en_idx: np.ndarray       # eN neurons and their controllers
    en_ctrl: np.ndarray
    dn_idx: np.ndarray
    dn_ctrl: np.ndarray
    syn_pre: np.ndarray      # (S,)
    syn_post: np.ndarray
    syn_W: np.ndarray        # static weight (W*w_motor, -w_speed, w_static)
    syn_kind: np.ndarray     # 0 motor, 1 speed, 2 static
    syn_fac: np.ndarray      # (S,) bool
    syn_h: np.ndarray        # (S,) index into h, or -1 (no psi)
    slots: tuple             # ((syn indices, post neurons), ...) one per in-degree rank
    fac_syn: np.ndarray      # synapses with facilitation, and their eN
    fac_pre: np.ndarray
    psi_en: np.ndarray       # (H,) eN with a PSI, and the PSI neuron
    psi_src: np.ndarray
    gsyn: np.ndarray         # motor synapses with psi, and their h index
    gsyn_h: np.ndarray
    mn_idx: np.ndarray
    mn_ctrl: np.ndarray
    mn_sign: np.ndarray      # +1.0 / -1.0
    d_fac: float
    U_fac: float
    f_max: float
    f0: float
    d_PSI: float
    U_PSI: float
    g_max: float
    joint_step: float
    dt: float


class State(NamedTuple):
    """Simulation state between steps (see the module docstring for the meaning)."""

    u: np.ndarray            # (N,)
    v: np.ndarray            # (N,)
    s: np.ndarray            # (N,) bool, spikes of the last step
    isyn: np.ndarray         # (N,) synaptic input for the next step
    f: np.ndarray            # (F,) facilitation of fac synapses
    h: np.ndarray            # (H,) inhibition of each PSI'd eN
    theta: np.ndarray        # (B,)
    theta_prev: np.ndarray   # (B,)


def _bus_key(data):
    return (0 if data.get("bus") == "+" else 1, int(data.get("index", 0)))


def _sign(x, what):
    if x not in (1, -1, 1.0, -1.0):
        raise GraphError(f"{what}: sign {x!r} is not +1 or -1")
    return float(x)


def compile_batch(graphs, params=DEFAULT_PARAMS):
    """Compile a list of schema-1 graphs into a :class:`Batch`.

    Raises :class:`~snnctl.errors.GraphError` for a graph the schema does not allow.
    """
    p = params
    cols = {k: [] for k in ("ctrl", "kind", "du", "dv", "vth", "a_in", "a_d")}
    syn = []  # (post, pre, W, kind, fac, psi_node_global_idx)
    node_ids, offsets = [], [0]
    mn = []
    off = 0
    for b, g in enumerate(graphs):
        if not hasattr(g, "nodes") or g.graph.get("schema") != 1:
            raise GraphError(f"graph {b}: not a schema-1 network graph (graph attribute schema="
                             f"{getattr(g, 'graph', {}).get('schema')!r}); build it with snnctl.network.word_to_graph")
        neurons = [(n, d) for n, d in g.nodes(data=True) if d.get("kind") in _KIND_CODE]
        neurons.sort(key=lambda nd: (_KIND_CODE[nd[1]["kind"]],) + _bus_key(nd[1]) + (str(nd[0]),))
        local = {n: off + i for i, (n, _) in enumerate(neurons)}
        node_ids.append(tuple(n for n, _ in neurons))
        for n, d in neurons:
            kind = d["kind"]
            du, dv, vth = p.neuron(kind)
            a_in = a_d = 0.0
            if kind == "eN":
                ins = [e for e in g.in_edges(n, data=True) if e[2].get("kind") == "input"]
                if len(ins) != 1:
                    raise GraphError(f"graph {b}: eN {n!r} has {len(ins)} input edges, expected 1")
                a_in = p.k_in * _sign(ins[0][2].get("sign"), f"graph {b}: input edge of {n!r}")
            elif kind == "dN":
                ins = [e for e in g.in_edges(n, data=True) if e[2].get("kind") == "derivative"]
                if len(ins) != 1:
                    raise GraphError(f"graph {b}: dN {n!r} has {len(ins)} derivative edges, expected 1")
                a_d = _sign(ins[0][2].get("sign"), f"graph {b}: derivative edge of {n!r}") * p.k_d / p.dt
            elif kind == "MN":
                acts = [e for e in g.out_edges(n, data=True) if e[2].get("kind") == "actuation"]
                if len(acts) != 1:
                    raise GraphError(f"graph {b}: MN {n!r} has {len(acts)} actuation edges, expected 1")
                mn.append((local[n], b, _sign(acts[0][2].get("sign"), f"graph {b}: actuation of {n!r}")))
            for key, val in zip(cols, (b, _KIND_CODE[kind], du, dv, vth, a_in, a_d)):
                cols[key].append(val)
        for u, v, d in g.edges(data=True):
            k = d.get("kind")
            if k == "motor":
                w = float(d.get("W", d.get("weight"))) * p.w_motor
                psi = d.get("psi")
                syn.append((local[v], local[u], w, 0, bool(d.get("fac")), local[psi] if psi is not None else -1))
            elif k == "speed":
                syn.append((local[v], local[u], float(d.get("weight", -1)) * p.w_speed, 1, False, -1))
            elif k == "static":
                syn.append((local[v], local[u], float(d.get("weight", 1)) * p.w_static, 2, False, -1))
            elif k not in ("input", "feedback", "derivative", "presynaptic", "actuation"):
                raise GraphError(f"graph {b}: edge {u!r} -> {v!r} has unknown kind {k!r}")
        off += len(neurons)
        offsets.append(off)
    arr = {k: np.asarray(v, dtype=np.int64 if k in ("ctrl", "kind") else np.float64) for k, v in cols.items()}
    syn.sort(key=lambda r: (r[0], r[1]))
    syn_post = np.array([r[0] for r in syn], dtype=np.int64)
    syn_pre = np.array([r[1] for r in syn], dtype=np.int64)
    syn_W = np.array([r[2] for r in syn], dtype=np.float64)
    syn_kind = np.array([r[3] for r in syn], dtype=np.int64)
    syn_fac = np.array([r[4] for r in syn], dtype=bool)
    psi_node = np.array([r[5] for r in syn], dtype=np.int64)
    # rank of each synapse among those of its post neuron -> slots
    rank = np.zeros(len(syn), dtype=np.int64)
    for i in range(1, len(syn)):
        if syn_post[i] == syn_post[i - 1]:
            rank[i] = rank[i - 1] + 1
    slots = tuple((np.flatnonzero(rank == k), syn_post[rank == k]) for k in range(int(rank.max()) + 1 if len(syn) else 0))
    # presynaptic inhibition: one h per eN that has a PSI
    psi_pairs = sorted({(int(syn_pre[i]), int(psi_node[i])) for i in range(len(syn)) if psi_node[i] >= 0})
    psi_en = np.array([a for a, _ in psi_pairs], dtype=np.int64)
    psi_src = np.array([c for _, c in psi_pairs], dtype=np.int64)
    h_of_en = {a: j for j, (a, _) in enumerate(psi_pairs)}
    syn_h = np.array([h_of_en[int(syn_pre[i])] if psi_node[i] >= 0 else -1 for i in range(len(syn))],
                     dtype=np.int64)
    fac_syn = np.flatnonzero(syn_fac)
    gsyn = np.flatnonzero(syn_h >= 0)
    mn_arr = np.array(mn, dtype=np.float64).reshape(-1, 3)
    kind = arr["kind"]
    return Batch(
        n_ctrl=len(graphs), node_ids=tuple(node_ids), offsets=np.array(offsets, dtype=np.int64),
        ctrl=arr["ctrl"], kind=kind, du=arr["du"], dv=arr["dv"], vth=arr["vth"], a_in=arr["a_in"], a_d=arr["a_d"],
        en_idx=np.flatnonzero(kind == _KIND_CODE["eN"]), en_ctrl=arr["ctrl"][kind == _KIND_CODE["eN"]],
        dn_idx=np.flatnonzero(kind == _KIND_CODE["dN"]), dn_ctrl=arr["ctrl"][kind == _KIND_CODE["dN"]],
        syn_pre=syn_pre, syn_post=syn_post, syn_W=syn_W, syn_kind=syn_kind, syn_fac=syn_fac, syn_h=syn_h,
        slots=slots, fac_syn=fac_syn, fac_pre=syn_pre[fac_syn], psi_en=psi_en, psi_src=psi_src,
        gsyn=gsyn, gsyn_h=syn_h[gsyn],
        mn_idx=mn_arr[:, 0].astype(np.int64), mn_ctrl=mn_arr[:, 1].astype(np.int64), mn_sign=mn_arr[:, 2].copy(),
        d_fac=p.d_fac, U_fac=p.U_fac, f_max=p.f_max, f0=p.f0, d_PSI=p.d_PSI, U_PSI=p.U_PSI, g_max=p.g_max,
        joint_step=p.step, dt=p.dt,
    )


def init_state(net, theta0):
    """The state before step 0: everything at rest, f = f0, θ = θ_prev = ``theta0`` (shape (B,))."""
    n = len(net.ctrl)
    theta0 = np.array(np.broadcast_to(np.asarray(theta0, dtype=np.float64), (net.n_ctrl,)))
    return State(u=np.zeros(n), v=np.zeros(n), s=np.zeros(n, dtype=bool), isyn=np.zeros(n),
                 f=np.full(len(net.fac_syn), net.f0), h=np.zeros(len(net.psi_en)),
                 theta=theta0, theta_prev=theta0.copy())


def step(state, theta_d, net):
    """Advance ``state`` by one time step; ``theta_d`` is the desired angle of each controller, shape (B,).

    Pure: returns a new :class:`State` (the order of operations is in the module docstring).
    """
    theta = state.theta
    # 1. neurons
    I = np.zeros_like(state.u)
    I[net.en_idx] = (theta_d[net.en_ctrl] - theta[net.en_ctrl]) * net.a_in[net.en_idx]
    I[net.dn_idx] = (theta[net.dn_ctrl] - state.theta_prev[net.dn_ctrl]) * net.a_d[net.dn_idx]
    u = state.u * net.du
    u += state.isyn
    u += I
    v = state.v * net.dv
    v += u
    s = v >= net.vth
    v[s] = 0.0
    # 2. synapses
    h = state.h * net.d_PSI
    h += net.U_PSI * s[net.psi_src]
    f = state.f * net.d_fac
    spk = s[net.fac_pre]
    f[spk] = np.minimum(f[spk] + net.U_fac, net.f_max)
    w = net.syn_W.copy()
    w[net.fac_syn] *= f
    w[net.gsyn] *= np.maximum(net.g_max - h[net.gsyn_h], 0.0)
    c = w * s[net.syn_pre]
    isyn = np.zeros_like(u)
    for k, (si, post) in enumerate(net.slots):
        if k == 0:
            isyn[post] = c[si]
        else:
            isyn[post] += c[si]
    # 3. joint
    count = np.bincount(net.mn_ctrl, weights=net.mn_sign * s[net.mn_idx], minlength=net.n_ctrl)
    return State(u=u, v=v, s=s, isyn=isyn, f=f, h=h, theta=theta + net.joint_step * count, theta_prev=theta)


def simulate(net, theta_d, *, theta0=None, record=(), spikes=True):
    """Run ``net`` over the desired angles ``theta_d`` (shape (B, n_steps), radians).

    Returns a dict with ``theta`` (B, n_steps) — θ(n) as used in step n —,
    ``spikes`` (n_steps, N) bool (or ``None`` when ``spikes=False``) and one
    (n_steps, N) array per recorded variable (after the step).
    """
    theta_d = np.asarray(theta_d, dtype=np.float64)
    B, n_steps = theta_d.shape
    td = np.ascontiguousarray(theta_d.T)
    state = init_state(net, theta_d[:, 0] if theta0 is None else theta0)
    theta = np.empty((n_steps, B))
    spk = np.empty((n_steps, len(net.ctrl)), dtype=bool) if spikes else None
    rec = {name: np.empty((n_steps, len(net.ctrl))) for name in record}
    # The loop below is `step` written with in-place buffers: the same operations in the same order.
    u, v, isyn = state.u, state.v, state.isyn
    f, h, th, thp = state.f, state.h, state.theta, state.theta_prev
    du, dv, vth = net.du, net.dv, net.vth
    en_idx, en_ctrl, a_en = net.en_idx, net.en_ctrl, net.a_in[net.en_idx]
    dn_idx, dn_ctrl, a_dn = net.dn_idx, net.dn_ctrl, net.a_d[net.dn_idx]
    psi_src, fac_pre, fac_syn, gsyn, gsyn_h = net.psi_src, net.fac_pre, net.fac_syn, net.gsyn, net.gsyn_h
    syn_pre, syn_W, slots = net.syn_pre, net.syn_W, net.slots
    mn_idx, mn_ctrl, mn_sign, B_ = net.mn_idx, net.mn_ctrl, net.mn_sign, net.n_ctrl
    d_PSI, U_PSI, d_fac, U_fac, f_max, g_max = net.d_PSI, net.U_PSI, net.d_fac, net.U_fac, net.f_max, net.g_max
    jstep = net.joint_step
    has_dn, has_h, has_f = len(dn_idx) > 0, len(h) > 0, len(f) > 0
    one_slot = len(slots) == 1
    w = np.empty_like(syn_W)
    s = np.empty(len(u), dtype=bool)
    mn_theta = np.zeros(len(mn_idx))
    for n in range(n_steps):
        theta[n] = th
        tdn = td[n]
        # 1. neurons
        np.multiply(u, du, out=u)
        u += isyn
        u[en_idx] += (tdn[en_ctrl] - th[en_ctrl]) * a_en
        if has_dn:
            u[dn_idx] += (th[dn_ctrl] - thp[dn_ctrl]) * a_dn
        np.multiply(v, dv, out=v)
        v += u
        np.greater_equal(v, vth, out=s)
        v[s] = 0.0
        if spk is not None:
            spk[n] = s
        # 2. synapses
        if has_h:
            h *= d_PSI
            h += U_PSI * s[psi_src]
        w[:] = syn_W
        if has_f:
            f *= d_fac
            sp = s[fac_pre]
            f[sp] = np.minimum(f[sp] + U_fac, f_max)
            w[fac_syn] *= f
        if has_h:
            w[gsyn] *= np.maximum(g_max - h[gsyn_h], 0.0)
        w *= s[syn_pre]
        if one_slot:
            si, post = slots[0]
            isyn.fill(0.0)
            isyn[post] = w[si]
        else:
            isyn.fill(0.0)
            for k, (si, post) in enumerate(slots):
                if k == 0:
                    isyn[post] = w[si]
                else:
                    isyn[post] += w[si]
        # 3. joint
        np.multiply(mn_sign, s[mn_idx], out=mn_theta)
        count = np.bincount(mn_ctrl, weights=mn_theta, minlength=B_)
        thp = th
        th = th + jstep * count
        if rec:
            if "u" in rec:
                rec["u"][n] = u
            if "v" in rec:
                rec["v"][n] = v
            if "isyn" in rec:
                rec["isyn"][n] = isyn
    out = {"theta": np.ascontiguousarray(theta.T), "spikes": spk}
    out.update(rec)
    return out
