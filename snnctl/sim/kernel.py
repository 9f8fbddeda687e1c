"""The compiled engine: :func:`snnctl.sim.reference.step`'s arithmetic as numba loops over a whole run.

:func:`snnctl.sim.reference.step` (the specification) costs a few hundred microseconds of Python and NumPy
overhead per step; this module runs the very same operations, in the same order, per element and compiled.
numba does not reorder or contract floating-point operations unless asked to (``fastmath`` is off), so the
results are bit-identical to the specification and to Brian2: ``tests/sim/test_parity.py`` runs all three.
The loop reads the batch's :class:`~snnctl.sim.reference.KernelArrays`, built once by
:func:`snnctl.sim.reference.assemble`.

How it is fast without changing a value:

* **one controller at a time.** Controllers never interact, so each one runs its whole input before the next
  starts, on a copy of its own few dozen neurons and synapses (a few kB: they stay in the L1 cache);
* **event-driven synapses.** A silent synapse's term is exactly zero in the specification, so only the
  outgoing synapses of neurons that spiked are visited: the spiking presynaptic neurons in increasing order,
  each adding to its posts, which keeps every neuron's sum in increasing presynaptic order (0 + c_first +
  c_second ...); isyn is cleared only where the last step added;
* **one facilitation per presynaptic neuron.** All fac synapses of one eN follow the same f(n) (the same
  operations on the same values), so f is updated once per group, not once per synapse;
* **a vectorised MN update.** The motor neurons are a branch-free loop over contiguous arrays (element-wise
  IEEE operations: the same in SIMD lanes), the + MNs then the - MNs, so the joint's count is two integer sums
  (exact in any order); their spikes are stored only when something reads them (the record, or an MN that is
  presynaptic). Each pool is padded with MNs at rest to a whole number of the loop's iterations (:data:`PAD`:
  8 MNs, two 4-double AVX2 vectors, as the compiler unrolls it), so there is no scalar remainder and few idle
  lanes (52 lanes for 43 MNs on a search's candidates, against 63 with 16 a pool).

The loop is bound by the number of operations per step, not by the step's chain of dependent operations
(MN count -> θ -> eN -> synapses -> MN): running two controllers side by side in one step loop, so the CPU
could overlap their chains, measured no faster. The MN update is about half of a step.

:func:`simulate_pruned` runs the same loop with a reference: each run also sums its distance to it and stops
once that sum shows it cannot rank among the ``keep`` closest (the search's pruning, see
:func:`snnctl.search.astar.fit_dof`); a run that is not cut is bit for bit the same.

The compiled code is cached on disk (numba's ``cache=True``; ``NUMBA_CACHE_DIR`` chooses where), so a machine
compiles it once; :func:`ensure_compiled` compiles (or loads) it explicitly, e.g. to tell the user.
"""

from __future__ import annotations

import os
from typing import Any

# One compiled loop per machine: numba's cache goes to the user's cache folder (unless NUMBA_CACHE_DIR says
# otherwise), so every worker process and every installation of this version loads it instead of compiling.
os.environ.setdefault("NUMBA_CACHE_DIR", os.path.join(os.environ.get("XDG_CACHE_HOME") or
                                                      os.path.join(os.path.expanduser("~"), ".cache"),
                                                      "snnctl", "numba"))

import numba  # noqa: E402
import numpy as np  # noqa: E402

_numba_config: Any = numba.config  # untyped: numba ships no annotations
if not _numba_config.CACHE_DIR:  # numba was imported before this module, and read the environment without it
    _numba_config.reload_config()  # else the loop's cache would go beside this file (and compile again)

__all__ = ["simulate_compiled", "simulate_pruned", "ensure_compiled", "is_compiled"]


def _mn_update(u: np.ndarray, v: np.ndarray, isyn: np.ndarray, s: np.ndarray, du: float, dv: float,
               vth: float, store: bool) -> int:
    """One step of MNs (Eq. 1 without a drive); returns how many spiked, and stores their spikes in ``s`` if
    ``store``. No branch and indices from 0 (no negative-index wrap-around), so the compiler vectorises it:
    element-wise IEEE operations, the same in SIMD lanes, and an integer count, exact in any order."""
    n = 0
    for i in range(u.shape[0]):
        x = u[i] * du
        x = x + isyn[i]
        u[i] = x
        y = v[i] * dv
        y = y + x
        fired = y >= vth
        if store:
            s[i] = fired
        v[i] = 0.0 if fired else y
        n += fired
    return n


_mn_update_c = numba.njit(cache=True, fastmath=False, nogil=True, inline="always")(_mn_update)


def _controller(td: np.ndarray, th0: float, sizes: np.ndarray, kt: np.ndarray, a: np.ndarray,
                n_plus: int, optr: np.ndarray, spost: np.ndarray, sW: np.ndarray, sfg: np.ndarray,
                sh: np.ndarray, ssrc: np.ndarray, fpre: np.ndarray, fd: np.ndarray, fU: np.ndarray, fm: np.ndarray,
                f: np.ndarray, hsrc: np.ndarray, h: np.ndarray, d_PSI: float, U_PSI: float, g_max: float,
                jstep: float, u: np.ndarray, v: np.ndarray, isyn: np.ndarray, s: np.ndarray,
                touched: np.ndarray, theta: np.ndarray, spk: np.ndarray, glob: np.ndarray,
                want_spikes: bool, ref: np.ndarray, bound: float) -> tuple[int, float]:
    """One controller's whole run on its own arrays: its eN, dN, PSI, then its MNs, the ``n_plus`` first of sign
    +1 (an MN's place changes none of its operations, and the count is an exact integer); ``glob`` is -1 at the
    pools' padding.

    With a reference ``ref`` (one value per step; empty: none) the run also sums ``|θ[n] - ref[n]|`` and stops
    as soon as the sum exceeds ``bound``; returns ``(steps run, sum)`` (the whole run and 0 without ``ref``)."""
    ne, nd, npsi, nm = sizes[0], sizes[1], sizes[2], sizes[3]
    d0 = ne
    p0 = ne + nd
    m0 = p0 + npsi
    nn = m0 + nm
    ns = ssrc.shape[0]
    nf = fpre.shape[0]
    nh = hsrc.shape[0]
    du_m, dv_m, vth_m = kt[3, 0], kt[3, 1], kt[3, 2]
    on = U_PSI * 1.0
    off = U_PSI * 0.0
    th = th0
    thp = th0
    nt = 0
    # the MNs as arrays of their own (+ then -), for _mn_update; their spikes are stored only when something
    # reads them (the record, or an MN that is presynaptic)
    need_s = want_spikes
    for j in range(ns):
        need_s = need_s or ssrc[j] >= m0
    for j in range(nf):
        need_s = need_s or fpre[j] >= m0
    for j in range(nh):
        need_s = need_s or hsrc[j] >= m0
    up, vp, ip, sp = u[m0:m0 + n_plus], v[m0:m0 + n_plus], isyn[m0:m0 + n_plus], s[m0:m0 + n_plus]
    un, vn, i_n, sn = u[m0 + n_plus:nn], v[m0 + n_plus:nn], isyn[m0 + n_plus:nn], s[m0 + n_plus:nn]
    # eN, dN and PSI: a few neurons, one scalar loop with their kinds' constants
    ldu = np.empty(m0)
    ldv = np.empty(m0)
    lvth = np.empty(m0)
    for i in range(m0):
        kk = 0 if i < d0 else (1 if i < p0 else 2)
        ldu[i], ldv[i], lvth[i] = kt[kk, 0], kt[kk, 1], kt[kk, 2]
    prune = ref.shape[0] > 0
    acc = 0.0
    for n in range(td.shape[0]):
        theta[n] = th
        if prune:
            acc += abs(th - ref[n])
            if acc > bound:
                return n + 1, acc
        # 1. neurons: u = u*d_u; u = u + isyn; u = u + I; v = v*d_v; v = v + u; spike; reset
        e = td[n] - th
        dth = th - thp
        for i in range(m0):
            x = u[i] * ldu[i]
            x = x + isyn[i]
            if i < d0:
                x = x + e * a[i]
            elif i < p0:
                x = x + dth * a[i]
            u[i] = x
            y = v[i] * ldv[i]
            y = y + x
            fired = y >= lvth[i]
            s[i] = fired
            v[i] = 0.0 if fired else y
        # MNs; 3.'s count = spiking + MNs - spiking - MNs, in integers
        cnt = (_mn_update_c(up, vp, ip, sp, du_m, dv_m, vth_m, need_s)
               - _mn_update_c(un, vn, i_n, sn, du_m, dv_m, vth_m, need_s))
        if want_spikes:
            for i in range(nn):
                if glob[i] >= 0:
                    spk[n, glob[i]] = s[i]
        # 2. synapses: h = h*d_PSI + U_PSI*s_PSI; f per group; isyn(n+1) = sum of (W*f)*g over spiking
        #    synapses, in increasing presynaptic order per neuron: the spiking presynaptic neurons in
        #    increasing order, each adding to its posts. isyn is 0 except where the last step added.
        for t in range(nt):
            isyn[touched[t]] = 0.0
        nt = 0
        for j in range(nh):
            h[j] = h[j] * d_PSI + (on if s[hsrc[j]] else off)
        for g in range(nf):
            fq = f[g] * fd[g]
            if s[fpre[g]]:
                fq = min(fq + fU[g], fm[g])
            f[g] = fq
        for jj in range(ns):
            if s[ssrc[jj]]:
                for q in range(optr[jj], optr[jj + 1]):
                    fg = sfg[q]
                    wq = sW[q] * f[fg] if fg >= 0 else sW[q]
                    hq = sh[q]
                    if hq >= 0:
                        wq = wq * max(g_max - h[hq], 0.0)
                    i = spost[q]
                    isyn[i] += wq
                    touched[nt] = i
                    nt += 1
        # 3. joint: θ_prev = θ; θ = θ + Δ*count
        thp = th
        th = th + jstep * float(cnt)
    return td.shape[0], acc


_controller_c = numba.njit(cache=True, fastmath=False, nogil=True)(_controller)

#: A run is cut when its sum exceeds the keep-th best by this relative margin: far above the rounding of a
#: sequential sum against NumPy's pairwise one (about n_steps · 1e-16), so a cut run is truly worse.
PRUNE_MARGIN = 1e-9


def _insert(kbest: np.ndarray, x: float) -> None:
    """Insert ``x`` into the ascending ``kbest`` (dropping its largest value) if it is smaller than that."""
    i = kbest.shape[0] - 1
    if not x < kbest[i]:
        return
    while i > 0 and kbest[i - 1] > x:
        kbest[i] = kbest[i - 1]
        i -= 1
    kbest[i] = x


_insert_c = numba.njit(cache=True, fastmath=False, nogil=True)(_insert)

#: MNs per vector-loop iteration of _mn_update (4 doubles a vector, unrolled twice): each pool is padded to it.
PAD = 8


def _loop(td: np.ndarray, rows: np.ndarray, theta0: np.ndarray, k: Any, want_spikes: bool, ref: np.ndarray,
          keep: int, best: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    B = rows.shape[0]
    n_steps = td.shape[1]
    N = k.du.shape[0]
    kp = k.kptr
    theta = np.empty((B, n_steps))
    spk = np.zeros((n_steps if want_spikes else 1, N), dtype=np.bool_)
    # scratch for the largest controller
    nmax, smax, gmax, hmax, smx = 1, 1, 1, 1, 1
    for b in range(B):
        nn = 0
        for kk in range(4):
            nn += kp[kk, b + 1] - kp[kk, b]
        nmax = max(nmax, nn)
        ns = 0
        for ii in range(k.src_ptr[b], k.src_ptr[b + 1]):
            i = k.src[ii]
            ns += k.out_ptr[i + 1] - k.out_ptr[i]
        smax = max(smax, ns)
        smx = max(smx, k.src_ptr[b + 1] - k.src_ptr[b])
        gmax = max(gmax, k.fg_ptr[b + 1] - k.fg_ptr[b])
        hmax = max(hmax, k.h_ptr[b + 1] - k.h_ptr[b])
    sizes = np.zeros(4, dtype=np.int64)
    pad = PAD if k.kind_table[3, 2] > 0.0 else 1
    nmax += 2 * pad
    glob = np.zeros(nmax, dtype=np.int64)
    a = np.zeros(nmax)
    g2l = np.zeros(N, dtype=np.int64)
    optr = np.zeros(smx + 1, dtype=np.int64)
    ssrc = np.zeros(smx, dtype=np.int64)
    spost = np.zeros(smax, dtype=np.int64)
    sW = np.zeros(smax)
    sfg = np.zeros(smax, dtype=np.int64)
    sh = np.zeros(smax, dtype=np.int64)
    fpre = np.zeros(gmax, dtype=np.int64)
    fd, fU, fm, f = np.zeros(gmax), np.zeros(gmax), np.zeros(gmax), np.zeros(gmax)
    hsrc = np.zeros(hmax, dtype=np.int64)
    h = np.zeros(hmax)
    hmap = np.full(k.psi_src.shape[0], -1, dtype=np.int64)
    u, v, isyn = np.zeros(nmax), np.zeros(nmax), np.zeros(nmax)
    s = np.zeros(nmax, dtype=np.bool_)
    touched = np.zeros(smax, dtype=np.int64)
    # pruning: the `keep` smallest whole-run sums so far (the caller's `best`, then this batch's), ascending
    sums = np.zeros(B)
    done = np.full(B, n_steps, dtype=np.int64)
    kbest = np.full(max(keep, 1), np.inf)
    for x in best:
        _insert_c(kbest, x)
    for b in range(B):
        # the controller's own layout: its eN, dN and PSI ranges, then its MNs of sign +1, then the others
        m = 0
        for kk in range(3):
            sizes[kk] = kp[kk, b + 1] - kp[kk, b]
            for gi in range(kp[kk, b], kp[kk, b + 1]):
                glob[m] = gi
                m += 1
        # each pool padded to a whole number of vector iterations with neurons that stay at rest (u = v = 0
        # and nothing adds to them, so they never reach v_th > 0): no scalar remainder loop
        m0 = m
        for gi in range(kp[3, b], kp[3, b + 1]):
            if k.mn_isign[gi - k.mn_lo] > 0:
                glob[m] = gi
                m += 1
        while (m - m0) % pad:
            glob[m] = -1
            m += 1
        n_plus = m - m0
        for gi in range(kp[3, b], kp[3, b + 1]):
            if k.mn_isign[gi - k.mn_lo] <= 0:
                glob[m] = gi
                m += 1
        while (m - m0 - n_plus) % pad:
            glob[m] = -1
            m += 1
        sizes[3] = m - m0
        nn = m
        for i in range(nn):
            if glob[i] >= 0:
                g2l[glob[i]] = i
        for i in range(sizes[0]):
            a[i] = k.a_in[glob[i]]
        for i in range(sizes[0], sizes[0] + sizes[1]):
            a[i] = k.a_d[glob[i]]
        g_lo, g_hi = k.fg_ptr[b], k.fg_ptr[b + 1]
        h_lo, h_hi = k.h_ptr[b], k.h_ptr[b + 1]
        for jj in range(h_lo, h_hi):
            hmap[k.h_list[jj]] = jj - h_lo
        ns = k.src_ptr[b + 1] - k.src_ptr[b]
        qn = 0
        for jj in range(ns):
            i = k.src[k.src_ptr[b] + jj]
            ssrc[jj] = g2l[i]
            optr[jj] = qn
            for qq in range(k.out_ptr[i], k.out_ptr[i + 1]):
                q = k.out_syn[qq]
                spost[qn] = g2l[k.syn_post[q]]
                sW[qn] = k.syn_W[q]
                sfg[qn] = k.syn_fg[q] - g_lo if k.syn_fg[q] >= 0 else -1
                sh[qn] = hmap[k.syn_h[q]] if k.syn_h[q] >= 0 else -1
                qn += 1
        optr[ns] = qn
        for g in range(g_lo, g_hi):
            fpre[g - g_lo] = g2l[k.fg_pre[g]]
            fd[g - g_lo] = k.fg_dfac[g]
            fU[g - g_lo] = k.fg_Ufac[g]
            fm[g - g_lo] = k.fg_fmax[g]
            f[g - g_lo] = k.fg_init[g]
        for jj in range(h_lo, h_hi):
            hsrc[jj - h_lo] = g2l[k.psi_src[k.h_list[jj]]]
            h[jj - h_lo] = 0.0
        for i in range(nn):
            u[i] = 0.0
            v[i] = 0.0
            isyn[i] = 0.0
            s[i] = False
        bound = kbest[-1] * (1.0 + PRUNE_MARGIN) if keep > 0 else np.inf
        done[b], sums[b] = _controller_c(
                      td[rows[b]], theta0[b], sizes, k.kind_table, a[:nn], n_plus, optr[:ns + 1],
                      spost[:qn], sW[:qn], sfg[:qn], sh[:qn], ssrc[:ns], fpre[:g_hi - g_lo], fd[:g_hi - g_lo],
                      fU[:g_hi - g_lo], fm[:g_hi - g_lo], f[:g_hi - g_lo], hsrc[:h_hi - h_lo], h[:h_hi - h_lo],
                      k.d_PSI, k.U_PSI, k.g_max, k.jstep[b], u[:nn], v[:nn], isyn[:nn], s[:nn], touched,
                      theta[b], spk, glob[:nn], want_spikes, ref, bound)
        if done[b] < n_steps:
            theta[b, done[b]:] = np.nan
        elif keep > 0:
            _insert_c(kbest, sums[b])
    return theta, spk, sums, done




_compiled = numba.njit(cache=True, fastmath=False, nogil=True)(_loop)


def is_compiled() -> bool:
    """Whether the loop is compiled (or loaded from numba's cache) in this process.

    Examples
    --------
    >>> ensure_compiled()
    >>> is_compiled()
    True
    """
    return bool(_compiled.signatures)


def ensure_compiled() -> None:
    """Compile (or load from the on-disk cache) the loop now, on a one-controller batch.

    Examples
    --------
    >>> ensure_compiled()  # compiles, or loads numba's cache, once per process
    >>> ensure_compiled(), is_compiled()  # then does nothing
    (None, True)
    """
    if is_compiled():
        return
    from snnctl.lang import genome_to_word
    from snnctl.network import word_to_graph
    from snnctl.sim.reference import compile_batch

    net = compile_batch([word_to_graph(genome_to_word([1, 1, 1, 1, 1, 1, 1]))])
    simulate_compiled(net, np.zeros((1, 2)), spikes=False)


def simulate_compiled(net: Any, theta_d: Any, *, theta0: Any = None, spikes: bool = True) -> dict[str, Any]:
    """Run ``net`` (a :class:`~snnctl.sim.reference.Batch`) like :func:`snnctl.sim.reference.simulate`.

    Returns the same dict (``theta`` (B, n_steps), ``spikes`` (n_steps, N) or ``None``); records no state.

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> from snnctl.sim import reference
    >>> net = reference.compile_batch([genome_graph([0, 0, 0, 0, 0, n, n]) for n in (1, 5)])
    >>> out = simulate_compiled(net, np.full(50, 0.5), theta0=0.0)
    >>> out["theta"][:, -1].round(4).tolist(), out["spikes"].shape
    ([0.0094, 0.0276], (50, 16))
    >>> spec = reference.simulate(net, np.full((2, 50), 0.5), theta0=0.0, engine="numpy")
    >>> bool(np.array_equal(out["theta"], spec["theta"]) and np.array_equal(out["spikes"], spec["spikes"]))
    True
    """
    td, rows, th0 = _inputs(theta_d, net.n_ctrl, theta0)
    theta, spk, _, _ = _compiled(td, rows, th0, net.kernel, bool(spikes), _NO_REF, 0, _NO_REF)
    return {"theta": theta, "spikes": spk if spikes else None}


_NO_REF = np.zeros(0)


def _inputs(theta_d: Any, n_ctrl: int, theta0: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The loop's inputs: the drive's rows, each controller's row index, and θ0 (default: its first desired
    angle). One row for every controller ((n_steps,), or a broadcast view) is read, not copied B times.

    The shapes are checked here because the compiled loop does not check its indices: a drive with fewer rows
    than controllers would be read past its end."""
    from snnctl.sim.inputs import check_theta0

    theta_d = np.asarray(theta_d, dtype=np.float64)
    if theta_d.ndim not in (1, 2) or theta_d.shape[-1] < 1 or (theta_d.ndim == 2 and theta_d.shape[0] != n_ctrl):
        from snnctl.errors import SimulationInputError

        raise SimulationInputError(f"theta_d has shape {theta_d.shape}: allowed (n_steps,) or ({n_ctrl}, n_steps) "
                                   f"for {n_ctrl} controller(s), n_steps >= 1")
    if theta0 is not None:
        theta0 = check_theta0(theta0, n_ctrl)
    if theta_d.ndim == 1 or (n_ctrl > 1 and theta_d.strides[0] == 0):
        td, rows = np.ascontiguousarray(theta_d.reshape(-1, theta_d.shape[-1])[:1]), np.zeros(n_ctrl, dtype=np.int64)
    else:
        td, rows = np.ascontiguousarray(theta_d), np.arange(n_ctrl, dtype=np.int64)
    th0 = np.array(np.broadcast_to(np.asarray(td[rows, 0] if theta0 is None else theta0, dtype=np.float64),
                                   (n_ctrl,)))
    return td, rows, th0


def simulate_pruned(net: Any, theta_d: Any, reference: Any, *, keep: int, best: Any = (), theta0: Any = None
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run ``net`` like :func:`simulate_compiled`, cutting every run that cannot be among the ``keep`` closest.

    Each controller's run sums ``|θ[n] - reference[n]|`` as it goes; it stops as soon as the sum exceeds the
    ``keep``-th smallest whole-run sum known — of ``best`` (sums of earlier runs, e.g. an earlier generation's)
    and of this batch's controllers before it — by more than :data:`PRUNE_MARGIN`. The θ of a run that was
    not cut is bit for bit :func:`simulate_compiled`'s; a cut run's θ is NaN from the step after the cut.

    Returns ``(theta (B, n_steps), sums (B,), steps (B,))``: a run with ``steps == n_steps`` is whole (its sum
    is the sequential sum of its distances); a cut run's sum is a lower bound of its whole-run sum.

    Examples
    --------
    >>> from snnctl.lang import genome_to_word
    >>> from snnctl.network import word_to_graph
    >>> from snnctl.sim.reference import compile_batch
    >>> net = compile_batch([word_to_graph(genome_to_word([0, 0, 0, 0, 0, n, n])) for n in (1, 50, 5)])
    >>> ref = np.linspace(0.0, 0.3, 500)
    >>> theta, sums, steps = simulate_pruned(net, np.full(500, 0.3), ref, keep=1, theta0=0.0)
    >>> steps.tolist(), bool(np.isnan(theta[1, -1]))  # the second is cut once it is worse than the first
    ([500, 248, 500], True)
    >>> full = simulate_compiled(net, np.full((3, 500), 0.3), theta0=0.0, spikes=False)["theta"]
    >>> bool(np.array_equal(theta[[0, 2]], full[[0, 2]])), bool(sums[1] > sums[0])
    (True, True)
    """
    td, rows, th0 = _inputs(theta_d, net.n_ctrl, theta0)
    n_steps = td.shape[1]
    ref = np.ascontiguousarray(reference, dtype=np.float64)
    if ref.shape != (n_steps,) or int(keep) < 1:
        from snnctl.errors import ParameterError

        raise ParameterError(f"simulate_pruned: reference must have shape ({n_steps},) and keep >= 1; got "
                             f"{ref.shape} and {keep!r}")
    theta, _, sums, steps = _compiled(td, rows, th0, net.kernel, False, ref, int(keep),
                                      np.asarray(best, dtype=np.float64).reshape(-1))
    return theta, sums, steps
