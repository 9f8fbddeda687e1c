"""One DOF's paper search on 1 s of walk: the compiled loop against the loop it replaced, and its limit.

Measured side by side in one run, on the first 1 s of the bundled walk, every moving DOF, as
``validation/timings.py`` measures "training per DOF" (Algorithm 2, ``search="paper"``, ε = 0.08, at most 270
genomes, reference backend, one untimed warm-up fit of the first DOF, then every DOF in turn):

* **after**: the engine as it is (:mod:`snnctl.sim.kernel`: one controller at a time, event-driven synapses,
  one facilitation per presynaptic neuron, a vectorised MN update that stores spikes only when they are read;
  :func:`snnctl.search.evaluate.candidate_batch` assembles a generation once) and the search as it is: the
  paper search prunes (``Execution(prune=...)``: a candidate's run stops once its summed distance shows it cannot
  rank among the parents and the next 8 genomes, with the same result);
* **before (baseline)**: the loop it replaced, kept below as :func:`baseline_loop` (every controller at each
  step, every synapse at each step), with one :func:`~snnctl.sim.reference.assemble` per generation — plugged
  into the same search without pruning (every candidate on the whole clip, as before), for the same DOFs,
  interleaved DOF by DOF with *after*; both must find the same genome with the same error.

For every DOF: the wall time of ``fit_dof`` (median over ``--repeats`` rounds; round 1 is the one
``timings.py`` reports: candidates met for the first time compile their graphs there) and where it goes
(the compiled loop, graph building, assembling, the error, the rest). Then the loop alone on the batch of one
270-genome search's candidates (whole runs, and the share of candidate-steps pruning leaves in that search):
time per candidate-step against an estimate of the arithmetic and memory limit
from the operations and bytes one candidate-step needs (counted on that batch, with its spike rates), and
against the same MN update run alone on data in the L1 cache (a measured floor).

Target (the project's): median ≤ 20 ms per DOF on one core.

Run: ``python validation/bench_kernel.py [--out DIR] [--quick] [--repeats N]``
"""

from __future__ import annotations

import contextlib
import importlib
import time
from pathlib import Path

import numba
import numpy as np

import params as P
from snnctl.motion import load_bundled
from snnctl.search import Execution, SearchSettings, fit_dof, make_task
from snnctl.search.task import with_drive
from snnctl.sim import ABSOLUTE_PARAMS, kernel
from snnctl.sim.reference import NEURON_KINDS, assemble

_mn_update = kernel._mn_update_c  # the loop's own MN update
ev = importlib.import_module("snnctl.search.evaluate")  # the module (the package exports a function of that name)

NAME = "bench_kernel"
TARGET_MS = 20.0


# -- the baseline: the loop before the compiled engine, verbatim ------------------------------------------------------
def _baseline_loop(td, theta0, k, want_spikes):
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
        for b in range(B):
            cnt[b] = 0.0
        for i in range(mn_lo, N):
            if s[i]:
                cnt[k.mn_ctrl[i - mn_lo]] += k.mn_sign[i - mn_lo]
        for b in range(B):
            thp[b] = th[b]
            th[b] = th[b] + k.jstep[b] * cnt[b]
    return theta, spk


baseline_loop = numba.njit(fastmath=False, nogil=True)(_baseline_loop)


def baseline_simulate(net, theta_d, *, theta0=None, spikes=True):
    """``kernel.simulate_compiled`` as it was: the step-major loop over the transposed input."""
    theta_d = np.asarray(theta_d, dtype=np.float64)
    B, n_steps = theta_d.shape
    td = np.ascontiguousarray(theta_d.T)
    th0 = np.array(np.broadcast_to(np.asarray(theta_d[:, 0] if theta0 is None else theta0, dtype=np.float64), (B,)))
    theta, spk = baseline_loop(td, th0, net.kernel, bool(spikes))
    return {"theta": np.ascontiguousarray(theta.T), "spikes": spk if spikes else None}


# -- timers around the parts of an evaluation -----------------------------------------------------------------
PARTS = ("loop", "simulate_other", "templates", "assemble", "error")


class Timers:
    def __init__(self):
        self.t = dict.fromkeys(PARTS, 0.0)

    def wrap(self, part, fn):
        def timed(*a, **kw):
            t0 = time.perf_counter()
            try:
                return fn(*a, **kw)
            finally:
                self.t[part] += time.perf_counter() - t0

        return timed

    def take(self):
        out, self.t = self.t, dict.fromkeys(PARTS, 0.0)
        return out


@contextlib.contextmanager
def engine(name, timers):
    """Plug ``name`` ("after" or "before") into the search, with ``timers`` around its parts."""
    saved = {"kernel._compiled": kernel._compiled, "kernel.simulate_compiled": kernel.simulate_compiled,
             "ev.candidate_template": ev.candidate_template, "ev.assemble": ev.assemble,
             "ev.SEARCH_ERROR": ev.SEARCH_ERROR, "ev.candidate_batch": ev.candidate_batch, "ev.simulate": ev.simulate}
    ev.candidate_template = timers.wrap("templates", saved["ev.candidate_template"])
    ev.assemble = timers.wrap("assemble", saved["ev.assemble"])
    ev.SEARCH_ERROR = timers.wrap("error", saved["ev.SEARCH_ERROR"])

    def around_loop(fn):  # a whole simulate() call (or the pruned one) less the loop's share inside it
        def timed(*a, **kw):
            t0 = time.perf_counter()
            loop0 = timers.t["loop"]
            try:
                return fn(*a, **kw)
            finally:
                timers.t["simulate_other"] += time.perf_counter() - t0 - (timers.t["loop"] - loop0)

        return timed

    ev.simulate = around_loop(saved["ev.simulate"])
    saved["kernel.simulate_pruned"] = kernel.simulate_pruned
    kernel.simulate_pruned = around_loop(saved["kernel.simulate_pruned"])
    if name == "after":
        kernel._compiled = timers.wrap("loop", saved["kernel._compiled"])
    else:
        global baseline_loop
        plain = baseline_loop
        baseline_loop = timers.wrap("loop", plain)
        kernel.simulate_compiled = baseline_simulate

        def uncached_batch(keys):  # one assemble per generation, as before
            return ev.assemble([ev.candidate_template(*k) for k in keys], keys[0][-1])

        ev.candidate_batch = uncached_batch
    try:
        yield
    finally:
        kernel._compiled = saved["kernel._compiled"]
        kernel.simulate_compiled = saved["kernel.simulate_compiled"]
        kernel.simulate_pruned = saved["kernel.simulate_pruned"]
        ev.candidate_template = saved["ev.candidate_template"]
        ev.assemble = saved["ev.assemble"]
        ev.SEARCH_ERROR = saved["ev.SEARCH_ERROR"]
        ev.candidate_batch = saved["ev.candidate_batch"]
        ev.simulate = saved["ev.simulate"]
        if name != "after":
            baseline_loop = plain


# -- counting one candidate-step ------------------------------------------------------------------------------
def counts_per_candidate_step(net, spikes):
    """Neurons, synapses, operations and bytes of one candidate-step (means over the batch and the run)."""
    k = net.kernel
    B = net.n_ctrl
    kinds = {kname: int(np.sum(net.kind == i)) / B for i, kname in enumerate(NEURON_KINDS)}
    rate = {kname: float(spikes[:, net.kind == i].mean()) if np.any(net.kind == i) else 0.0
            for i, kname in enumerate(NEURON_KINDS)}
    S = len(k.syn_W) / B
    G = len(k.fg_pre) / B
    H = len(k.psi_src) / B
    n_src = len(k.src) / B
    pre_rate = float(spikes[:, k.syn_pre].mean()) if len(k.syn_pre) else 0.0
    active = S * pre_rate  # synapses whose presynaptic neuron spiked, per candidate-step
    fac_rate = float(spikes[:, k.fg_pre].mean()) if len(k.fg_pre) else 0.0
    psi_frac = float(np.mean(k.syn_h >= 0)) if len(k.syn_h) else 0.0
    fac_frac = float(np.mean(k.syn_fg >= 0)) if len(k.syn_fg) else 0.0
    e, d, p, m = (kinds[x] for x in NEURON_KINDS)
    # the loop's MN lanes: each controller's + and - pools padded to whole vector iterations
    plus = np.bincount(k.mn_ctrl[k.mn_isign > 0], minlength=B)
    minus = np.bincount(k.mn_ctrl[k.mn_isign <= 0], minlength=B)
    lanes = float(np.mean(-(-plus // kernel.PAD) * kernel.PAD + -(-minus // kernel.PAD) * kernel.PAD))
    # floating-point operations (multiply, add/subtract, compare, min/max), as in the loop
    flops = {
        "eN": 7 * e, "dN": 7 * d, "PSI": 5 * p, "MN": 5 * m,
        "drive_and_joint": 4.0,  # e = θd - θ, dθ = θ - θprev, θ + Δ*count
        "h": 2 * H, "facilitation": G * (1 + 2 * fac_rate),
        "active_synapses": active * (1 + fac_frac + 3 * psi_frac),
    }
    # bytes loaded and stored (8 per float64/int64, 1 per bool); all of it in the L1 cache
    nbytes = {
        "eN_dN_PSI": 73 * (e + d) + 65 * p,  # u, d_u, isyn, a, v, d_v, v_th loaded; u, s, v stored
        "MN": 40 * m,  # u, isyn, v loaded, u, v stored (and s when the spikes are recorded)
        "h": 17 * H, "facilitation": 33 * G, "sources": 9 * n_src,
        "active_synapses": 64 * active,  # post, W, group, h index, f, isyn (load, store), where it added
    }
    return {"neurons": kinds, "neurons_total": float(sum(kinds.values())), "mn_lanes": lanes, "synapses": S,
            "facilitation_groups": G, "psi_pairs": H, "presynaptic_neurons": n_src, "spike_rate": rate,
            "active_synapses": active, "flops": flops, "flops_total": float(sum(flops.values())),
            "bytes": nbytes, "bytes_total": float(sum(nbytes.values()))}


def _cpu_mhz():
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("cpu MHz"):
                return float(line.split(":", 1)[1])
    except (OSError, ValueError):
        pass
    return None


def limit_estimate(c, mhz):
    """Cycles (and ns) one candidate-step needs at best on one AVX2 core (the model of this machine's Zen 3).

    Vector part (the MNs of the padded pools, 4 doubles a vector): 2 multiplies, 2 adds, a compare, a select
    and the count's integer subtract per vector on 4 pipes; 3 loads (2 a cycle) and 2 stores (u, v: one 256-bit
    store a cycle; the spikes are stored only when recorded). Scalar part (eN, dN, PSI, facilitation,
    inhibition, the active synapses): 2 operations and 2 memory accesses a cycle. The estimate is the sum of the
    two parts' bounds; it leaves out the chain of dependent operations from one step to the next and branch
    mispredictions.
    """
    m = c["mn_lanes"]  # the vector loop runs over the padded pools
    mn_fp = (m / 4) * 7 / 4
    mn_mem = (m / 4) * max(3 / 2, 2 / 1)
    scalar_ops = c["flops_total"] - c["flops"]["MN"]
    scalar_bytes = c["bytes_total"] - c["bytes"]["MN"]
    scalar = max(scalar_ops / 2, scalar_bytes / 8 / 2)
    cycles = max(mn_fp, mn_mem) + scalar
    ghz = (mhz or 2400.0) / 1e3
    return {"cycles": cycles, "ns": cycles / ghz, "ghz_assumed": ghz,
            "parts_cycles": {"MN_vector_fp": mn_fp, "MN_vector_memory": mn_mem, "scalar": scalar}}


def _mn_alone(u, v, isyn, s, du, dv, vth, reps):
    n = 0
    for _ in range(reps):
        n += _mn_update(u, v, isyn, s, du, dv, vth, False)
    return n


_mn_alone_c = numba.njit(fastmath=False, nogil=True)(_mn_alone)


def measured_mn_floor(reps, params):
    """ns per MN lane when the loop's MN update runs alone on L1-resident data (no step, no synapses)."""
    n = 48  # a pool's worth of lanes (not tied to the padding: too few lanes would time the loop's latency)
    rng = np.random.default_rng(0)
    u, v, isyn = rng.uniform(0, 0.1, n), rng.uniform(0, 0.1, n), np.zeros(n)
    s = np.zeros(n, dtype=np.bool_)
    pm = params.neuron("MN")
    _mn_alone_c(u, v, isyn, s, pm[0], pm[1], pm[2], 1)
    ts = []
    for _ in range(5):
        t0 = time.perf_counter()
        _mn_alone_c(u, v, isyn, s, pm[0], pm[1], pm[2], reps)
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)) / (reps * n) * 1e9


def main(argv=None):
    def extra(p):
        p.add_argument("--repeats", type=int, default=3, help="rounds over the DOFs (default 3)")

    args = P.parse_args(__doc__.splitlines()[0], argv, extra)
    reps = 1 if args.quick else max(1, args.repeats)
    clip = P.crop(load_bundled("walk"), 1.0)
    dofs = P.moving_dofs(clip, P.clip_dofs("walk", args.quick))
    tasks = {d: make_task(clip, d) for d in dofs}
    paper = SearchSettings.preset("paper", eps=P.EPS, limit=P.LIMIT)
    opts = dict(seed=P.SEED)
    # the old search simulated every candidate whole
    engine_opts = {"after": opts, "before": dict(opts, execution=Execution(prune=False, progress=False))}
    print(f"{NAME}: {len(dofs)} DOFs of the first {clip.duration:.2f} s of walk, {reps} round(s)")

    timers = Timers()
    kernel.ensure_compiled()
    ev.candidate_template.cache_clear()
    ev.candidate_batch.cache_clear()
    for name in ("after", "before"):  # warm-up (as timings.py): compiles the loops, builds the first graphs
        with engine(name, timers):
            fit_dof(tasks[dofs[0]], paper, **engine_opts[name])
    timers.take()
    runs = {name: {d: [] for d in dofs} for name in ("after", "before")}
    parts = {name: {d: None for d in dofs} for name in ("after", "before")}
    found = {name: {} for name in ("after", "before")}
    for r in range(reps):
        for d in dofs:
            # round 1: "after" first, so it pays for every graph built for the first time (as in timings.py);
            # later rounds alternate which engine goes first
            for name in ("after", "before") if (r + dofs.index(d)) % 2 == 0 or r == 0 else ("before", "after"):
                with engine(name, timers):
                    t0 = time.perf_counter()
                    res = fit_dof(tasks[d], paper, **engine_opts[name])
                    dt = time.perf_counter() - t0
                split = timers.take()
                runs[name][d].append(dt)
                if r == 0:
                    split["other"] = dt - sum(split.values())
                    parts[name][d] = split
                    found[name][d] = {"genome": list(res.genome), "error": res.error, "n_evaluated": res.n_evaluated,
                                      "n_generations": res.n_generations}
    same = all(found["after"][d] == found["before"][d] for d in dofs)

    def summary(name):
        first = np.array([runs[name][d][0] for d in dofs])
        med = np.array([np.median(runs[name][d]) for d in dofs])
        split = {p: float(np.median([parts[name][d][p] for d in dofs])) for p in (*PARTS, "other")}
        share = {p: float(np.sum([parts[name][d][p] for d in dofs]) / first.sum()) for p in (*PARTS, "other")}
        return {"median_round1_s": float(np.median(first)), "median_s": float(np.median(med)),
                "q1_s": float(np.percentile(med, 25)), "q3_s": float(np.percentile(med, 75)),
                "per_dof_median_s": dict(zip(dofs, med.tolist())), "per_dof_round1_s": dict(zip(dofs, first.tolist())),
                "parts_median_s": split, "parts_share_round1": share}

    after, before = summary("after"), summary("before")
    ratio = before["median_s"] / after["median_s"]
    ratio1 = before["median_round1_s"] / after["median_round1_s"]

    # -- the loop alone: one 270-genome search's candidates as one batch ---------------------------------------
    big = max(dofs, key=lambda d: (found["after"][d]["n_evaluated"], -dofs.index(d)))
    task = with_drive(tasks[big], "staircase", 0.0)
    res = fit_dof(tasks[big], paper, **opts)
    tpls = [ev.candidate_template(g, P.SEED, 1.0, 1.0, 1.0, ABSOLUTE_PARAMS) for g, _ in res.trace]
    net = assemble(tpls, ABSOLUTE_PARAMS)
    B, n_steps = len(tpls), task.target.size
    td = np.ascontiguousarray(np.broadcast_to(task.target, (B, n_steps)))
    tdT = np.ascontiguousarray(td.T)
    th0 = np.full(B, float(task.reference[0]))
    rows = np.arange(B, dtype=np.int64)
    none = kernel._NO_REF  # no reference: whole runs
    new = kernel._compiled(td, rows, th0, net.kernel, True, none, 0, none)[:2]
    old = baseline_loop(tdT, th0, net.kernel, True)
    # the same candidates as the search meets them, pruned: the share of candidate-steps that still run
    _, _, steps = kernel.simulate_pruned(net, task.target, task.reference, keep=8, theta0=float(task.reference[0]))
    steps_share = float(steps.sum() / (len(steps) * task.target.size))
    loop_identical = bool(np.array_equal(new[0], old[0].T) and np.array_equal(new[1], old[1]))
    loop_t = {"after": [], "before": []}
    for _ in range(3 if args.quick else 9):
        for name, fn in (("after", lambda: kernel._compiled(td, rows, th0, net.kernel, False, none, 0, none)),
                         ("before", lambda: baseline_loop(tdT, th0, net.kernel, False))):
            t0 = time.perf_counter()
            fn()
            loop_t[name].append(time.perf_counter() - t0)
    cand_steps = B * n_steps
    ns = {name: float(np.median(v)) / cand_steps * 1e9 for name, v in loop_t.items()}
    c = counts_per_candidate_step(net, new[1])
    mhz = _cpu_mhz()
    lim = limit_estimate(c, mhz)
    floor_mn = measured_mn_floor(20000 if args.quick else 200000, ABSOLUTE_PARAMS)
    floor_ns = floor_mn * c["mn_lanes"]

    lines = [f"paper search per DOF, 1 s of walk ({len(dofs)} DOFs, {reps} round(s); both engines find the same "
             f"genomes: {same})",
             f"  after : median {after['median_s'] * 1e3:6.1f} ms (IQR {after['q1_s'] * 1e3:.1f}-"
             f"{after['q3_s'] * 1e3:.1f}), round 1 {after['median_round1_s'] * 1e3:.1f} ms",
             f"  before: median {before['median_s'] * 1e3:6.1f} ms (IQR {before['q1_s'] * 1e3:.1f}-"
             f"{before['q3_s'] * 1e3:.1f}), round 1 {before['median_round1_s'] * 1e3:.1f} ms",
             f"  ratio before/after: {ratio:.2f}x (round 1: {ratio1:.2f}x); target median <= {TARGET_MS:.0f} ms: "
             f"{'REACHED' if after['median_s'] * 1e3 <= TARGET_MS else 'not reached'}",
             "where a DOF's time goes (median over DOFs, round 1; share of the total):"]
    for name, sm in (("after", after), ("before", before)):
        lines.append(f"  {name:6s}: " + ", ".join(f"{p} {sm['parts_median_s'][p] * 1e3:.2f} ms "
                                                 f"({100 * sm['parts_share_round1'][p]:.0f}%)"
                                                 for p in (*PARTS, "other")))
    lines += [f"the loop alone on {B} candidates x {n_steps} steps ({big}'s search; identical: {loop_identical}):",
              f"  after {ns['after']:.1f} ns per candidate-step, before {ns['before']:.1f} ns "
              f"({ns['before'] / ns['after']:.2f}x); pruned as in the search, {100 * steps_share:.0f}% of its "
              "candidate-steps run",
              f"one candidate-step: {c['neurons_total']:.1f} neurons (" +
              ", ".join(f"{k} {v:.2f}" for k, v in c["neurons"].items()) + f"), {c['synapses']:.1f} synapses "
              f"({c['active_synapses']:.2f} active), {c['facilitation_groups']:.2f} facilitation groups, "
              f"{c['psi_pairs']:.2f} PSI pairs; spike rates " +
              ", ".join(f"{k} {v:.3f}" for k, v in c["spike_rate"].items()),
              f"  {c['flops_total']:.0f} flops and {c['bytes_total']:.0f} bytes (L1) per candidate-step",
              f"  limit estimate: {lim['cycles']:.0f} cycles = {lim['ns']:.1f} ns at {lim['ghz_assumed']:.2f} GHz "
              f"(measured {ns['after'] / lim['ns']:.1f}x that); the MN update alone on L1 data: "
              f"{floor_mn:.2f} ns per MN lane x {c['mn_lanes']:.1f} lanes (the padded pools) = {floor_ns:.1f} ns "
              "per candidate-step",
              f"  at the measured loop speed, a 270-genome search's loop is "
              f"{ns['after'] * 270 * n_steps / 1e6:.1f} ms; at the estimated limit "
              f"{lim['ns'] * 270 * n_steps / 1e6:.1f} ms"]
    table = "\n".join(lines)
    print(table)
    data = {"inputs": {"clip": clip.name, "duration_s": clip.duration, "dofs": dofs, "n_steps": n_steps,
                       "search": {**paper.to_dict(), **opts}, "repeats": reps, "loop_batch_dof": big,
                       "loop_batch_candidates": B},
            "search_per_dof": {"after": after, "before": before, "ratio_median": ratio, "ratio_round1": ratio1,
                               "same_results": same, "found": found["after"],
                               "target_ms": TARGET_MS, "reached": after["median_s"] * 1e3 <= TARGET_MS},
            "loop": {"ns_per_candidate_step": ns, "ratio": ns["before"] / ns["after"], "identical": loop_identical,
                     "times_s": loop_t, "pruned_steps_share": steps_share},
            "per_candidate_step": c, "limit_estimate": lim, "cpu_mhz": mhz,
            "mn_update_alone_ns_per_mn": floor_mn, "mn_update_alone_ns_per_candidate_step": floor_ns,
            "table": table}
    P.save_results(args.out, NAME, None, data, args)
    print(f"wrote {Path(args.out) / (NAME + '.json')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
