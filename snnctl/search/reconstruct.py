"""Reconstruction and transfer: drive fitted controllers with the trigger targets of a motion.

The motion may be the one the controllers were fitted on (its stored, possibly edited, trigger points are
used) or any other with the same DOF names — the paper's transfer (§4.3, §4.4) — whose triggers are found
anew, as the paper does ("our approach does require the trigger points to be re-computed for new motion
sequences"). All DOFs run in one batch. The report compares, per DOF, the SNN reconstruction with cubic,
PCHIP and linear interpolation through the same trigger points, by per-sample ERR and by lag.
"""

from __future__ import annotations

import numpy as np

from snnctl.errors import SearchError
from snnctl.lang import parse_word
from snnctl.motion import Triggers, cubic, linear, pchip, to_frame_times
from snnctl.network import word_to_graph
from snnctl.motion.error import SEARCH_ERROR as track_error
from snnctl.sim import simulate
from snnctl.search.task import make_task

__all__ = ["reconstruct", "lag_seconds", "BASELINES", "same_motion"]

BASELINES = {"cubic": cubic, "pchip": pchip, "linear": linear}


def lag_seconds(reference, other, dt, *, max_lag=0.3):
    """Lag of ``other`` behind ``reference`` (s) at the peak of their cross-correlation (positive = behind)."""
    a = np.asarray(reference, float) - np.mean(reference)
    b = np.asarray(other, float) - np.mean(other)
    n = len(a)
    k = min(int(round(max_lag / dt)), n - 1)
    lags = np.arange(-k, k + 1)
    cc = [np.dot(a[max(0, -l): n - max(0, l)], b[max(0, l): n - max(0, -l)]) / (n - abs(l)) for l in lags]
    return float(lags[int(np.argmax(cc))] * dt)


def same_motion(cs, motion):
    return cs.motion == motion.name and abs(cs.duration - motion.duration) < 1e-6


def reconstruct(cs, motion, *, backend="reference", dofs=None):
    """Reconstruct ``motion`` with the controllers of ``cs``.

    Returns
    -------
    (Motion, dict)
        The reconstructed motion (DOFs without a controller keep their reference angles) and a report:
        ``{"dofs": {dof: {"snn": ERR, "cubic": ERR, "pchip": ERR, "linear": ERR, "lag_snn": s, ...}},
        "summary": {...}}`` plus the tracks for plotting under ``"tracks"``.
    """
    names = list(cs.entries) if dofs is None else list(dofs)
    missing = [d for d in names if d not in motion.dof_names]
    if missing:
        raise SearchError(f"the motion {motion.name!r} has no DOF {', '.join(map(repr, missing))} that the "
                          f"controllers drive; it has: {', '.join(motion.dof_names[:12])}"
                          + (" ..." if motion.n_dofs > 12 else ""))
    unknown = [d for d in names if d not in cs.entries]
    if unknown:
        raise SearchError(f"no controller for DOF {', '.join(map(repr, unknown))}; the controller file has: "
                          f"{', '.join(cs.entries)}")
    own = same_motion(cs, motion)
    params = cs.model_params()
    tasks, graphs = [], []
    for d in names:
        e = cs.entries[d]
        tr = None
        if own:
            tr = Triggers(np.array(e.trigger_times) + motion.times[0], np.array(e.trigger_values),
                          np.full(len(e.trigger_times), -1))
        # the controller keeps its own scale (units) on any motion: transfer never re-scales to the new clip
        tasks.append(make_task(motion, d, params=params, triggers=tr, scale=e.scale))
        graphs.append(word_to_graph(parse_word(e.word), seed=e.seed, gain=e.gain, speed=e.speed, scale=e.scale))
    if not tasks:
        raise SearchError("there is nothing to reconstruct: no DOF selected")
    target = np.vstack([t.target for t in tasks])
    theta0 = np.array([t.reference[0] for t in tasks])
    theta = simulate(graphs, target, theta0=theta0, params=params, backend=backend, spikes=False).theta
    angles = motion.angles.copy()
    report = {}
    tracks = {}
    for task, th in zip(tasks, theta):
        row = {"snn": float(track_error(task.reference, th)), "lag_snn": lag_seconds(task.reference, th, task.dt)}
        base = {}
        for name, fn in BASELINES.items():
            b = fn(task.triggers, task.t)
            base[name] = b
            row[name] = float(track_error(task.reference, b))
            row[f"lag_{name}"] = lag_seconds(task.reference, b, task.dt)
        row["range_ratio"] = float(np.ptp(th) / task.range)
        row["n_triggers"] = len(task.triggers)
        report[task.dof] = row
        tracks[task.dof] = {"t": task.t, "reference": task.reference, "target": task.target, "snn": th,
                            "triggers": task.triggers, **base}
        angles[:, motion.dof_index(task.dof)] = to_frame_times(task.t + motion.times[0], th, motion.times)
    rec = motion.with_angles(angles)
    snn = np.array([r["snn"] for r in report.values()])
    summary = {"n_dofs": len(report), "mean_snn": float(snn.mean())}
    for name in BASELINES:
        b = np.array([r[name] for r in report.values()])
        summary[f"mean_{name}"] = float(b.mean())
        summary[f"snn_beats_{name}"] = int(np.sum(snn < b))
    summary["own_motion"] = own
    return rec, {"motion": motion.name, "fitted_on": cs.motion, "dofs": report, "summary": summary,
                 "tracks": tracks}
