"""A compiled (numba) loop of the reference simulator: the same operations, in the same order, per element.

:func:`snnctl.sim.reference.simulate` is written with NumPy array operations, one call per equation and step;
on a generation of 180 controllers that is a few hundred microseconds per step of Python and NumPy overhead.
This module runs the very same arithmetic of the reference's step order (see its docstring) as one compiled
loop over steps, neurons and synapses. numba does not reorder or contract floating-point operations unless
asked to (``fastmath`` is off), so results are bit-identical to the NumPy loop and to Brian2 — the parity tests
run all three. It is used by the reference backend when numba is installed (``engine="auto"``).
"""

from __future__ import annotations

import os

import numpy as np

__all__ = ["available", "simulate_compiled"]

# One compiled loop per machine: numba's cache goes to the user's cache folder (unless NUMBA_CACHE_DIR says
# otherwise), so every worker process and every installation of this version loads it instead of compiling.
os.environ.setdefault("NUMBA_CACHE_DIR", os.path.join(os.environ.get("XDG_CACHE_HOME") or
                                                      os.path.join(os.path.expanduser("~"), ".cache"),
                                                      "snnctl", "numba"))

try:  # numba is a declared dependency; the NumPy loop remains the fallback and the specification
    import numba
except ImportError:  # pragma: no cover
    numba = None


def available():
    """Whether the compiled loop can run here."""
    return numba is not None


def _loop(td, theta0, du, dv, vth, a_in, a_d, n_en, n_dn, en_ctrl, dn_ctrl, mn_lo, mn_ctrl, mn_sign,
          syn_pre, syn_post, syn_W, syn_fac, dfac, Ufac, fmax, f_init, has_f, psi_src, gsyn_h_of_syn, d_PSI,
          U_PSI, g_max, jstep, want_spikes):
    n_steps, B = td.shape
    N = du.shape[0]
    S = syn_W.shape[0]
    H = psi_src.shape[0]
    u = np.zeros(N)
    v = np.zeros(N)
    isyn = np.zeros(N)
    s = np.zeros(N, dtype=np.bool_)
    f = f_init.copy()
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
            x = u[i] * du[i]
            x = x + isyn[i]
            if i < n_en:
                c = en_ctrl[i]
                x = x + (td[n, c] - th[c]) * a_in[i]
            elif i < n_en + n_dn:
                c = dn_ctrl[i - n_en]
                x = x + (th[c] - thp[c]) * a_d[i]
            u[i] = x
            y = v[i] * dv[i]
            y = y + x
            fired = y >= vth[i]
            s[i] = fired
            v[i] = 0.0 if fired else y
        if want_spikes:
            for i in range(N):
                spk[n, i] = s[i]
        # 2. synapses: h = h*d_PSI + U_PSI*s_PSI; f; isyn(n+1) = sum of (W*f)*g over spiking synapses, in
        #    increasing presynaptic order per neuron (synapses are sorted by (post, pre)). Silent synapses add
        #    exactly zero in the NumPy loop, so skipping them changes no value.
        for j in range(H):
            hj = h[j] * d_PSI
            h[j] = hj + (U_PSI * 1.0 if s[psi_src[j]] else U_PSI * 0.0)
        for i in range(N):
            isyn[i] = 0.0
        for k in range(S):
            sp = s[syn_pre[k]]
            if syn_fac[k]:
                fk = f[k] * dfac[k]
                if sp:
                    fk = min(fk + Ufac[k], fmax[k])
                f[k] = fk
            if sp:
                wk = syn_W[k] * f[k] if has_f else syn_W[k]
                hk = gsyn_h_of_syn[k]
                if hk >= 0:
                    wk = wk * max(g_max - h[hk], 0.0)
                isyn[syn_post[k]] += wk
        # 3. joint
        for b in range(B):
            cnt[b] = 0.0
        for i in range(mn_lo, N):
            if s[i]:
                cnt[mn_ctrl[i - mn_lo]] += mn_sign[i - mn_lo]
        for b in range(B):
            thp[b] = th[b]
            th[b] = th[b] + jstep * cnt[b]
    return theta, spk


_compiled = numba.njit(cache=True, fastmath=False, nogil=True)(_loop) if numba is not None else None


def simulate_compiled(net, theta_d, *, theta0=None, spikes=True):
    """Run ``net`` (a :class:`~snnctl.sim.reference.Batch`) like :func:`snnctl.sim.reference.simulate`.

    Returns the same dict (``theta`` (B, n_steps), ``spikes`` (n_steps, N) or ``None``); records no state.
    """
    theta_d = np.asarray(theta_d, dtype=np.float64)
    B, n_steps = theta_d.shape
    td = np.ascontiguousarray(theta_d.T)
    th0 = np.array(np.broadcast_to(np.asarray(theta_d[:, 0] if theta0 is None else theta0, dtype=np.float64),
                                   (B,)))
    S = len(net.syn_W)
    syn_h = np.full(S, -1, dtype=np.int64)
    syn_h[net.gsyn] = net.gsyn_h
    mn_ctrl = np.ascontiguousarray(net.ctrl[net.mn_lo:])
    theta, spk = _compiled(td, th0, net.du, net.dv, net.vth, net.a_in, net.a_d, net.n_en, net.n_dn,
                           net.en_ctrl, net.dn_ctrl, net.mn_lo, mn_ctrl, net.mn_sign, net.syn_pre, net.syn_post,
                           net.syn_W, net.syn_fac, net.dfac, net.Ufac, net.fmax, net.f_init,
                           bool(np.any(net.syn_fac)),
                           net.psi_src, syn_h, float(net.d_PSI), float(net.U_PSI), float(net.g_max),
                           float(net.joint_step), bool(spikes))
    return {"theta": np.ascontiguousarray(theta.T), "spikes": spk if spikes else None}
