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
>>> net = compile_batch([graph_from_genome([0, 0, 0, 0, 0, 20, 20])], DEFAULT_PARAMS)
>>> out = simulate(net, np.full((1, 400), 0.5), theta0=0.0)
>>> bool(0.45 < out["theta"][0, -1] < 0.55)
True
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np

from snnctl.errors import GraphError, ParameterError
from snnctl.sim.params import DEFAULT_PARAMS, NEURON_KINDS

__all__ = ["Batch", "State", "compile_batch", "init_state", "step", "simulate", "RECORDABLE", "ENGINES"]

#: State variables that ``simulate(record=...)`` can record (per neuron, after the step).
RECORDABLE = ("u", "v", "isyn")

_KIND_CODE = {k: i for i, k in enumerate(NEURON_KINDS)}


class Batch(NamedTuple):
    """A compiled batch of controllers (flat structure of arrays).

    Neurons are laid out kind-major over the whole batch: every eN (controller
    by controller), then every dN, PSI and MN; within a controller by bus (+, -)
    and index. ``local[b]`` gives the positions of controller *b*'s neurons in
    the order of ``node_ids[b]``. Synapses are the neuron-to-neuron edges
    (motor, speed, static), sorted by (post, pre); ``slots[k]`` maps every
    neuron to its k-th incoming synapse (or to ``S``, a zero pad).
    """

    n_ctrl: int
    node_ids: tuple          # per controller, tuple of neuron node ids
    local: tuple             # per controller, int array of global neuron positions
    ctrl: np.ndarray         # (N,) controller of each neuron
    kind: np.ndarray         # (N,) index into NEURON_KINDS
    du: np.ndarray
    dv: np.ndarray
    vth: np.ndarray
    a_in: np.ndarray         # (N,) k_in*sign for eN, else 0
    a_d: np.ndarray          # (N,) sign*k_d/dt for dN, else 0
    n_en: int                # eN occupy [0, n_en), dN [n_en, n_en + n_dn), MN [mn_lo, N)
    n_dn: int
    mn_lo: int
    en_ctrl: np.ndarray
    dn_ctrl: np.ndarray
    mn_starts: np.ndarray    # start of each controller's MN block, relative to mn_lo
    mn_sign: np.ndarray      # (n_MN,) +1.0 / -1.0
    syn_pre: np.ndarray      # (S,)
    syn_post: np.ndarray
    syn_W: np.ndarray        # static weight (W*w_motor, -w_speed, w_static)
    syn_kind: np.ndarray     # 0 motor, 1 speed, 2 static
    syn_fac: np.ndarray      # (S,) bool
    syn_h: np.ndarray        # (S,) index into h, or -1 (no psi)
    slots: tuple             # per in-degree rank k, (N,) synapse index or S
    dfac: np.ndarray         # (S,) d_fac on fac synapses, else 1
    Ufac: np.ndarray         # (S,) U_fac on fac synapses, else 0
    fmax: np.ndarray         # (S,) f_max on fac synapses, else 1
    f_init: np.ndarray       # (S,) f0 on fac synapses, else 1
    psi_en: np.ndarray       # (H,) eN with a PSI, and the PSI neuron
    psi_src: np.ndarray
    gsyn: np.ndarray         # motor synapses with psi, and their h index
    gsyn_h: np.ndarray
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
    f: np.ndarray            # (S,) facilitation (1 on synapses without fac)
    h: np.ndarray            # (H,) inhibition of each PSI'd eN
    theta: np.ndarray        # (B,)
    theta_prev: np.ndarray   # (B,)


def _sign(x, what):
    if x not in (1, -1, 1.0, -1.0):
        raise GraphError(f"{what}: sign {x!r} is not +1 or -1")
    return float(x)


def _graph_rows(g, p):
    """Neurons ``(kind, bus, index, id, a_in, a_d, act_sign)`` and synapses ``(post, pre, W, kind, fac, psi)``
    of graph ``g`` (node ids, not yet positions)."""
    if not hasattr(g, "nodes") or g.graph.get("schema") != 1:
        raise GraphError(f"not a schema-1 network graph (graph attribute schema="
                         f"{getattr(g, 'graph', {}).get('schema')!r}); build it with snnctl.network.word_to_graph")
    neurons = []
    for n, d in g.nodes(data=True):
        kind = d.get("kind")
        if kind not in _KIND_CODE:
            continue
        a_in = a_d = act = 0.0
        if kind == "eN":
            ins = [e for e in g.in_edges(n, data=True) if e[2].get("kind") == "input"]
            if len(ins) != 1:
                raise GraphError(f"eN {n!r} has {len(ins)} input edges, expected 1")
            a_in = p.k_in * _sign(ins[0][2].get("sign"), f"input edge of {n!r}")
        elif kind == "dN":
            ins = [e for e in g.in_edges(n, data=True) if e[2].get("kind") == "derivative"]
            if len(ins) != 1:
                raise GraphError(f"dN {n!r} has {len(ins)} derivative edges, expected 1")
            a_d = _sign(ins[0][2].get("sign"), f"derivative edge of {n!r}") * p.k_d / p.dt
        elif kind == "MN":
            acts = [e for e in g.out_edges(n, data=True) if e[2].get("kind") == "actuation"]
            if len(acts) != 1:
                raise GraphError(f"MN {n!r} has {len(acts)} actuation edges, expected 1")
            act = _sign(acts[0][2].get("sign"), f"actuation of {n!r}")
        bus = d.get("bus")
        if bus not in ("+", "-"):
            raise GraphError(f"neuron {n!r} has bus {bus!r}: allowed '+' or '-'")
        neurons.append((_KIND_CODE[kind], 0 if bus == "+" else 1, int(d.get("index", 0)), str(n), a_in, a_d, act))
    syn = []
    for u, v, d in g.edges(data=True):
        k = d.get("kind")
        if k == "motor":
            psi = d.get("psi")
            syn.append((v, u, float(d.get("W", d.get("weight"))) * p.w_motor, 0, bool(d.get("fac")), psi))
        elif k == "speed":
            syn.append((v, u, float(d.get("weight", -1)) * p.w_speed, 1, False, None))
        elif k == "static":
            syn.append((v, u, float(d.get("weight", 1)) * p.w_static, 2, False, None))
        elif k not in ("input", "feedback", "derivative", "presynaptic", "actuation"):
            raise GraphError(f"edge {u!r} -> {v!r} has unknown kind {k!r}")
    return tuple(neurons), tuple(syn)


class _Template(NamedTuple):
    """One graph's neurons (sorted by kind, bus, index, id) and synapses, with local indices."""

    kind: np.ndarray
    a_in: np.ndarray
    a_d: np.ndarray
    act: np.ndarray
    ids: tuple
    post: np.ndarray
    pre: np.ndarray
    W: np.ndarray
    skind: np.ndarray
    fac: np.ndarray
    psi: np.ndarray


@functools.lru_cache(maxsize=8192)
def _template_cached(g, p):
    neurons, syn = _graph_rows(g, p)
    order = sorted(range(len(neurons)), key=lambda i: neurons[i][:4])
    rows = [neurons[i] for i in order]
    where = {r[3]: j for j, r in enumerate(rows)}
    return _Template(
        kind=np.array([r[0] for r in rows], dtype=np.int64), a_in=np.array([r[4] for r in rows], dtype=np.float64),
        a_d=np.array([r[5] for r in rows], dtype=np.float64), act=np.array([r[6] for r in rows], dtype=np.float64),
        ids=tuple(r[3] for r in rows),
        post=np.array([where[str(x[0])] for x in syn], dtype=np.int64),
        pre=np.array([where[str(x[1])] for x in syn], dtype=np.int64),
        W=np.array([x[2] for x in syn], dtype=np.float64), skind=np.array([x[3] for x in syn], dtype=np.int64),
        fac=np.array([x[4] for x in syn], dtype=bool),
        psi=np.array([where[str(x[5])] if x[5] is not None else -1 for x in syn], dtype=np.int64))


def _template(b, g, p):
    """:func:`_template_cached` (cached by graph identity), with the graph's batch index in any error."""
    try:
        return _template_cached(g, p)
    except GraphError as exc:
        raise GraphError(f"graph {b}: {exc}") from None
    except TypeError:  # an unhashable stand-in for a graph
        return _template_cached.__wrapped__(g, p)


def compile_batch(graphs, params=DEFAULT_PARAMS):
    """Compile a list of schema-1 graphs into a :class:`Batch`.

    Each graph's part is compiled once and cached by graph identity (the search compiles the same genome
    graphs generation after generation); the batch is then assembled with array operations.

    Raises :class:`~snnctl.errors.GraphError` for a graph the schema does not allow.
    """
    p = params
    tpl = [_template(b, g, p) for b, g in enumerate(graphs)]
    B, K = len(tpl), len(NEURON_KINDS)
    sizes = np.array([len(t.kind) for t in tpl], dtype=np.int64)
    kind_l = np.concatenate([t.kind for t in tpl]) if B else np.zeros(0, np.int64)
    b_l = np.repeat(np.arange(B), sizes)
    counts = np.zeros((B, K), dtype=np.int64)
    np.add.at(counts, (b_l, kind_l), 1)
    kind_start = np.concatenate([[0], np.cumsum(counts.sum(axis=0))[:-1]])
    off = np.cumsum(counts, axis=0) - counts
    first = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    # rank of each local neuron within its kind in its graph (local order is kind-major)
    local_idx = np.arange(len(kind_l)) - np.repeat(first, sizes)
    kind_lo = (np.cumsum(counts, axis=1) - counts)[b_l, kind_l]
    glob = kind_start[kind_l] + off[b_l, kind_l] + (local_idx - kind_lo)
    N = len(kind_l)
    kind = np.empty(N, dtype=np.int64)
    kind[glob] = kind_l
    ctrl = np.empty(N, dtype=np.int64)
    ctrl[glob] = b_l
    a_in, a_d, act = np.empty(N), np.empty(N), np.empty(N)
    if B:
        a_in[glob] = np.concatenate([t.a_in for t in tpl])
        a_d[glob] = np.concatenate([t.a_d for t in tpl])
        act[glob] = np.concatenate([t.act for t in tpl])
    table = np.array([p.neuron(k) for k in NEURON_KINDS], dtype=np.float64)
    du, dv, vth = table[kind, 0], table[kind, 1], table[kind, 2]
    local = tuple(glob[first[b]:first[b] + sizes[b]] for b in range(B))
    node_ids = tuple(t.ids for t in tpl)
    gpos = lambda b, x: np.where(x >= 0, local[b][np.maximum(x, 0)], -1)
    if B:
        syn_post = np.concatenate([local[b][t.post] for b, t in enumerate(tpl)])
        syn_pre = np.concatenate([local[b][t.pre] for b, t in enumerate(tpl)])
        psi_node = np.concatenate([gpos(b, t.psi) for b, t in enumerate(tpl)]).astype(np.int64)
        syn_W = np.concatenate([t.W for t in tpl])
        syn_kind = np.concatenate([t.skind for t in tpl])
        syn_fac = np.concatenate([t.fac for t in tpl])
    else:
        syn_post = syn_pre = psi_node = syn_kind = np.zeros(0, np.int64)
        syn_W, syn_fac = np.zeros(0), np.zeros(0, bool)
    order = np.lexsort((syn_pre, syn_post))
    syn_post, syn_pre, psi_node = syn_post[order], syn_pre[order], psi_node[order]
    syn_W, syn_kind, syn_fac = syn_W[order], syn_kind[order], syn_fac[order]
    S = len(syn_W)
    rank = np.zeros(S, dtype=np.int64)
    if S:
        new = np.r_[True, syn_post[1:] != syn_post[:-1]]
        start = np.maximum.accumulate(np.where(new, np.arange(S), 0))
        rank = np.arange(S) - start
    slots = []
    for k in range(int(rank.max()) + 1 if S else 0):
        m = np.full(N, S, dtype=np.int64)
        sel = np.flatnonzero(rank == k)
        m[syn_post[sel]] = sel
        slots.append(m)
    has_psi = psi_node >= 0
    pairs = np.unique(np.stack([syn_pre[has_psi], psi_node[has_psi]], axis=1), axis=0).reshape(-1, 2)
    syn_h = np.where(has_psi, np.searchsorted(pairs[:, 0], syn_pre), -1).astype(np.int64)
    gsyn = np.flatnonzero(syn_h >= 0)
    n_en = int(np.sum(kind == _KIND_CODE["eN"]))
    n_dn = int(np.sum(kind == _KIND_CODE["dN"]))
    mn_lo = int(np.searchsorted(kind, _KIND_CODE["MN"]))
    mn_ctrl = ctrl[mn_lo:]
    if np.any(np.bincount(mn_ctrl, minlength=len(graphs)) == 0):
        b = int(np.flatnonzero(np.bincount(mn_ctrl, minlength=len(graphs)) == 0)[0])
        raise GraphError(f"graph {b}: has no motor neuron (MN): every bus needs an MN pool")
    return Batch(
        n_ctrl=len(graphs), node_ids=tuple(node_ids), local=tuple(local), ctrl=ctrl, kind=kind,
        du=du, dv=dv, vth=vth, a_in=a_in, a_d=a_d, n_en=n_en, n_dn=n_dn, mn_lo=mn_lo,
        en_ctrl=ctrl[:n_en].copy(), dn_ctrl=ctrl[n_en:n_en + n_dn].copy(),
        mn_starts=np.searchsorted(mn_ctrl, np.arange(len(graphs))), mn_sign=act[mn_lo:].copy(),
        syn_pre=syn_pre, syn_post=syn_post, syn_W=syn_W, syn_kind=syn_kind, syn_fac=syn_fac, syn_h=syn_h,
        slots=tuple(slots),
        dfac=np.where(syn_fac, p.d_fac, 1.0), Ufac=np.where(syn_fac, p.U_fac, 0.0),
        fmax=np.where(syn_fac, p.f_max, 1.0), f_init=np.where(syn_fac, p.f0, 1.0),
        psi_en=np.ascontiguousarray(pairs[:, 0]), psi_src=np.ascontiguousarray(pairs[:, 1]),
        gsyn=gsyn, gsyn_h=syn_h[gsyn],
        d_PSI=p.d_PSI, U_PSI=p.U_PSI, g_max=p.g_max, joint_step=p.step, dt=p.dt,
    )


def init_state(net, theta0):
    """The state before step 0: everything at rest, f = f0, θ = θ_prev = ``theta0`` (shape (B,))."""
    n = len(net.ctrl)
    theta0 = np.array(np.broadcast_to(np.asarray(theta0, dtype=np.float64), (net.n_ctrl,)))
    return State(u=np.zeros(n), v=np.zeros(n), s=np.zeros(n, dtype=bool), isyn=np.zeros(n),
                 f=net.f_init.copy(), h=np.zeros(len(net.psi_en)), theta=theta0, theta_prev=theta0.copy())


def step(state, theta_d, net):
    """Advance ``state`` by one time step; ``theta_d`` is the desired angle of each controller, shape (B,).

    Pure: returns a new :class:`State`. The operations and their order are those of
    the module docstring; :func:`simulate` runs the same operations with in-place buffers.
    """
    theta, E, D = state.theta, net.n_en, net.n_dn
    # 1. neurons
    I = np.zeros_like(state.u)
    I[:E] = (theta_d[net.en_ctrl] - theta[net.en_ctrl]) * net.a_in[:E]
    I[E:E + D] = (theta[net.dn_ctrl] - state.theta_prev[net.dn_ctrl]) * net.a_d[E:E + D]
    u = state.u * net.du
    u = u + state.isyn
    u = u + I
    v = state.v * net.dv
    v = v + u
    s = v >= net.vth
    v = np.where(s, 0.0, v)
    # 2. synapses
    h = state.h * net.d_PSI
    h = h + net.U_PSI * s[net.psi_src]
    spk = s[net.syn_pre]
    f = state.f * net.dfac
    f = np.where(spk, np.minimum(f + net.Ufac, net.fmax), f)
    w = net.syn_W * f
    w[net.gsyn] *= np.maximum(net.g_max - h[net.gsyn_h], 0.0)
    w = np.append(w * spk, 0.0)
    isyn = np.zeros_like(u)
    for k, m in enumerate(net.slots):
        isyn = w[m] if k == 0 else isyn + w[m]
    # 3. joint
    count = np.add.reduceat(net.mn_sign * s[net.mn_lo:], net.mn_starts)
    return State(u=u, v=v, s=s, isyn=isyn, f=f, h=h, theta=theta + net.joint_step * count, theta_prev=theta)


ENGINES = ("auto", "numpy", "numba")


def simulate(net, theta_d, *, theta0=None, record=(), spikes=True, engine="auto"):
    """Run ``net`` over the desired angles ``theta_d`` (shape (B, n_steps), radians).

    Returns a dict with ``theta`` (B, n_steps) — θ(n) as used in step n —,
    ``spikes`` (n_steps, N) bool (or ``None`` when ``spikes=False``) and one
    (n_steps, N) array per recorded variable (after the step).

    ``engine``: ``"numpy"`` runs the loop below (array operations, the specification); ``"numba"`` runs
    :mod:`snnctl.sim.kernel`, the same operations compiled (bit-identical, several times faster);
    ``"auto"`` (default) uses numba when it is installed and no state is recorded.
    """
    if engine not in ENGINES:
        raise ParameterError(f"engine {engine!r} is unknown: allowed {', '.join(ENGINES)}")
    if engine != "numpy" and not record:
        from snnctl.sim import kernel

        if kernel.available():
            return kernel.simulate_compiled(net, theta_d, theta0=theta0, spikes=spikes)
        if engine == "numba":
            raise ParameterError("engine 'numba' needs the numba package (pip install numba)")
    elif engine == "numba":
        raise ParameterError("engine 'numba' records no state: use engine='numpy' with record=")
    theta_d = np.asarray(theta_d, dtype=np.float64)
    B, n_steps = theta_d.shape
    td = np.ascontiguousarray(theta_d.T)
    state = init_state(net, theta_d[:, 0] if theta0 is None else theta0)
    N, S = len(net.ctrl), len(net.syn_W)
    theta = np.empty((n_steps, B))
    spk = np.empty((n_steps, N), dtype=bool) if spikes else None
    rec = {name: np.empty((n_steps, N)) for name in record}
    # `step`, written with in-place buffers: the same operations in the same order.
    u, v, f, h, th, thp = state.u, state.v, state.f, state.h, state.theta, state.theta_prev
    isyn = state.isyn
    du, dv, vth, E, D, mn_lo = net.du, net.dv, net.vth, net.n_en, net.n_dn, net.mn_lo
    en_ctrl, a_en, dn_ctrl, a_dn = net.en_ctrl, net.a_in[:E].copy(), net.dn_ctrl, net.a_d[E:E + D].copy()
    u_en, u_dn = u[:E], u[E:E + D]
    psi_src, gsyn, gsyn_h = net.psi_src, net.gsyn, net.gsyn_h
    syn_pre, syn_W, slots = net.syn_pre, net.syn_W, net.slots
    dfac, Ufac, fmax = net.dfac, net.Ufac, net.fmax
    mn_starts, mn_sign = net.mn_starts, net.mn_sign
    d_PSI, U_PSI, g_max, jstep = net.d_PSI, net.U_PSI, net.g_max, net.joint_step
    has_h, has_f = len(h) > 0, bool(np.any(net.syn_fac))
    s = np.zeros(N, dtype=bool)
    s_mn = s[mn_lo:]
    spk_pre = np.empty(S, dtype=bool)
    wx = np.zeros(S + 1)
    w = wx[:S]
    tmp = np.empty(S)
    cnt = np.empty(N - mn_lo)
    for n in range(n_steps):
        theta[n] = th
        tdn = td[n]
        # 1. neurons
        np.multiply(u, du, out=u)
        u += isyn
        u_en += (tdn[en_ctrl] - th[en_ctrl]) * a_en
        if D:
            u_dn += (th[dn_ctrl] - thp[dn_ctrl]) * a_dn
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
        np.take(s, syn_pre, out=spk_pre)
        if has_f:
            f *= dfac
            np.add(f, Ufac, out=tmp)
            np.minimum(tmp, fmax, out=f, where=spk_pre)
            np.multiply(syn_W, f, out=w)
        else:
            w[:] = syn_W
        if has_h:
            w[gsyn] *= np.maximum(g_max - h[gsyn_h], 0.0)
        w *= spk_pre
        for k, m in enumerate(slots):
            if k == 0:
                np.take(wx, m, out=isyn)
            else:
                isyn += wx[m]
        # 3. joint
        np.multiply(mn_sign, s_mn, out=cnt)
        count = np.add.reduceat(cnt, mn_starts)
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
