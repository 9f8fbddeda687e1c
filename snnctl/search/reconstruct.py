"""Reconstruction and transfer: drive fitted controllers with the trigger targets of a motion.

The motion may be the one the controllers were fitted on (its stored, possibly edited, trigger points are
used) or any other with the same DOF names — the paper's transfer (§4.3, §4.4) — whose triggers are found
anew, as the paper does ("our approach does require the trigger points to be re-computed for new motion
sequences"). All DOFs run in one batch. The report compares, per DOF, the SNN reconstruction with cubic,
PCHIP and linear interpolation through the same trigger points, by per-sample ERR and by lag.
"""

from __future__ import annotations

import numpy as np

from snnctl.errors import MotionError, SearchError
from snnctl.lang import parse_word
from snnctl.motion import Triggers, cubic, linear, pchip, to_frame_times
from snnctl.motion.clean import still_dofs
from snnctl.motion.kinematics import position_error, rotation_error_deg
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


def reconstruct(cs, motion, *, backend="reference", dofs=None, trigger_mode="auto"):
    """Reconstruct ``motion`` with the controllers of ``cs``.

    Controlled DOFs that do not move in ``motion`` (:func:`snnctl.motion.clean.still_dofs`) are skipped and
    keep the motion's angles; so do the motion's DOFs without a controller. Both are listed in the report
    (``"skipped"``: DOF → reason, ``"uncontrolled"``: DOFs), never an error.

    Parameters
    ----------
    trigger_mode : {"auto", "exact", "robust"}
        Detector for the triggers of a motion other than the fitted one (the fitted one uses the stored
        triggers); each DOF's row says which one it used under ``"triggers"``.

    Returns
    -------
    (Motion, dict)
        The reconstructed motion and a report:
        ``{"dofs": {dof: {"snn": ERR, "cubic": ERR, "pchip": ERR, "linear": ERR, "lag_snn": s, "triggers": mode,
        ...}}, "joints": {joint: {"rotation_error_deg": mean geodesic error}}, "summary": {...}}`` plus the
        tracks for plotting under ``"tracks"``.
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
    still = still_dofs(motion)
    skipped = {}
    tasks, graphs = [], []
    for d in names:
        e = cs.entries[d]
        if d in still:
            skipped[d] = f"does not move in {motion.name} (range {np.degrees(still[d]):.3g}°)"
            continue
        tr = None
        if own:
            tr = Triggers(np.array(e.trigger_times) + motion.times[0], np.array(e.trigger_values),
                          np.full(len(e.trigger_times), -1))
        # the controller keeps its own scale (units) on any motion: transfer never re-scales to the new clip
        try:
            tasks.append(make_task(motion, d, params=params, triggers=tr, trigger_mode=trigger_mode, scale=e.scale))
        except MotionError as exc:
            skipped[d] = str(exc)
            continue
        graphs.append(word_to_graph(parse_word(e.word), seed=e.seed, gain=e.gain, speed=e.speed, scale=e.scale))
    uncontrolled = [d for d in motion.dof_names if d not in cs.entries and d not in still]
    if not tasks:
        why = f" (skipped: {'; '.join(f'{d}: {r}' for d, r in skipped.items())})" if skipped else ""
        raise SearchError(f"there is nothing to reconstruct: no DOF selected{why}")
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
        row["triggers"] = "stored" if own else task.trigger_mode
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
    rot = rotation_error_deg(motion, rec)
    driven = {task.dof.rsplit(".", 1)[0] for task in tasks}
    joints = {j: {"rotation_error_deg": e} for j, e in rot.items() if j in driven}
    summary["mean_rotation_error_deg"] = float(np.mean([v["rotation_error_deg"] for v in joints.values()]))
    summary["mean_position_error"] = position_error(motion, rec)
    if motion.length_unit_m is not None:
        summary["mean_position_error_cm"] = summary["mean_position_error"] * motion.length_unit_m * 100.0
    summary["n_skipped"] = len(skipped)
    summary["n_uncontrolled"] = len(uncontrolled)
    return rec, {"motion": motion.name, "fitted_on": cs.motion, "dofs": report, "joints": joints,
                 "skipped": skipped, "uncontrolled": uncontrolled, "summary": summary, "tracks": tracks}
