"""``snnctl simulate``: run one controller word on a desired-angle input and plot θ(t)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from snnctl.cli._common import (atomic_write_bytes, check_output, finite_float_arg, positive_float_arg, print_json,
                                read_text_arg, seed_arg)

__all__ = ["register"]


def register(sub):
    p = sub.add_parser("simulate", help="simulate a word file on an input (step, ramp, sine or CSV)")
    p.add_argument("file", metavar="WORD_FILE", help="word file, or - for standard input")
    p.add_argument("--input", default="step:0.5",
                   help="step:AMP[:T0], ramp:AMP[:T0[:T1]], sine:AMP:FREQ[:PHASE] or a CSV of time,angle "
                        "(radians, seconds; default step:0.5)")
    p.add_argument("--duration", type=positive_float_arg, default=None,
                   help="seconds to simulate (default 1.0, or the CSV's length)")
    p.add_argument("--backend", default="reference", help="reference (default), brian2 or brian2-cython")
    p.add_argument("--seed", type=seed_arg, default=0, help="seed of the motor weights W (default 0)")
    p.add_argument("--theta0", type=finite_float_arg, default=None, help="initial joint angle (default: the first θd)")
    p.add_argument("-o", "--output", default=None, help="PNG of θ(t), θd(t) and the spike raster")
    p.add_argument("--json", action="store_true", help="print the numbers as JSON")
    p.set_defaults(func=_run)


def _run(args):
    from snnctl.lang import parse_word
    from snnctl.network import word_to_graph
    from snnctl.sim import DEFAULT_PARAMS, simulate
    from snnctl.sim.inputs import input_from_spec, read_angle_csv

    spec = args.input
    is_csv = Path(spec).is_file()
    if args.output:
        check_output(args.output, inputs=([] if args.file == "-" else [args.file]) + ([spec] if is_csv else []))
    text, source = read_text_arg(args.file)
    word = parse_word(text, source=source)
    graph = word_to_graph(word, seed=args.seed)
    dt = DEFAULT_PARAMS.dt
    if args.duration is not None:  # refuse an over-long run before its input is allocated
        _check_size(graph, int(round(args.duration / dt)))
    if not is_csv:
        theta_d = input_from_spec(spec, duration=1.0 if args.duration is None else args.duration, dt=dt)
    else:
        theta_d = read_angle_csv(spec, duration=args.duration, dt=dt)
    res = simulate(graph, theta_d, backend=args.backend, theta0=args.theta0)
    theta = res.theta[0]
    rng = float(np.ptp(theta_d)) or 1.0
    summary = {
        "word": graph.graph.get("word"), "genome": graph.graph.get("genome"), "backend": args.backend,
        "input": spec, "seed": args.seed, "dt": dt, "n_steps": int(len(theta)),
        "err": float(np.mean(np.abs(theta - theta_d)) / rng),
        "theta_final": float(theta[-1]), "theta_d_final": float(theta_d[-1]),
        "spike_counts": {k: int(len(v)) for k, v in res.spikes[0].items()},
    }
    if args.output:
        atomic_write_bytes(args.output, _plot(res, theta_d, summary))
        summary["output"] = args.output
    if args.json:
        summary["t"] = res.t.tolist()
        summary["theta"] = theta.tolist()
        summary["theta_d"] = theta_d.tolist()
        print_json(summary)
    else:
        print(f"{args.backend}: {len(theta)} steps, ERR {summary['err']:.4f}, final θ {theta[-1]:.4f} rad "
              f"(θd {theta_d[-1]:.4f})" + (f"; wrote {args.output}" if args.output else ""))
    return 0


def _check_size(graph, n_steps):
    from snnctl.limits import MAX_RECORD_BYTES, MAX_STEPS, check_limit, record_bytes

    hint = "simulate a shorter --duration (docs/limits.md)"
    check_limit("time steps of the simulation", n_steps, MAX_STEPS, hint)
    n = graph.number_of_nodes() - 2
    check_limit(f"bytes recorded ({n_steps:,} steps x {n:,} neurons)", record_bytes(1, n_steps, n),
                MAX_RECORD_BYTES, hint)


def _plot(res, theta_d, summary):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    ax.plot(res.t, theta_d, color="goldenrod", label="θd (desired)")
    ax.plot(res.t, res.theta[0], color="tab:red", label="θ (controlled)")
    ax.set_ylabel("angle (rad)")
    ax.set_title(f"ERR {summary['err']:.4f} — {summary['backend']}", fontsize=9)
    ax.legend(loc="best", fontsize=8)
    ids = list(res.spikes[0])
    for k, nid in enumerate(ids):
        st = res.spikes[0][nid]
        ax2.plot(res.t[st], np.full(len(st), k), "|", ms=3, color="tab:blue" if nid.startswith("+") else "tab:green")
    ax2.set_yticks(range(len(ids)))
    ax2.set_yticklabels(ids if len(ids) <= 12 else [i if k % max(1, len(ids) // 12) == 0 else "" for k, i in
                                                     enumerate(ids)], fontsize=6)
    ax2.set_xlabel("time (s)")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()
