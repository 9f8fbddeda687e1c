"""Reconstruction and transfer: drive fitted controllers with the trigger targets of a motion.

The motion may be the one the controllers were fitted on (its stored, possibly edited, trigger points are
used) or any other with the same DOF names — the paper's transfer (§4.3, §4.4) — whose triggers are found
anew, as the paper does ("our approach does require the trigger points to be re-computed for new motion
sequences"). All DOFs run in one batch. The report compares, per DOF, the SNN reconstruction with cubic,
PCHIP and linear interpolation through the same trigger points (:data:`snnctl.motion.baselines.BASELINES`), by
per-sample ERR, by lag and by the realism measures of :mod:`snnctl.motion.realism` (velocity error,
peak-velocity timing error, SPARC distance from the reference); the summary gives each measure's mean and
median per method and on how many DOFs the SNN is better than each baseline.

Each row also compares the SNN with every other yardstick through the same trigger points (:data:`YARDSTICKS`):
the signal the controller follows, its **drive alone** (the controller's own drive and ease, read with lead 0),
and every in-betweener of :data:`snnctl.motion.baselines.INBETWEENERS` (the baselines, the auto-clamped Bezier and
minimum jerk), by ERR and by :func:`velocity_rms_error`; the summary's ``"yardsticks"`` gives their means,
medians, the SNN's win counts and the median paired difference.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

import numpy as np

from snnctl.errors import MotionError, SearchError
from snnctl.lang import parse_word
from snnctl.limits import check_dof_seconds
from snnctl.motion import Triggers, to_frame_times
from snnctl.motion.baselines import BASELINES, INBETWEENERS
from snnctl.motion.clean import still_dofs
from snnctl.motion.drive import drive_signal
from snnctl.motion.metrics import (
    MEASURES,
    SEARCH_ERROR,
    dof_measures,
    lag_seconds,
    smoothing_for_fps,
    velocity_lag_seconds,
    velocity_rms_error,
)
from snnctl.network import word_to_graph
from snnctl.search.task import make_task
from snnctl.sim import simulate

if TYPE_CHECKING:
    from snnctl.motion import Motion
    from snnctl.search.controllers import ControllerSet

__all__ = ["reconstruct", "dof_row", "lag_seconds", "velocity_lag_seconds", "velocity_rms_error", "summarize",
           "summarize_yardsticks", "METHODS", "REPORT_MEASURES", "YARDSTICKS", "YARDSTICK_MEASURES"]

METHODS = ("snn", *BASELINES)
"""The methods a report compares: the SNN and every baseline."""
REPORT_MEASURES = ("err", *MEASURES)
"""The per-DOF measures a report summarises (lower is better): ERR, then the realism measures."""
YARDSTICKS = ("drive_alone", *INBETWEENERS)
"""Everything else through the same trigger points that a report compares the SNN with: its own drive alone
(lead 0), then every in-betweener. A row's key for each is its ERR."""
YARDSTICK_MEASURES = ("err", "velocity_rms_error")
"""The measures of the yardstick comparison (lower is better): ERR and :func:`velocity_rms_error`."""


def _fitted_with(cs: Any) -> dict[str, Any]:
    """How the controllers were made, as their file records it: the search and how the drive's ease was chosen
    (``"own"`` for files from before the choice was recorded)."""
    ease = cs.search.get("ease", "own")
    return {"search": cs.search.get("search"), "ease": list(ease) if isinstance(ease, (list, tuple)) else ease}


def reconstruct(cs: ControllerSet, motion: Motion, *, backend: str = "reference", dofs: Iterable[str] | None = None,
                trigger_mode: str = "auto", report: bool = True) -> tuple[Motion, dict[str, Any]]:
    """Reconstruct ``motion`` with the controllers of ``cs``.

    Controlled DOFs that do not move in ``motion`` (:func:`snnctl.motion.clean.still_dofs`) are skipped and
    keep the motion's angles; so do the motion's DOFs without a controller. Both are listed in the report
    (``"skipped"``: DOF → reason, ``"uncontrolled"``: DOFs), never an error.

    Parameters
    ----------
    trigger_mode : {"auto", "exact", "robust"}
        Detector for the triggers of a motion other than the fitted one (the fitted one uses the stored
        triggers); each DOF's row says which one it used under ``"triggers"``.
    report : bool
        Compare with the baselines and yardsticks (default). ``False`` measures only what the reconstruction
        gives for free: each row holds ``"snn"`` (ERR) and ``"triggers"``, the summary ``"n_dofs"``,
        ``"mean_snn"``, ``"median_snn"``, ``"own_motion"``, ``"n_skipped"`` and ``"n_uncontrolled"``; there are
        no ``"joints"`` and no ``"tracks"``, but each DOF's trigger points under ``"triggers"``. The motion is the
        same either way.

    Returns
    -------
    (Motion, dict)
        The reconstructed motion and a report:
        ``{"dofs": {dof: {"snn": ERR, "cubic": ERR, "pchip": ERR, "linear": ERR, "lag_snn": s,
        "velocity_lag_snn": s, "triggers": mode, ..., "velocity_error_snn": ..., "peak_timing_error_snn": ...,
        "sparc_error_snn": ..., "sparc_snn": ..., "sparc_reference": ..., "drive_alone": ERR, "bezier": ERR,
        "min_jerk": ERR, "velocity_rms_error_snn": ..., ...}},
        "joints": {joint: {"rotation_error_deg": mean geodesic error}},
        "summary": {...}, "smoothing_s": σ}`` plus the tracks for plotting under ``"tracks"``; see
        :func:`summarize` for the summary. ``"fitted_on"`` names the controllers' motion and ``"fitted_with"``
        how they were made, as their file records it (``{"search": ..., "ease": ...}``: the ease policy
        ``"coarticulated"`` of the default search, ``"own"`` for the one pair of files that do not say).
    """
    names = list(cs.entries) if dofs is None else list(dofs)
    check_dof_seconds(motion.name, dofs=len(names), duration=motion.duration, what="reconstruction")
    missing = [d for d in names if d not in motion.dof_names]
    if missing:
        raise SearchError(f"the motion {motion.name!r} has no DOF {', '.join(map(repr, missing))} that the "
                          f"controllers drive; it has: {', '.join(motion.dof_names[:12])}"
                          + (" ..." if motion.n_dofs > 12 else ""))
    unknown = [d for d in names if d not in cs.entries]
    if unknown:
        raise SearchError(f"no controller for DOF {', '.join(map(repr, unknown))}; the controller file has: "
                          f"{', '.join(cs.entries)}")
    own = cs.fitted_on(motion)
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
        # the controller keeps its own scale (units) and ease on any motion: transfer never refits them to the
        # new clip
        try:
            tasks.append(make_task(motion, d, params=params, triggers=tr, trigger_mode=trigger_mode, scale=e.scale,
                                   drive=e.drive, lead=e.lead, ease=e.ease))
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
    smoothing = smoothing_for_fps(motion.fps)
    angles = motion.angles.copy()
    rows = {}
    tracks: dict[str, Any] = {}
    for task, th in zip(tasks, theta):
        if report:
            row, base = dof_row(task, th, smoothing=smoothing)
            tracks[task.dof] = {"t": task.t, "reference": task.reference, "target": task.target, "snn": th,
                                "triggers": task.triggers, **base}
        else:
            row = {"snn": float(SEARCH_ERROR(task.reference, th))}
            tracks[task.dof] = task.triggers  # the keys, for the key file beside the motion
        row["triggers"] = "stored" if own else task.trigger_mode
        rows[task.dof] = row
        angles[:, motion.dof_index(task.dof)] = to_frame_times(task.t + motion.times[0], th, motion.times)
    rec = motion.with_angles(angles)
    if not report:
        err = [r["snn"] for r in rows.values()]
        brief = {"n_dofs": len(rows), "mean_snn": float(np.mean(err)), "median_snn": float(np.median(err)),
                 "own_motion": own, "n_skipped": len(skipped), "n_uncontrolled": len(uncontrolled)}
        return rec, {"motion": motion.name, "fitted_on": cs.motion, "fitted_with": _fitted_with(cs), "dofs": rows,
                     "skipped": skipped, "uncontrolled": uncontrolled, "summary": brief, "triggers": tracks}
    summary = dict(summarize(rows), own_motion=own)
    from snnctl.motion.kinematics import position_error, rotation_error_deg  # scipy.spatial: for the report

    rot = rotation_error_deg(motion, rec)
    driven = {task.dof.rsplit(".", 1)[0] for task in tasks}
    joints = {j: {"rotation_error_deg": e} for j, e in rot.items() if j in driven}
    summary["mean_rotation_error_deg"] = float(np.mean([v["rotation_error_deg"] for v in joints.values()]))
    summary["mean_position_error"] = position_error(motion, rec)
    if motion.length_unit_m is not None:
        summary["mean_position_error_cm"] = summary["mean_position_error"] * motion.length_unit_m * 100.0
    summary["n_skipped"] = len(skipped)
    summary["n_uncontrolled"] = len(uncontrolled)
    return rec, {"motion": motion.name, "fitted_on": cs.motion, "fitted_with": _fitted_with(cs), "dofs": rows,
                 "joints": joints, "skipped": skipped, "uncontrolled": uncontrolled, "summary": summary,
                 "smoothing_s": smoothing, "tracks": tracks}


def dof_row(task: Any, theta: np.ndarray, *, smoothing: float) -> tuple[dict, dict]:
    """One DOF's report row: ERR, lag and realism measures of the SNN track ``theta`` and of every baseline.

    What :func:`reconstruct` reports per DOF, and what a DOF panel can show next to its plot. ``smoothing``: the
    velocity smoothing σ, :func:`snnctl.motion.realism.smoothing_for_fps` of the motion's frame rate.

    Returns
    -------
    (dict, dict)
        The row (keys as in :func:`reconstruct`) and the baseline tracks by name, on ``task.t``.

    Examples
    --------
    >>> from snnctl.motion import load_bundled
    >>> from snnctl.search import make_task
    >>> task = make_task(load_bundled("walk"), "RightKnee.z")
    >>> row, tracks = dof_row(task, task.reference, smoothing=1 / 60)
    >>> row["snn"], row["velocity_error_snn"], sorted(tracks)
    (0.0, 0.0, ['cubic', 'linear', 'pchip'])
    >>> row["drive_alone"] > 0 and row["velocity_rms_error_bezier"] > 0
    True
    """
    theta = np.asarray(theta, dtype=float)
    row = {"snn": float(SEARCH_ERROR(task.reference, theta)), "lag_snn": lag_seconds(task.reference, theta, task.dt),
           "velocity_lag_snn": velocity_lag_seconds(task.reference, theta, task.dt)}
    base = {}
    for name, fn in BASELINES.items():
        b = fn(task.triggers, task.t)
        base[name] = b
        row[name] = float(SEARCH_ERROR(task.reference, b))
        row[f"lag_{name}"] = lag_seconds(task.reference, b, task.dt)
        row[f"velocity_lag_{name}"] = velocity_lag_seconds(task.reference, b, task.dt)
    row["range_ratio"] = float(np.ptp(theta) / task.range)
    row["n_triggers"] = len(task.triggers)
    real = dof_measures(task.reference, {"snn": theta, **base}, task.triggers.times, task.dt, smoothing=smoothing)
    for name in METHODS:
        for key, value in real[name].items():
            row[f"{key}_{name}"] = value
    for key, value in real["reference"].items():
        row[f"{key}_reference"] = value
    # the yardsticks: the drive the controller follows, read without its lead, and the other in-betweeners
    others = {"drive_alone": drive_signal(task.triggers, task.t, task.drive, 0.0, task.ease)}
    others.update({name: fn(task.triggers, task.t) for name, fn in INBETWEENERS.items() if name not in base})
    for name, x in others.items():
        row[name] = float(SEARCH_ERROR(task.reference, x))
    tracks = {"snn": theta, **base, **others}
    rms = velocity_rms_error(task.reference, np.vstack(list(tracks.values())), task.dt, smoothing=smoothing)
    for name, value in zip(tracks, rms):
        row[f"velocity_rms_error_{name}"] = float(value)
    return row, base


def _key(measure, method):
    return method if measure == "err" else f"{measure}_{method}"


def summarize(dofs: dict) -> dict:
    """Means, medians and SNN win counts of every measure over the DOFs of a report's ``"dofs"``.

    Returns ``{"n_dofs", "mean_snn", "mean_cubic", ..., "snn_beats_cubic", ... (ERR, as before),
    "measures": {measure: {"mean": {method: x}, "median": {method: x}, "snn_beats": {baseline: count},
    "n": count}}}``; a DOF whose measure is undefined (NaN, e.g. no trigger segment) is left out of that
    measure.

    >>> rows = {"a": {"snn": 0.1, "cubic": 0.3, "pchip": 0.2, "linear": 0.05}}
    >>> s = summarize({d: dict(r, **{f"{m}_{k}": v for m in MEASURES for k, v in r.items()}) for d, r in rows.items()})
    >>> s["snn_beats_cubic"], s["measures"]["velocity_error"]["snn_beats"]["linear"], s["median_pchip"]
    (1, 0, 0.2)
    """
    summary: dict[str, Any] = {"n_dofs": len(dofs), "measures": {}}
    for measure in REPORT_MEASURES:
        vals = {m: np.array([r.get(_key(measure, m), np.nan) for r in dofs.values()], dtype=float) for m in METHODS}
        ok = np.all([np.isfinite(v) for v in vals.values()], axis=0) if dofs else np.zeros(0, bool)
        entry: dict[str, Any] = {"n": int(ok.sum()), "mean": {}, "median": {}, "snn_beats": {}}
        for m, v in vals.items():
            entry["mean"][m] = float(np.mean(v[ok])) if ok.any() else None
            entry["median"][m] = float(np.median(v[ok])) if ok.any() else None
        for b in BASELINES:
            entry["snn_beats"][b] = int(np.sum(vals["snn"][ok] < vals[b][ok]))
        summary["measures"][measure] = entry
    err = summary["measures"]["err"]
    for m in METHODS:
        summary[f"mean_{m}"] = err["mean"][m]
        summary[f"median_{m}"] = err["median"][m]
    for b in BASELINES:
        summary[f"snn_beats_{b}"] = err["snn_beats"][b]
    yard = summarize_yardsticks(dofs)
    if yard is not None:
        summary["yardsticks"] = yard
        for m in YARDSTICKS:
            if m not in BASELINES:  # the flat keys of the others, as the baselines have them
                summary[f"mean_{m}"] = yard["err"]["mean"][m]
                summary[f"median_{m}"] = yard["err"]["median"][m]
                summary[f"snn_beats_{m}"] = yard["err"]["snn_beats"][m]
    return summary


def summarize_yardsticks(dofs: dict) -> dict | None:
    """The SNN against every yardstick (:data:`YARDSTICKS`) over the rows ``dofs``, or ``None`` if a row lacks one.

    Returns ``{"methods": [...], measure: {"n", "mean": {method: x}, "median": {...}, "snn_beats": {yardstick:
    count}, "others_beat": {yardstick: count}, "median_difference": {yardstick: median of SNN − yardstick}}}``
    for each measure of :data:`YARDSTICK_MEASURES` (ERR under ``"err"``); a DOF whose measure is undefined is
    left out of that measure.

    >>> rows = {"a": {"snn": 0.1, "drive_alone": 0.2, "cubic": 0.3, "pchip": 0.2, "linear": 0.05, "bezier": 0.2,
    ...               "min_jerk": 0.4}}
    >>> rows["a"].update({f"velocity_rms_error_{m}": v for m, v in rows["a"].items()})
    >>> y = summarize_yardsticks(rows)
    >>> y["err"]["snn_beats"]["drive_alone"], y["err"]["others_beat"]["linear"], y["err"]["median_difference"]["pchip"]
    (1, 1, -0.1)
    """
    if not dofs or not all(m in r for r in dofs.values() for m in YARDSTICKS):
        return None
    out: dict[str, Any] = {"methods": list(YARDSTICKS)}
    for measure in YARDSTICK_MEASURES:
        key = (lambda m: m) if measure == "err" else (lambda m, ms=measure: f"{ms}_{m}")
        vals = {m: np.array([r.get(key(m), np.nan) for r in dofs.values()], dtype=float)
                for m in ("snn", *YARDSTICKS)}
        ok = np.all([np.isfinite(v) for v in vals.values()], axis=0)
        snn = vals["snn"][ok]
        out[measure] = {
            "n": int(ok.sum()),
            "mean": {m: float(np.mean(v[ok])) if ok.any() else None for m, v in vals.items()},
            "median": {m: float(np.median(v[ok])) if ok.any() else None for m, v in vals.items()},
            "snn_beats": {m: int(np.sum(snn < vals[m][ok])) for m in YARDSTICKS},
            "others_beat": {m: int(np.sum(vals[m][ok] < snn)) for m in YARDSTICKS},
            "median_difference": {m: float(np.median(snn - vals[m][ok])) if ok.any() else None for m in YARDSTICKS},
        }
    return out
