r"""The reference simulator: the model's step, written once as a pure NumPy function over a compiled batch.

:func:`step` **is the specification** of the controller model: Eq. 1-4 in the fixed order both backends
follow. Everything else here prepares its inputs (:func:`compile_batch` lays a batch of controllers out as a
flat structure of arrays, every controller's neurons contiguous) or iterates it (:func:`simulate`). The
compiled engine (:mod:`snnctl.sim.kernel`) runs the same arithmetic as one numba loop and is checked against
:func:`step` bit for bit; the Brian2 backend (:mod:`snnctl.sim.brian2_backend`) maps the same order onto
Brian2's schedule and is checked against it spike for spike.

The model (Polykretis et al. 2023, §3.4)
----------------------------------------
Time is discrete, :math:`t_n = n\,dt`. For every neuron *i* (eN, dN, PSI, MN), Eq. 1 with an analog drive
:math:`I_i`:

.. math::

    u_i(n) &= u_i(n-1)\,d_u + \mathrm{isyn}_i(n) + I_i(n), \qquad
    \mathrm{isyn}_i(n) = \sum_j w_{ij}(n)\,s_j(n-1) \\
    v_i(n) &= v_i(n-1)\,d_v + u_i(n); \qquad s_i(n) = [v_i(n) \ge v_{th}], \text{ then } v_i \leftarrow 0

(:math:`d_u, d_v, v_{th}` per neuron kind). Drives, with :math:`\sigma = \pm 1` the bus sign, *c* the
controller's scale (radians per controller unit, the joint node's ``scale``; 1 for the absolute model) and
:math:`g_i` the eN's input-edge weight (the drive gain):

.. math::

    I_{eN}(n) = (\theta_d(n) - \theta(n))\,\frac{k_{in}\,g_i\,\sigma}{c}, \qquad
    I_{dN}(n) = (\theta(n) - \theta(n-1))\,\frac{\sigma k_d}{dt\,c}

and 0 for PSI and MN. Static weights: motor ``W ~ U(0,1)`` (times ``w_motor``), speed dN→eN ``-w_speed``,
static eN→PSI ``w_static``. Motor synapses (Eq. 2): :math:`w = (W f) g`, with facilitation (Eq. 3, per
synapse, :math:`f \equiv 1` without ``fac``; :math:`f(0) = f_0`)

.. math:: f(n) = \min(f(n-1)\,d_{fac} + U_{fac}\,s_{pre}(n-1),\; f_{max})

and presynaptic inhibition (Eq. 4, per PSI, :math:`g \equiv 1` without ``psi``):

.. math:: h(n) = h(n-1)\,d_{PSI} + U_{PSI}\,s_{PSI}(n-1), \qquad g(n) = \max(g_{max} - h(n), 0).

*Our reading of Eq. 4.* As printed, :math:`g = g_{max} - [g\,d_{PSI} + U_{PSI} s]` would make g oscillate
around :math:`g_{max}/(1+d_{PSI})` even without PSI spikes. The text says what g should do: drop by
:math:`U_{PSI}` with each PSI spike and otherwise recover towards :math:`g_{max}` with factor
:math:`d_{PSI}`. The bracket is therefore the *inhibition* :math:`h = g_{max} - g`, which decays with
:math:`d_{PSI}` and grows by :math:`U_{PSI}` per spike; g is clipped at 0.

The joint (push-pull plant): :math:`\theta(n+1) = \theta(n) + \Delta\cdot(\sum_{MN\in +} s(n) -
\sum_{MN\in -} s(n))` with the controller's joint step :math:`\Delta = \mathrm{step}\cdot a\cdot c` (*a*: the
actuation edges' weight, the pool's strength), :math:`\theta(0) = \theta_{-1} = \theta_0`.

Order of operations within step *n*
-----------------------------------
1. **Neurons** (all at once): drives from :math:`\theta(n)`, :math:`\theta(n-1)`, :math:`\theta_d(n)`;
   ``u = u*d_u``; ``u = u + isyn``; ``u = u + I``; ``v = v*d_v``; ``v = v + u``; spikes ``s(n) = v >= v_th``;
   ``v = 0`` where spiking.
2. **Synapses**, from ``s(n)``: ``h = h*d_PSI``, then ``h = h + U_PSI*s_PSI``; ``f = f*d_fac``, then
   ``f = min(f + U_fac, f_max)`` where the eN spiked; ``g = max(g_max - h, 0)``; the weights ``(W*f)*g`` of
   spiking synapses are summed into ``isyn(n+1)`` of each neuron in increasing order of the presynaptic
   neuron (0 + c_first + c_second ...).
3. **Joint**: ``count = Σ sign*s`` over MNs (exact integers); ``θ_prev = θ``; ``θ = θ + Δ*count``.

Every expression above is one IEEE operation in this order in all three engines, which is why they agree bit
for bit.

Examples
--------
>>> import numpy as np
>>> from snnctl.lang import genome_to_word
>>> from snnctl.network import word_to_graph
>>> from snnctl.sim.params import DEFAULT_PARAMS
>>> net = compile_batch([word_to_graph(genome_to_word([0, 0, 0, 0, 0, 20, 20]))], DEFAULT_PARAMS)
>>> out = simulate(net, np.full((1, 400), 0.5), theta0=0.0)
>>> bool(0.45 < out["theta"][0, -1] < 0.55)
True
"""

from __future__ import annotations

import hashlib
import json
import threading
from collections import OrderedDict
from typing import Any, NamedTuple, Sequence

import numpy as np

from snnctl.errors import GraphError, ParameterError, SimulationInputError
from snnctl.network.check import check_graph
from snnctl.network.graph import NEURON_KINDS
from snnctl.sim.inputs import check_theta0
from snnctl.sim.params import DEFAULT_PARAMS, Params, params_difference

__all__ = ["Batch", "KernelArrays", "State", "Template", "graph_template", "graph_digest", "assemble",
           "compile_batch", "init_state", "step", "simulate", "RECORDABLE", "ENGINES"]

#: State variables that ``simulate(record=...)`` can record (per neuron, after the step).
RECORDABLE = ("u", "v", "isyn")

#: Engines of :func:`simulate`: the specification iterated in NumPy, or the compiled loop.
ENGINES = ("auto", "numpy", "numba")

_KIND_CODE = {k: i for i, k in enumerate(NEURON_KINDS)}


class KernelArrays(NamedTuple):
    """The arrays and constants the compiled loop reads: one structure, built once per batch.

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> k = compile_batch([genome_graph([0, 0, 0, 0, 0, 1, 1])]).kernel
    >>> type(k).__name__, k.n_en, k.mn_lo, k.kind_table.shape
    ('KernelArrays', 2, 2, (4, 3))
    """

    du: np.ndarray
    dv: np.ndarray
    vth: np.ndarray
    a_in: np.ndarray
    a_d: np.ndarray
    n_en: int
    n_dn: int
    en_ctrl: np.ndarray
    dn_ctrl: np.ndarray
    mn_lo: int
    mn_ctrl: np.ndarray
    mn_sign: np.ndarray
    syn_pre: np.ndarray
    syn_post: np.ndarray
    syn_W: np.ndarray
    syn_fac: np.ndarray
    syn_h: np.ndarray
    dfac: np.ndarray
    Ufac: np.ndarray
    fmax: np.ndarray
    f_init: np.ndarray
    has_f: bool
    psi_src: np.ndarray
    d_PSI: float
    U_PSI: float
    g_max: float
    jstep: np.ndarray
    # the layout controller by controller, for a loop that runs one controller's whole run at a time
    kind_table: np.ndarray   # (4, 3): d_u, d_v, v_th of each kind (du, dv, vth hold these per neuron)
    kptr: np.ndarray         # (4, B+1): controller b's neurons of kind k are [kptr[k, b], kptr[k, b+1])
    mn_isign: np.ndarray     # (n_MN,) mn_sign as integers (+1 / -1)
    out_ptr: np.ndarray      # (N+1,) neuron i's outgoing synapses are out_syn[out_ptr[i]:out_ptr[i+1]]
    out_syn: np.ndarray      # (S,) synapse indices by presynaptic neuron, each pre's in increasing post order
    src_ptr: np.ndarray      # (B+1,) controller b's neurons with outgoing synapses: src[src_ptr[b]:src_ptr[b+1]]
    src: np.ndarray          # increasing per controller
    syn_fg: np.ndarray       # (S,) facilitation group of each fac synapse, or -1
    fg_pre: np.ndarray       # (G,) presynaptic neuron of each group, grouped by controller
    fg_ptr: np.ndarray       # (B+1,) controller b's groups are [fg_ptr[b], fg_ptr[b+1])
    fg_dfac: np.ndarray      # (G,) the group's d_fac, U_fac, f_max, f0 (those of its synapses)
    fg_Ufac: np.ndarray
    fg_fmax: np.ndarray
    fg_init: np.ndarray
    h_ptr: np.ndarray        # (B+1,) controller b's inhibitions are h_list[h_ptr[b]:h_ptr[b+1]]
    h_list: np.ndarray


class Batch(NamedTuple):
    """A compiled batch of controllers (flat structure of arrays).

    Neurons are laid out kind-major over the whole batch: every eN (controller by controller), then every dN,
    PSI and MN; within a controller by bus (+, -) and index. ``local[b]`` gives the positions of controller
    *b*'s neurons in the order of ``node_ids[b]``. Synapses are the neuron-to-neuron edges (motor, speed,
    static), sorted by (post, pre); ``slots[k]`` maps every neuron to its k-th incoming synapse (or to ``S``,
    a zero pad).

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> net = compile_batch([genome_graph([0, 0, 0, 0, 0, 1, 1]), genome_graph([0, 0, 0, 0, 0, 5, 5])])
    >>> net.n_ctrl, len(net.ctrl), [len(ids) for ids in net.node_ids]
    (2, 16, [4, 12])
    >>> net.node_ids[0], net.local[0].tolist()
    (('+/eN0', '-/eN0', '+/MN0', '-/MN0'), [0, 1, 4, 5])
    """

    n_ctrl: int
    node_ids: tuple[tuple[str, ...], ...]  # per controller, tuple of neuron node ids
    local: tuple[np.ndarray, ...]  # per controller, int array of global neuron positions
    ctrl: np.ndarray         # (N,) controller of each neuron
    kind: np.ndarray         # (N,) index into NEURON_KINDS
    du: np.ndarray
    dv: np.ndarray
    vth: np.ndarray
    a_in: np.ndarray         # (N,) k_in*gain*sign/scale for eN, else 0
    a_d: np.ndarray          # (N,) sign*k_d/(dt*scale) for dN, else 0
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
    slots: tuple[np.ndarray, ...]  # per in-degree rank k, (N,) synapse index or S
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
    joint_step: np.ndarray   # (B,) Δ of each controller, rad per MN spike
    dt: float
    kernel: KernelArrays     # the same arrays, packed for the compiled loop
    params: Params           # the parameters it was compiled with (a run with others is refused)


class State(NamedTuple):
    """Simulation state between steps (see the module docstring for the meaning).

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> state = init_state(compile_batch([genome_graph([0, 0, 0, 0, 0, 1, 1])]), 0.0)
    >>> state.u.shape, bool(state.s.any()), state.theta.tolist()
    ((4,), False, [0.0])
    """

    u: np.ndarray            # (N,)
    v: np.ndarray            # (N,)
    s: np.ndarray            # (N,) bool, spikes of the last step
    isyn: np.ndarray         # (N,) synaptic input for the next step
    f: np.ndarray            # (S,) facilitation (1 on synapses without fac)
    h: np.ndarray            # (H,) inhibition of each PSI'd eN
    theta: np.ndarray        # (B,)
    theta_prev: np.ndarray   # (B,)


class Template(NamedTuple):
    """One graph compiled on its own: neurons sorted by (kind, bus, index, id), synapses with local indices.

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> tpl = graph_template(genome_graph([0, 0, 0, 0, 0, 1, 1]))
    >>> tpl.ids, len(tpl.W), tpl.jstep
    (('+/eN0', '-/eN0', '+/MN0', '-/MN0'), 2, 0.0002)
    """

    kind: np.ndarray
    a_in: np.ndarray
    a_d: np.ndarray
    act: np.ndarray
    ids: tuple[str, ...]
    post: np.ndarray
    pre: np.ndarray
    W: np.ndarray
    skind: np.ndarray
    fac: np.ndarray
    psi: np.ndarray
    jstep: float
    params: Params  # what it was compiled with: a Batch is assembled from templates of its own params only


def graph_template(g: Any, params: Params = DEFAULT_PARAMS, *, source: str = "graph") -> Template:
    """Compile one schema-1 graph into a :class:`Template` (no caching).

    The graph is checked first (:func:`snnctl.network.check_graph`: :class:`~snnctl.errors.GraphError` naming
    ``source``, the node or edge and the field), so what follows reads only what the schema guarantees.

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> tpl = graph_template(genome_graph([0, 0, 0, 0, 0, 5, 5]))
    >>> len(tpl.ids), tpl.params is DEFAULT_PARAMS
    (12, True)
    """
    check_graph(g, source=source)
    p = params
    joint = g.graph["output"]
    scale = float(g.nodes[joint].get("scale", 1.0))  # graphs written before the scale are the absolute model
    neurons, acts = [], set()
    for n, d in g.nodes(data=True):
        kind = d["kind"]
        if kind not in _KIND_CODE:
            continue
        a_in = a_d = act = 0.0
        if kind == "eN":
            e = next(e for _, _, e in g.in_edges(n, data=True) if e["kind"] == "input")
            gain = float(e["weight"])
            a_in = (p.k_in * gain * float(e["sign"])) / scale
        elif kind == "dN":
            e = next(e for _, _, e in g.in_edges(n, data=True) if e["kind"] == "derivative")
            a_d = (float(e["sign"]) * p.k_d) / (p.dt * scale)
        elif kind == "MN":
            e = next(e for _, _, e in g.out_edges(n, data=True) if e["kind"] == "actuation")
            act = float(e["sign"])
            acts.add(float(e["weight"]))
        neurons.append((_KIND_CODE[kind], 0 if d["bus"] == "+" else 1, int(d["index"]), str(n), a_in, a_d, act))
    syn = []
    for u, v, d in g.edges(data=True):
        k = d["kind"]
        if k == "motor":
            syn.append((v, u, float(d["W"]) * p.w_motor, 0, bool(d["fac"]), d["psi"]))
        elif k == "speed":
            syn.append((v, u, float(d["weight"]) * p.w_speed, 1, False, None))
        elif k == "static":
            syn.append((v, u, float(d["weight"]) * p.w_static, 2, False, None))
    rows = sorted(neurons, key=lambda r: r[:4])
    where = {r[3]: j for j, r in enumerate(rows)}
    post = [where[str(x[0])] for x in syn]
    pre = [where[str(x[1])] for x in syn]
    psi = [where[str(x[5])] if x[5] is not None else -1 for x in syn]
    step = (p.step * acts.pop()) * scale  # check_graph: one strength, and every bus has an MN
    return Template(
        kind=_frozen(np.array([r[0] for r in rows], dtype=np.int64)),
        a_in=_frozen(np.array([r[4] for r in rows], dtype=np.float64)),
        a_d=_frozen(np.array([r[5] for r in rows], dtype=np.float64)),
        act=_frozen(np.array([r[6] for r in rows], dtype=np.float64)),
        ids=tuple(r[3] for r in rows), post=_frozen(np.array(post, dtype=np.int64)),
        pre=_frozen(np.array(pre, dtype=np.int64)), W=_frozen(np.array([x[2] for x in syn], dtype=np.float64)),
        skind=_frozen(np.array([x[3] for x in syn], dtype=np.int64)),
        fac=_frozen(np.array([x[4] for x in syn], dtype=bool)), psi=_frozen(np.array(psi, dtype=np.int64)),
        jstep=float(step), params=p)


def _frozen(a: np.ndarray) -> np.ndarray:
    """``a``, read-only: a cached template is shared by every caller, so none may change it for the others."""
    a.setflags(write=False)
    return a


def graph_digest(g: Any) -> bytes | None:
    """A SHA-256 digest of everything in ``g`` (graph, node and edge attributes, in order), or ``None`` when an
    attribute has no exact JSON form (the graph is then compiled without caching).

    The serialisation is canonical and exact: attribute names sorted, every number written so that it reads back
    as the same value and type (``1``, ``1.0``, ``true``, ``-0.0`` differ), so two graphs share a digest only when
    their content is the same.

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> a, b = genome_graph([0, 0, 0, 0, 0, 1, 1]), genome_graph([0, 0, 0, 0, 0, 1, 1])
    >>> graph_digest(a) == graph_digest(b)
    True
    >>> b.edges["+/eN0", "+/MN0"]["fac"] = 1
    >>> graph_digest(a) == graph_digest(b)
    False
    """
    try:
        text = json.dumps([g.graph, list(g.nodes(data=True)), list(g.edges(data=True))], sort_keys=True,
                          separators=(",", ":"), allow_nan=True)
    except (TypeError, ValueError, AttributeError, RecursionError):
        return None
    return hashlib.sha256(text.encode("ascii")).digest()  # json.dumps escapes every non-ASCII character


_CACHE: OrderedDict[tuple[bytes, Params], Template] = OrderedDict()
_CACHE_LOCK = threading.Lock()
_CACHE_SIZE = 4096


def _cached_template(b: int, g: Any, p: Params) -> Template:
    """:func:`graph_template`, cached on the graph's *content* and the parameters' values.

    The key is the graph's digest (:func:`graph_digest`) and the :class:`Params` itself, compared by equality:
    editing a graph in place is never served stale, and two graphs or two parameter sets share an entry only
    when their values are the same.
    """
    digest = graph_digest(g) if hasattr(g, "graph") else None
    key = None if digest is None else (digest, p)
    if key is not None:
        with _CACHE_LOCK:
            hit = _CACHE.get(key)
            if hit is not None:
                _CACHE.move_to_end(key)
                return hit
    tpl = graph_template(g, p, source=f"graph {b}")
    if key is not None:
        with _CACHE_LOCK:
            _CACHE[key] = tpl
            while len(_CACHE) > _CACHE_SIZE:
                _CACHE.popitem(last=False)
    return tpl


def compile_batch(graphs: Sequence[Any], params: Params = DEFAULT_PARAMS) -> Batch:
    """Compile a list of schema-1 graphs into a :class:`Batch`.

    Each graph's :class:`Template` is cached on the graph's content (a digest of its attributes, nodes and edges)
    and on ``params``, so the same controllers compile once, and a graph edited in place compiles afresh. Raises
    :class:`~snnctl.errors.GraphError` for a graph the schema does not allow.

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> g = genome_graph([0, 0, 0, 0, 0, 1, 1])
    >>> net = compile_batch([g, g])
    >>> net.n_ctrl, net.joint_step.tolist(), net.params is DEFAULT_PARAMS
    (2, [0.0002, 0.0002], True)
    """
    return assemble([_cached_template(b, g, params) for b, g in enumerate(graphs)], params)


def assemble(templates: Sequence[Template], params: Params = DEFAULT_PARAMS) -> Batch:
    """Lay compiled templates out as one :class:`Batch` (array operations only).

    The templates must have been compiled with the same ``params`` (:class:`~snnctl.errors.ParameterError`
    naming the first that was not, and the fields that differ).

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> g = genome_graph([0, 0, 0, 0, 0, 1, 1])
    >>> tpl = graph_template(g)
    >>> assemble([tpl, tpl]).local[1].tolist()
    [2, 3, 6, 7]
    >>> assemble([graph_template(g, DEFAULT_PARAMS.replace(dt=0.002))])
    Traceback (most recent call last):
    ...
    snnctl.errors.ParameterError: template 0 was compiled with other parameters than the batch's (dt 0.002 against ...
    """
    p = params
    tpl = list(templates)
    B, K = len(tpl), len(NEURON_KINDS)
    if B == 0:
        raise ParameterError("a batch needs at least one controller")
    for b, t in enumerate(tpl):
        if t.params is not p and t.params != p:
            raise ParameterError(f"template {b} was compiled with other parameters than the batch's "
                                 f"({params_difference(t.params, p)}): compile every template with the same Params")
    sizes = np.array([len(t.kind) for t in tpl], dtype=np.int64)
    kind_l = np.concatenate([t.kind for t in tpl])
    b_l = np.repeat(np.arange(B), sizes)
    counts = np.bincount(b_l * K + kind_l, minlength=B * K).reshape(B, K).astype(np.int64)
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
    a_in[glob] = np.concatenate([t.a_in for t in tpl])
    a_d[glob] = np.concatenate([t.a_d for t in tpl])
    act[glob] = np.concatenate([t.act for t in tpl])
    table = np.array([p.neuron(k) for k in NEURON_KINDS], dtype=np.float64)
    du, dv, vth = table[kind, 0], table[kind, 1], table[kind, 2]
    local = tuple(glob[first[b]:first[b] + sizes[b]] for b in range(B))

    # a template's local neuron x is glob[first[b] + x]
    syn_first = np.repeat(first, np.array([len(t.post) for t in tpl], dtype=np.int64))
    syn_post = glob[np.concatenate([t.post for t in tpl]).astype(np.int64) + syn_first]
    syn_pre = glob[np.concatenate([t.pre for t in tpl]).astype(np.int64) + syn_first]
    psi_l = np.concatenate([t.psi for t in tpl]).astype(np.int64)
    psi_node = np.where(psi_l >= 0, glob[np.maximum(psi_l, 0) + syn_first], -1).astype(np.int64)
    syn_W = np.concatenate([t.W for t in tpl]).astype(np.float64)
    syn_kind = np.concatenate([t.skind for t in tpl]).astype(np.int64)
    syn_fac = np.concatenate([t.fac for t in tpl]).astype(bool)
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
    for k in range(int(np.max(rank)) + 1 if S else 0):
        m = np.full(N, S, dtype=np.int64)
        sel = np.flatnonzero(rank == k)
        m[syn_post[sel]] = sel
        slots.append(m)
    has_psi = psi_node >= 0
    # the distinct (eN, PSI) pairs in increasing order (a pair as one integer: eN * N + PSI)
    codes = np.unique(syn_pre[has_psi] * N + psi_node[has_psi])
    pairs = np.stack([codes // N, codes % N], axis=1).reshape(-1, 2)
    syn_h = np.where(has_psi, np.searchsorted(pairs[:, 0], syn_pre), -1).astype(np.int64)
    gsyn = np.flatnonzero(syn_h >= 0)
    n_en = int(np.sum(kind == _KIND_CODE["eN"]))
    n_dn = int(np.sum(kind == _KIND_CODE["dN"]))
    mn_lo = int(np.searchsorted(kind, _KIND_CODE["MN"]))
    mn_ctrl = np.ascontiguousarray(ctrl[mn_lo:])
    en_ctrl, dn_ctrl = ctrl[:n_en].copy(), ctrl[n_en:n_en + n_dn].copy()
    mn_sign = act[mn_lo:].copy()
    if not np.all(np.abs(mn_sign) == 1.0):  # graph_template gives +1 / -1; the compiled count relies on it
        raise GraphError("an MN's actuation sign is not +1 or -1")
    dfac = np.where(syn_fac, p.d_fac, 1.0)
    Ufac = np.where(syn_fac, p.U_fac, 0.0)
    fmax = np.where(syn_fac, p.f_max, 1.0)
    f_init = np.where(syn_fac, p.f0, 1.0)
    psi_en, psi_src = np.ascontiguousarray(pairs[:, 0]), np.ascontiguousarray(pairs[:, 1])
    jstep = np.array([t.jstep for t in tpl], dtype=np.float64)
    lay = _controller_layout(B, N, counts, kind_start, ctrl, syn_pre, syn_fac, dfac, Ufac, fmax, f_init, psi_en)
    kernel = KernelArrays(du=du, dv=dv, vth=vth, a_in=a_in, a_d=a_d, n_en=n_en, n_dn=n_dn, en_ctrl=en_ctrl,
                          dn_ctrl=dn_ctrl, mn_lo=mn_lo, mn_ctrl=mn_ctrl, mn_sign=mn_sign, syn_pre=syn_pre,
                          syn_post=syn_post, syn_W=syn_W, syn_fac=syn_fac, syn_h=syn_h, dfac=dfac, Ufac=Ufac,
                          fmax=fmax, f_init=f_init, has_f=bool(np.any(syn_fac)), psi_src=psi_src,
                          d_PSI=float(p.d_PSI), U_PSI=float(p.U_PSI), g_max=float(p.g_max), jstep=jstep,
                          mn_isign=mn_sign.astype(np.int64), kind_table=table, **lay)
    return Batch(
        n_ctrl=B, node_ids=tuple(t.ids for t in tpl), local=local, ctrl=ctrl, kind=kind,
        du=du, dv=dv, vth=vth, a_in=a_in, a_d=a_d, n_en=n_en, n_dn=n_dn, mn_lo=mn_lo,
        en_ctrl=en_ctrl, dn_ctrl=dn_ctrl, mn_starts=np.searchsorted(mn_ctrl, np.arange(B)), mn_sign=mn_sign,
        syn_pre=syn_pre, syn_post=syn_post, syn_W=syn_W, syn_kind=syn_kind, syn_fac=syn_fac, syn_h=syn_h,
        slots=tuple(slots), dfac=dfac, Ufac=Ufac, fmax=fmax, f_init=f_init, psi_en=psi_en, psi_src=psi_src,
        gsyn=gsyn, gsyn_h=syn_h[gsyn], d_PSI=p.d_PSI, U_PSI=p.U_PSI, g_max=p.g_max, joint_step=jstep,
        dt=p.dt, kernel=kernel, params=p)


def _controller_layout(B: int, N: int, counts: np.ndarray, kind_start: np.ndarray, ctrl: np.ndarray,
                       syn_pre: np.ndarray, syn_fac: np.ndarray, dfac: np.ndarray, Ufac: np.ndarray,
                       fmax: np.ndarray, f_init: np.ndarray, psi_en: np.ndarray) -> dict[str, np.ndarray]:
    """The index arrays of :class:`KernelArrays` that walk the batch one controller at a time.

    Facilitation groups: every fac synapse of one presynaptic neuron (with the same d_fac, U_fac, f_max, f0,
    which :func:`assemble` gives all of them) follows the same f(n) -- the same operations on the same
    values -- so the loop updates one f per group instead of one per synapse.
    """
    K = counts.shape[1]
    kptr = np.empty((K, B + 1), dtype=np.int64)
    for k in range(K):
        kptr[k, 0] = kind_start[k]
        kptr[k, 1:] = kind_start[k] + np.cumsum(counts[:, k])
    S = len(syn_pre)
    out_syn = np.argsort(syn_pre, kind="stable").astype(np.int64)  # by pre, then (post, pre) order
    out_ptr = np.zeros(N + 1, dtype=np.int64)
    np.cumsum(np.bincount(syn_pre, minlength=N), out=out_ptr[1:])
    has_out = np.flatnonzero(out_ptr[1:] > out_ptr[:-1])
    src = has_out[np.lexsort((has_out, ctrl[has_out]))].astype(np.int64)
    src_ptr = np.searchsorted(ctrl[src], np.arange(B + 1)).astype(np.int64)
    fac = np.flatnonzero(syn_fac)
    consts = np.stack([dfac[fac], Ufac[fac], fmax[fac], f_init[fac]], axis=1)
    if len(fac) and not np.all(consts.view(np.int64) == consts[:1].view(np.int64)):
        key = np.concatenate([syn_pre[fac, None], consts.view(np.int64)], axis=1)
        groups, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
        gpre = groups[:, 0]
    else:  # one set of constants (as assemble makes them): a group is a presynaptic neuron
        gpre, first, inverse = np.unique(syn_pre[fac], return_index=True, return_inverse=True)
    rep = fac[first]  # a synapse of each group
    by_ctrl = np.lexsort((gpre, ctrl[gpre])) if len(rep) else np.zeros(0, dtype=np.int64)
    rank = np.empty(len(rep), dtype=np.int64)
    rank[by_ctrl] = np.arange(len(rep))
    syn_fg = np.full(S, -1, dtype=np.int64)
    syn_fg[fac] = rank[inverse.reshape(-1)]
    rep = rep[by_ctrl]
    fg_pre = np.ascontiguousarray(syn_pre[rep], dtype=np.int64)
    fg_ptr = np.searchsorted(ctrl[fg_pre], np.arange(B + 1)).astype(np.int64)
    h_ctrl = ctrl[psi_en]
    h_list = np.argsort(h_ctrl, kind="stable").astype(np.int64)
    h_ptr = np.searchsorted(h_ctrl[h_list], np.arange(B + 1)).astype(np.int64)
    return {"kptr": kptr, "out_ptr": out_ptr, "out_syn": out_syn, "src_ptr": src_ptr, "src": src,
            "syn_fg": syn_fg, "fg_pre": fg_pre, "fg_ptr": fg_ptr, "fg_dfac": dfac[rep].copy(),
            "fg_Ufac": Ufac[rep].copy(), "fg_fmax": fmax[rep].copy(), "fg_init": f_init[rep].copy(),
            "h_ptr": h_ptr, "h_list": h_list}


def init_state(net: Batch, theta0: Any) -> State:
    """The state before step 0: everything at rest, f = f0, θ = θ_prev = ``theta0`` (shape (B,)).

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> g = genome_graph([0, 0, 0, 0, 0, 1, 1])
    >>> state = init_state(compile_batch([g, g]), 0.25)
    >>> state.theta.tolist(), state.theta_prev.tolist(), float(state.v.sum())
    ([0.25, 0.25], [0.25, 0.25], 0.0)
    """
    n = len(net.ctrl)
    theta0 = np.array(np.broadcast_to(np.asarray(theta0, dtype=np.float64), (net.n_ctrl,)))
    return State(u=np.zeros(n), v=np.zeros(n), s=np.zeros(n, dtype=bool), isyn=np.zeros(n),
                 f=net.f_init.copy(), h=np.zeros(len(net.psi_en)), theta=theta0, theta_prev=theta0.copy())


def step(state: State, theta_d: np.ndarray, net: Batch) -> State:
    """Advance ``state`` by one time step; ``theta_d`` is the desired angle of each controller, shape (B,).

    Pure: returns a new :class:`State`. This function is the model's specification (see the module
    docstring); the compiled loop and the Brian2 backend are checked against it.

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> net = compile_batch([genome_graph([0, 0, 0, 0, 0, 1, 1])])
    >>> s1 = step(init_state(net, 0.0), np.array([0.5]), net)
    >>> s1.u.tolist(), s1.s.tolist()  # the + eN is driven up and spikes, the - eN down
    ([2.0, -2.0, 0.0, 0.0], [True, False, False, False])
    >>> for _ in range(10):
    ...     s1 = step(s1, np.array([0.5]), net)
    >>> s1.theta.tolist()
    [0.0018000000000000004]
    """
    theta, E, D = state.theta, net.n_en, net.n_dn
    # 1. neurons (Eq. 1) with the drives
    drive = np.zeros_like(state.u)
    drive[:E] = (theta_d[net.en_ctrl] - theta[net.en_ctrl]) * net.a_in[:E]
    drive[E:E + D] = (theta[net.dn_ctrl] - state.theta_prev[net.dn_ctrl]) * net.a_d[E:E + D]
    u = state.u * net.du
    u = u + state.isyn
    u = u + drive
    v = state.v * net.dv
    v = v + u
    s = v >= net.vth
    v = np.where(s, 0.0, v)
    # 2. synapses: presynaptic inhibition (Eq. 4), facilitation (Eq. 3), dynamic weights (Eq. 2)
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


def simulate(net: Batch, theta_d: Any, *, theta0: Any = None, record: Sequence[str] = (), spikes: bool = True,
             engine: str = "auto") -> dict[str, Any]:
    """Run ``net`` over the desired angles ``theta_d`` (shape (B, n_steps), radians).

    Returns a dict with ``theta`` (B, n_steps) — θ(n) as used in step n —, ``spikes`` (n_steps, N) bool (or
    ``None`` when ``spikes=False``) and one (n_steps, N) array per recorded variable (after the step).

    ``engine``: ``"numpy"`` iterates :func:`step` (the specification); ``"numba"`` runs
    :mod:`snnctl.sim.kernel`, the same operations compiled (bit-identical, several times faster);
    ``"auto"`` (default) uses numba unless state is recorded.

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> net = compile_batch([genome_graph([0, 0, 0, 0, 0, 1, 1])])
    >>> spec = simulate(net, np.full((1, 50), 0.5), theta0=0.0, engine="numpy", record=["v"])
    >>> fast = simulate(net, np.full((1, 50), 0.5), theta0=0.0, engine="numba")
    >>> bool(np.array_equal(spec["theta"], fast["theta"])), spec["v"].shape, fast["spikes"].shape
    (True, (50, 4), (50, 4))
    >>> simulate(net, np.zeros((1, 5)), engine="numba", record=["v"])
    Traceback (most recent call last):
    ...
    snnctl.errors.ParameterError: engine 'numba' records no state: use engine='numpy' with record=
    """
    if engine not in ENGINES:
        raise ParameterError(f"engine {engine!r} is unknown: allowed {', '.join(ENGINES)}")
    if engine == "numba" and record:
        raise ParameterError("engine 'numba' records no state: use engine='numpy' with record=")
    if engine != "numpy" and not record:
        from snnctl.sim import kernel

        return kernel.simulate_compiled(net, theta_d, theta0=theta0, spikes=spikes)
    theta_d = np.asarray(theta_d, dtype=np.float64)
    if theta_d.ndim != 2 or theta_d.shape[0] != net.n_ctrl or theta_d.shape[1] < 1:
        raise SimulationInputError(f"theta_d has shape {theta_d.shape}: allowed ({net.n_ctrl}, n_steps) for "
                                   f"{net.n_ctrl} controller(s), n_steps >= 1")
    B, n_steps = theta_d.shape
    state = init_state(net, theta_d[:, 0] if theta0 is None else check_theta0(theta0, net.n_ctrl))
    N = len(net.ctrl)
    theta = np.empty((B, n_steps))
    spk = np.empty((n_steps, N), dtype=bool) if spikes else None
    rec = {name: np.empty((n_steps, N)) for name in record}
    for n in range(n_steps):
        theta[:, n] = state.theta
        state = step(state, theta_d[:, n], net)
        if spk is not None:
            spk[n] = state.s
        for name, arr in rec.items():
            arr[n] = getattr(state, name)
    out: dict[str, Any] = {"theta": theta, "spikes": spk}
    out.update(rec)
    return out
