"""``snnctl simulate``: run one controller (a word file, or a fitted controller of a controller file) on a
desired-angle input and plot θ(t)."""

from __future__ import annotations

import argparse
import difflib
from pathlib import Path

import numpy as np

from snnctl._io import check_input_file, figure_bytes
from snnctl.cli._common import (
    BACKENDS_HELP,
    atomic_write_bytes,
    check_output,
    command_help,
    finite_float_arg,
    positive_float_arg,
    print_json,
    read_text_arg,
    seed_arg,
)

__all__ = ["register"]


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``simulate`` command to ``sub`` (the sub-parsers of ``snnctl``).

    Examples
    --------
    >>> sub = argparse.ArgumentParser(prog="snnctl").add_subparsers(dest="command")
    >>> register(sub)
    >>> args = sub.choices["simulate"].parse_args(["word.snn", "--input", "sine:0.4:2", "--duration", "0.5"])
    >>> args.file, args.input, args.duration, args.backend, args.seed
    ('word.snn', 'sine:0.4:2', 0.5, 'reference', None)
    """
    p = sub.add_parser("simulate", help="simulate a word file or a fitted controller on an input (step, ramp, sine, "
                       "CSV or the controller's own keys)", **command_help(
        "Simulate one controller on a desired-angle input θd(t) and print the final angle, the ERR against θd\n"
        "and the spike counts per population; with -o, plot θ(t), θd(t) and the spike raster (the paper's\n"
        "Fig. 3 for a step). The controller is a word file, or a fitted one: --controllers FILE --dof D (its\n"
        "word, seed, genes and model), driven by default through its own trigger points (the fitted motion's\n"
        "keys, as reconstruct drives it) or by --input.",
        "snnctl simulate examples/words/fig2_b3.snn --input step:0.5 -o step.png",
        "snnctl simulate examples/words/fig2_b2.snn --input sine:0.4:2 --duration 2 --backend brian2",
        "snnctl simulate word.snn --input angles.csv --json     # a CSV of time,angle (s, rad)",
        "snnctl simulate --controllers walk.json --dof RightKnee.z -o knee.png"))
    p.add_argument("file", metavar="WORD_FILE", nargs="?", default=None,
                   help="word file, or - for standard input (or give --controllers and --dof)")
    p.add_argument("--controllers", metavar="FILE", default=None,
                   help="controller file from 'snnctl fit': simulate its controller of --dof")
    p.add_argument("--dof", default=None, help="the DOF whose fitted controller to simulate (with --controllers)")
    p.add_argument("--input", default=None,
                   help="step:AMP[:T0], ramp:AMP[:T0[:T1]], sine:AMP:FREQ[:PHASE] or a CSV of time,angle "
                        "(radians, seconds; default step:0.5, or a fitted controller's own keys)")
    p.add_argument("--duration", type=positive_float_arg, default=None,
                   help="seconds to simulate (default 1.0, the CSV's length or the keys' span)")
    p.add_argument("--backend", default="reference", help=BACKENDS_HELP)
    p.add_argument("--seed", type=seed_arg, default=None,
                   help="seed of the motor weights W of a word file (default 0; a fitted controller has its own)")
    p.add_argument("--theta0", type=finite_float_arg, default=None,
                   help="initial joint angle (default: the first θd, or a fitted controller's first key)")
    p.add_argument("-o", "--output", default=None, help="PNG of θ(t), θd(t) and the spike raster")
    p.add_argument("--json", action="store_true", help="print the numbers as JSON")
    p.set_defaults(func=_run)


def _fitted(args):
    """The graph, the model parameters, the controller's own input and θ0 of ``--controllers FILE --dof D``."""
    from snnctl.errors import ParameterError, UnknownDOFError
    from snnctl.export import entry_graph, entry_target
    from snnctl.search import load_controllers

    if args.file is not None:
        raise ParameterError(f"give a WORD_FILE ({args.file}) or --controllers, not both")
    if args.seed is not None:
        raise ParameterError("--seed: a fitted controller has its own seed; --seed is for a word file")
    cs = load_controllers(check_input_file(args.controllers, "controller file"))
    allowed = ", ".join(sorted(cs.entries))
    if args.dof is None:
        raise ParameterError(f"--controllers {args.controllers}: give --dof, one of its DOFs: {allowed}")
    if args.dof not in cs.entries:
        close = difflib.get_close_matches(args.dof, list(cs.entries), n=3, cutoff=0.8)
        hint = f" (did you mean {', '.join(close)}?)" if close else ""
        raise UnknownDOFError(f"--dof {args.dof!r}: {args.controllers} has no controller for it{hint}; its DOFs: "
                              f"{allowed}")
    entry = cs.entries[args.dof]
    params = cs.model_params()
    graph = entry_graph(entry)
    if args.input is not None:
        return graph, params, None, None
    theta_d, theta0 = entry_target(entry, params.dt, args.duration)
    return graph, params, theta_d, theta0


def _run(args):
    from snnctl.errors import ParameterError
    from snnctl.lang import parse_word
    from snnctl.motion.metrics import err_mean
    from snnctl.network import word_to_graph
    from snnctl.sim import DEFAULT_PARAMS, simulate
    from snnctl.sim.inputs import input_from_spec, read_angle_csv

    spec = args.input
    if args.controllers is None:
        if args.file is None:
            raise ParameterError("give a WORD_FILE (or - for standard input), or --controllers FILE --dof D")
        if args.dof is not None:
            raise ParameterError(f"--dof {args.dof}: only with --controllers FILE (a word file has one controller)")
        spec = "step:0.5" if spec is None else spec
        if args.file != "-":
            check_input_file(args.file, "word file")
    is_csv = bool(spec) and Path(spec).exists() and check_input_file(spec, "CSV file").is_file()
    if args.output:
        inputs = [args.controllers] if args.controllers else [] if args.file == "-" else [args.file]
        check_output(args.output, inputs=inputs + ([spec] if is_csv else []))
    theta0 = args.theta0
    if args.controllers is not None:
        graph, params, own, own_theta0 = _fitted(args)
        seed = graph.graph.get("seed")
        if own is not None:
            theta0 = own_theta0 if theta0 is None else theta0
    else:
        text, source = read_text_arg(args.file)
        seed = 0 if args.seed is None else args.seed
        graph, params, own = word_to_graph(parse_word(text, source=source), seed=seed), DEFAULT_PARAMS, None
    dt = params.dt
    if own is not None:
        _check_size(graph, len(own))
    elif args.duration is not None:  # refuse an over-long run before its input is allocated
        _check_size(graph, int(round(args.duration / dt)))
    with np.errstate(all="ignore"):  # a sine of 1e308 Hz is NaN, refused below, not a RuntimeWarning
        if own is not None:
            theta_d = own
        elif not is_csv:
            theta_d = input_from_spec(spec, duration=1.0 if args.duration is None else args.duration, dt=dt)
        else:
            theta_d = read_angle_csv(spec, duration=args.duration, dt=dt)
        _check_angles(theta_d, theta0)
    res = simulate(graph, theta_d, params=params, backend=args.backend, theta0=theta0)
    theta = res.theta[0]
    summary = {
        "word": graph.graph.get("word"), "genome": graph.graph.get("genome"), "backend": args.backend,
        "input": spec if own is None else "the controller's own keys", "seed": seed, "dt": dt,
        "n_steps": int(len(theta)),
        "err": err_mean(theta_d, theta, flat_tolerance=1.0),  # a constant θd: the error in radians
        "theta_final": float(theta[-1]), "theta_d_final": float(theta_d[-1]),
        "spike_counts": {k: int(len(v)) for k, v in (res.spikes or [{}])[0].items()},
    }
    if args.controllers is not None:
        summary = {"controllers": args.controllers, "dof": args.dof, **summary}
    if args.output:
        atomic_write_bytes(args.output, _plot(res, theta_d, summary))
        summary["output"] = args.output
    if args.json:
        summary["t"] = res.t.tolist()
        summary["theta"] = theta.tolist()
        summary["theta_d"] = theta_d.tolist()
        print_json(summary)
    else:
        print((f"{args.dof}: " if args.controllers else "")
              + f"{args.backend}: {len(theta)} steps, ERR {summary['err']:.4f}, final θ {theta[-1]:.4f} rad "
              f"(θd {theta_d[-1]:.4f})" + (f"; wrote {args.output}" if args.output else ""))
    return 0


def _population(nid):
    """``'+/MN12'`` -> ``('+', 'MN')``."""
    bus, _, name = nid.partition("/")
    return bus, name.rstrip("0123456789")


def _raster(ax, t, spikes):
    """Spike raster: one labelled band per population, the + bus above the − bus, coloured as in the drawing."""
    from snnctl.network.draw import _COLOURS

    order = {"eN": 0, "dN": 1, "PSI": 2, "MN": 3}
    groups: dict[tuple[str, str], list[str]] = {}
    for nid in spikes:
        groups.setdefault(_population(nid), []).append(nid)
    # bottom to top: the − bus's MN pool ... its eN, then the + bus's eN ... its MN pool (as in the drawing)
    keys = (sorted((k for k in groups if k[0] == "-"), key=lambda k: -order.get(k[1], 9))
            + sorted((k for k in groups if k[0] != "-"), key=lambda k: order.get(k[1], 9)))
    # one band of equal height per population (a 50-neuron pool and a single eN are both readable)
    for band, key in enumerate(keys):
        ids = groups[key]
        for i, nid in enumerate(ids):
            st = np.asarray(spikes[nid], dtype=int)
            y = band + (i + 0.5) / len(ids)
            ax.plot(t[st], np.full(len(st), y), "|", ms=max(1.5, 12 / len(ids)), mew=0.8,
                    color=_COLOURS.get(key[1], "black"))
        if band:
            ax.axhline(band, color="0.6" if key[0] != keys[band - 1][0] else "0.88", lw=0.8)
    labels = [f"{k[0].replace('-', '−')}{k[1]}" + (f" ×{len(groups[k])}" if len(groups[k]) > 1 else "") for k in keys]
    ax.set_yticks(np.arange(len(keys)) + 0.5, labels, fontsize=8)
    ax.set_ylim(0, len(keys))
    ax.set_ylabel("spikes")
    ax.tick_params(axis="y", length=0)


#: The largest angle (radians) the command simulates: over 150,000 turns is no joint angle, and the error sums of
#: angles near 1e308 overflow to infinity (``ERR inf``, and JSON that is not JSON).
MAX_ANGLE = 1e6


def _check_angles(theta_d, theta0):
    from snnctl.errors import SimulationInputError

    for what, x in (("--theta0", theta0), ("the input's angle", None if len(theta_d) == 0 else
                                            float(np.max(np.abs(theta_d))))):
        if x is not None and np.isfinite(x) and abs(x) > MAX_ANGLE:
            raise SimulationInputError(f"{what} {x:g} rad is out of range: allowed angles within ±{MAX_ANGLE:g} rad")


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

    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    ax.plot(res.t, theta_d, color="goldenrod", label="θd (desired)")
    ax.plot(res.t, res.theta[0], color="tab:red", label="θ (controlled)")
    ax.set_ylabel("angle (rad)")
    genome = summary.get("genome")
    ax.set_title((f"genome {list(genome)}, " if genome else "") + f"ERR {summary['err']:.4f} vs θd, "
                 f"{summary['backend']} backend", fontsize=9)
    ax.legend(loc="best", fontsize=8)
    _raster(ax2, res.t, res.spikes[0])
    ax2.set_xlabel("time (s)")
    fig.tight_layout()
    return figure_bytes(fig, dpi=100)
