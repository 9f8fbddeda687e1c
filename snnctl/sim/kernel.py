"""The compiled engine: :func:`snnctl.sim.reference.step`'s arithmetic as one numba loop over a whole run.

:func:`snnctl.sim.reference.step` (the specification) costs a few hundred microseconds of Python and NumPy
overhead per step; this module runs the very same operations, in the same order, per element and compiled.
numba does not reorder or contract floating-point operations unless asked to (``fastmath`` is off), so the
results are bit-identical to the specification and to Brian2: ``tests/sim/test_parity.py`` runs all three.
The loop reads the batch's :class:`~snnctl.sim.reference.KernelArrays`, built once by
:func:`snnctl.sim.reference.assemble`. Silent synapses are skipped: their terms are exactly zero in the
specification, so skipping them changes no value.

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

__all__ = ["simulate_compiled", "ensure_compiled", "is_compiled"]


def _loop(td: np.ndarray, theta0: np.ndarray, k: Any, want_spikes: bool) -> tuple[np.ndarray, np.ndarray]:
    n_steps, B = td.shape
    N = k.du.shape[0]
    S = k.syn_W.shape[0]
    H = k.psi_src.shape[0]
    n_en, n_dn, mn_lo = k.n_en, k.n_dn, k.mn_lo
    u = np.zeros(N)
    v = np.zeros(N)
    isyn = np.zeros(N)
    s = np.zeros(N, dtype=np.bool_)
    f = k.f_init.copy()
    h = np.zeros(H)
    th = theta0.copy()
    thp = theta0.copy()
    cnt = np.zeros(B)
    theta = np.empty((n_steps, B))
    spk = np.zeros((n_steps if want_spikes else 1, N), dtype=np.bool_)
    for n in range(n_steps):
        for b in range(B):
            theta[n, b] = th[b]
        # 1. neurons: u = u*d_u; u = u + isyn; u = u + I; v = v*d_v; v = v + u; spike; reset
        for i in range(N):
            x = u[i] * k.du[i]
            x = x + isyn[i]
            if i < n_en:
                c = k.en_ctrl[i]
                x = x + (td[n, c] - th[c]) * k.a_in[i]
            elif i < n_en + n_dn:
                c = k.dn_ctrl[i - n_en]
                x = x + (th[c] - thp[c]) * k.a_d[i]
            u[i] = x
            y = v[i] * k.dv[i]
            y = y + x
            fired = y >= k.vth[i]
            s[i] = fired
            v[i] = 0.0 if fired else y
        if want_spikes:
            for i in range(N):
                spk[n, i] = s[i]
        # 2. synapses: h = h*d_PSI + U_PSI*s_PSI; f; isyn(n+1) = sum of (W*f)*g over spiking synapses, in
        #    increasing presynaptic order per neuron (synapses are sorted by (post, pre))
        for j in range(H):
            hj = h[j] * k.d_PSI
            h[j] = hj + (k.U_PSI * 1.0 if s[k.psi_src[j]] else k.U_PSI * 0.0)
        for i in range(N):
            isyn[i] = 0.0
        for q in range(S):
            sp = s[k.syn_pre[q]]
            if k.syn_fac[q]:
                fq = f[q] * k.dfac[q]
                if sp:
                    fq = min(fq + k.Ufac[q], k.fmax[q])
                f[q] = fq
            if sp:
                wq = k.syn_W[q] * f[q] if k.has_f else k.syn_W[q]
                hq = k.syn_h[q]
                if hq >= 0:
                    wq = wq * max(k.g_max - h[hq], 0.0)
                isyn[k.syn_post[q]] += wq
        # 3. joint: count = Σ sign*s (exact integers); θ_prev = θ; θ = θ + Δ*count
        for b in range(B):
            cnt[b] = 0.0
        for i in range(mn_lo, N):
            if s[i]:
                cnt[k.mn_ctrl[i - mn_lo]] += k.mn_sign[i - mn_lo]
        for b in range(B):
            thp[b] = th[b]
            th[b] = th[b] + k.jstep[b] * cnt[b]
    return theta, spk


_compiled = numba.njit(cache=True, fastmath=False, nogil=True)(_loop)


def is_compiled() -> bool:
    """Whether the loop is compiled (or loaded from numba's cache) in this process."""
    return bool(_compiled.signatures)


def ensure_compiled() -> None:
    """Compile (or load from the on-disk cache) the loop now, on a one-controller batch."""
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
    """
    theta_d = np.asarray(theta_d, dtype=np.float64)
    B, n_steps = theta_d.shape
    td = np.ascontiguousarray(theta_d.T)
    th0 = np.array(np.broadcast_to(np.asarray(theta_d[:, 0] if theta0 is None else theta0, dtype=np.float64),
                                   (B,)))
    theta, spk = _compiled(td, th0, net.kernel, bool(spikes))
    return {"theta": np.ascontiguousarray(theta.T), "spikes": spk if spikes else None}
