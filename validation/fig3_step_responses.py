"""Fig. 3 (step responses of the three Fig. 2 controllers) and the calibration panels (b)-(e), plus the knee check.

Writes ``fig3_step_responses.png`` and ``fig3_step_responses.json`` into ``--out``:
(a) the three paper words on a 0.5-rad step; (b) facilitation vs none (initial
jerk); (c) range adaptation on small and large steps; (d) speed feedback vs
none (overshoot); (e) rise time against pool size; and (f) the best of the
1,568 genomes tracking the DeepMimic walk and run right knee from the
Algorithm 1 staircase, against a cubic spline through the same trigger points.

    python validation/fig3_step_responses.py [--out DIR (default validation/scratch)] [--no-knee]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

T0, N, AMP = 100, 1000, 0.5
CLIPS = ("walk", "run")


def _params():
    # Fig. 3 and the calibration properties (a)-(e) are those of the absolute calibration, the model of the
    # paper's search (docs/model.md); the range-normalised set's step responses are reported next to them
    from snnctl.sim import ABSOLUTE_PARAMS

    return ABSOLUTE_PARAMS


def _run(genomes, amp, params=None):
    from snnctl.network import genome_graph
    from snnctl.sim import simulate

    td = np.zeros(N)
    td[T0:] = amp
    return simulate([genome_graph(g) for g in genomes], td, theta0=0.0, params=params or _params())


def knee_case(name):
    """The right knee of a bundled clip: the package's Algorithm 1 task and the cubic spline through its triggers."""
    from dataclasses import replace

    from snnctl.motion import cubic, load_bundled
    from snnctl.search import make_task

    # Fig. 3 drives the knee with Algorithm 1's staircase, as the paper
    task = make_task(load_bundled(name), "RightKnee.z", params=_params(), drive="staircase", lead=0.0)
    task = replace(task, scale=1.0)  # absolute units, as the paper's search
    return {"task": task, "t": task.t, "truth": task.reference, "cubic": cubic(task.triggers, task.t),
            "stair": task.target, "trig_t": task.triggers.times, "trig_y": task.triggers.values}


def knee_search(case):
    from snnctl.lang import all_genomes
    from snnctl.motion.error import err_mean
    from snnctl.search import evaluate_genomes

    genomes = [tuple(g) for g in all_genomes()]
    err, th = evaluate_genomes(genomes, case["task"], params=_params())
    cubic_err = float(err_mean(case["truth"], case["cubic"]))
    i = int(np.argmin(err))
    return {"best_genome": list(genomes[i]), "best_err": float(err[i]), "cubic_err": cubic_err,
            "n_better_than_cubic": int(np.sum(err < cubic_err)), "theta": th[i]}


def main(argv=None):
    import params as P

    args = P.parse_args(__doc__.splitlines()[0], argv,
                        extra=lambda ap: ap.add_argument("--no-knee", action="store_true",
                                                         help="skip the 1,568-genome knee search"))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from snnctl.sim.metrics import initial_jerk, step_metrics

    res = {}
    t = np.arange(N) * 1e-3
    fig, axes = plt.subplots(3, 3, figsize=(15, 11))
    axes[2, 2].axis("off")  # eight panels on a 3x3 grid
    ax = axes.ravel()
    paper = [[0, 0, 0, 0, 0, 1, 1], [1, 0, 1, 1, 0, 15, 15], [1, 1, 1, 1, 1, 50, 50]]
    r = _run(paper, AMP)
    res["a_fig3"] = []
    ax[0].plot(t, r.theta_d[0], "k:", label="step")
    for g, th, lab in zip(paper, r.theta, ("B1 shortest", "B2 intermediate", "B3 longest")):
        m = step_metrics(th, amp=AMP, t0=T0)
        res["a_fig3"].append({"genome": g, **m})
        ax[0].plot(t, th, label=f"{lab} {g} ERR {m['err']:.3f}")
    ax[0].set_title("(a) Fig. 3: step responses of the Fig. 2 words")
    from snnctl.sim import DEFAULT_PARAMS

    rr = _run(paper, AMP, DEFAULT_PARAMS)
    res["a_fig3_range_units"] = [{"genome": g, **step_metrics(th, amp=AMP, t0=T0)} for g, th in zip(paper, rr.theta)]

    res["b_facilitation"] = []
    for n, style in ((20, "-"), (50, "--")):
        r = _run([[0, 0, 0, 0, 0, n, n], [0, 1, 1, 0, 0, n, n]], AMP)
        js = [initial_jerk(x, t0=T0) for x in r.theta]
        res["b_facilitation"].append({"pool": n, "jerk_static": js[0], "jerk_fac": js[1]})
        ax[1].plot(t[:400], r.theta[0][:400], style, color="tab:blue", label=f"static n={n} jerk {js[0]:.3g}")
        ax[1].plot(t[:400], r.theta[1][:400], style, color="tab:orange", label=f"fac n={n} jerk {js[1]:.3g}")
    ax[1].set_title("(b) facilitation: gradual onset (peak |d³θ/dt³|, rad/s³)")

    res["c_range_adaptation"] = []
    for amp in (0.1, 1.0):
        r = _run([[0, 0, 0, 0, 0, 50, 50], [0, 0, 0, 1, 1, 50, 50]], amp)
        ms = [step_metrics(x, amp=amp, t0=T0) for x in r.theta]
        res["c_range_adaptation"].append({"amp": amp, "plain": ms[0], "psi": ms[1]})
        ax[2].plot(t[:500], r.theta[0][:500] / amp, color="tab:blue", ls="-" if amp < 1 else "--",
                   label=f"no psi, step {amp}: overshoot {ms[0]['overshoot']:.3f}")
        ax[2].plot(t[:500], r.theta[1][:500] / amp, color="tab:green", ls="-" if amp < 1 else "--",
                   label=f"psi, step {amp}: overshoot {ms[1]['overshoot']:.3f}")
    ax[2].set_title("(c) range adaptation (n=50), θ/amplitude")

    r = _run([[0, 0, 0, 0, 0, 50, 50], [1, 0, 0, 0, 0, 50, 50]], AMP)
    ms = [step_metrics(x, amp=AMP, t0=T0) for x in r.theta]
    res["d_speed"] = {"plain": ms[0], "dN": ms[1]}
    ax[3].plot(t[:400], r.theta[0][:400], label=f"no dN: overshoot {ms[0]['overshoot']:.4f}")
    ax[3].plot(t[:400], r.theta[1][:400], label=f"dN: overshoot {ms[1]['overshoot']:.4f}")
    ax[3].set_title("(d) speed feedback (n=50)")

    sizes = (1, 5, 10, 15, 20, 35, 50)
    r = _run([[0, 0, 0, 0, 0, n, n] for n in sizes], AMP)
    ms = [step_metrics(x, amp=AMP, t0=T0) for x in r.theta]
    speed = [float(np.max(np.convolve(np.diff(x), np.ones(10) / 10, "valid")) / 1e-3) for x in r.theta]
    res["e_pool"] = [{"pool": n, "t90_s": m["t90"], "rise_time_s": m["rise_time"], "peak_speed_rad_s": v}
                     for n, m, v in zip(sizes, ms, speed)]
    for n, th in zip(sizes, r.theta):
        ax[4].plot(t, th, label=f"n={n}")
    ax[4].set_title("(e) pool size: step responses")
    ax[5].plot(sizes, [m["t90"] for m in ms], "o-", label="t90 (s)")
    ax5 = ax[5].twinx()
    ax5.plot(sizes, speed, "s--", color="tab:red", label="peak speed (rad/s)")
    ax5.set_ylabel("peak speed (rad/s)")
    ax[5].set_ylabel("t90 (s)")
    h1, l1 = ax[5].get_legend_handles_labels()
    h2, l2 = ax5.get_legend_handles_labels()
    ax[5].legend(h1 + h2, l1 + l2, loc="center right", fontsize=7)
    ax[5].set_xlabel("MN pool size")
    ax[5].set_title("(e) time to 90 % and peak speed vs pool")

    if not args.no_knee:
        res["knee"] = {}
        for k, name in enumerate(CLIPS):
            case = knee_case(name)
            ks = knee_search(case)
            th = ks.pop("theta")
            res["knee"][name] = ks
            a = ax[6 + k]
            a.plot(case["t"], case["truth"], "k", label="DeepMimic right knee")
            a.plot(case["t"], case["stair"], color="goldenrod", label="Algorithm 1 target")
            a.plot(case["trig_t"], case["trig_y"], "o", color="red")
            a.plot(case["t"], case["cubic"], "b--", label=f"cubic spline ERR {ks['cubic_err']:.4f}")
            a.plot(case["t"], th, "tab:red", label=f"SNN {ks['best_genome']} ERR {ks['best_err']:.4f}")
            a.set_title(f"(f) {name} knee: best of 1,568 genomes vs cubic")
            print(f"{name} knee: best SNN {ks['best_genome']} ERR {ks['best_err']:.4f} vs cubic "
                  f"{ks['cubic_err']:.4f} ({ks['n_better_than_cubic']} genomes beat cubic)")
    ax[8 if args.no_knee else 8].axis("off") if args.no_knee else None
    # legends where the curves are not
    where = {0: dict(loc="center right"), 1: dict(loc="lower right"), 2: dict(loc="lower right"),
             3: dict(loc="lower right"), 4: dict(loc="center right", bbox_to_anchor=(1.0, 0.52), ncol=2),
             }
    for k, a in enumerate(ax[:8]):
        if k == 5 or not a.has_data():
            continue
        if k < 6:
            a.legend(fontsize=7, **where.get(k, {}))
        a.set_xlabel("time (s)")
        a.set_ylabel("θ / step amplitude" if k == 2 else "θ (rad)")
    if not args.no_knee:  # the knee panels' legends go to the empty ninth panel, clear of the curves
        for k, (y, name) in enumerate(((1.0, "walk"), (0.48, "run"))):
            h, lab = ax[6 + k].get_legend_handles_labels()
            leg = ax[8].legend(h, lab, loc="upper left", bbox_to_anchor=(0.0, y), fontsize=8,
                               title=f"(f) {name} knee", title_fontsize=8, alignment="left")
            ax[8].add_artist(leg)
    fig.tight_layout()
    from dataclasses import asdict

    from snnctl.sim import ABSOLUTE_PARAMS

    res["model_params"] = asdict(ABSOLUTE_PARAMS)
    P.save_results(args.out, "fig3_step_responses", fig, res, args)
    print(json.dumps({k: v for k, v in res.items() if k not in ("knee", "model_params")}, default=float)[:1500])
    print(f"wrote {Path(args.out) / 'fig3_step_responses.png'} and .json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
