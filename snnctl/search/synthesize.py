"""Synthesis: new motion from a handful of keyframes, the controllers producing the in-betweens.

Each keyed DOF's keyframes are its trigger points: the target is the controller's own drive through them
(:func:`snnctl.motion.drive_signal`: by default the eased interpolant with the controller's own ease, read 30 ms
ahead; for a controller fitted with Algorithm 1's staircase, between keyframe k and k+1 the value of keyframe
k+1) and the DOF's fitted controller follows it with its own scale, gain and speed, from the first keyframe's
value. A DOF whose first keyframe is after 0 s starts at the rest pose (0) at 0 s. DOFs without keyframes keep the rest
pose (angle 0); the root and any joint positions keep the skeleton motion's first frame.

Keyframe tables
---------------
CSV with a header naming the columns ``time`` (s), ``dof`` and ``value`` (in any order; ``#`` starts a
comment), or JSON: a list of ``{"time": s, "dof": name, "value": angle}`` objects (or ``{"keyframes":
[...]}``). Values are degrees or radians (``units``).

Examples
--------
>>> rows = read_keyframes_text("time,dof,value\\n0,RightKnee.z,0\\n0.5,RightKnee.z,60\\n", units="deg")
>>> {d: (t.tolist(), [round(float(x), 4) for x in v]) for d, (t, v) in rows.items()}
{'RightKnee.z': ([0.0, 0.5], [0.0, 1.0472])}
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from snnctl.errors import MotionError, ResourceLimitError, SearchError
from snnctl.limits import (
    MAX_KEY_DEG,
    MAX_KEYFRAME_BYTES,
    MAX_KEYFRAMES,
    check_dof_seconds,
    check_duration,
    check_fps,
    check_limit,
    check_motion_size,
    load_json,
    read_bytes,
)

__all__ = ["read_keyframes", "read_keyframes_text", "synthesize", "write_synthesis_report", "UNITS"]

#: Angle units of a keyframe table.
UNITS = ("deg", "rad")


def _number(text: Any, where: str, field: str) -> float:
    if isinstance(text, bool) or (isinstance(text, str) and len(text) > 100):
        x = math.nan  # True is no time, and no keyframe needs a number of a hundred digits
    else:
        try:
            x = float(text)
        except (TypeError, ValueError):
            raise MotionError(f"{where}: {field} is {_shown(text)}; expected a number") from None
    if not math.isfinite(x):
        raise MotionError(f"{where}: {field} is {_shown(text)}; expected a finite number")
    return x


def _shown(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 40 else f"{text[:37]}..."


def _too_many(where: str) -> ResourceLimitError:
    return ResourceLimitError(f"{where}: keyframes of the table: more than {MAX_KEYFRAMES:,} is over the limit; key "
                              "fewer frames (the controllers make the in-betweens)")


def read_keyframes_text(text: str, *, units: str = "deg", source: str = "<keyframes>") -> dict:
    """Parse a keyframe table (CSV or JSON, see the module docstring).

    Returns
    -------
    dict
        DOF → ``(times, values)``, arrays sorted by time, values in radians.

    Raises
    ------
    MotionError
        Naming ``source:line`` (CSV) or the entry (JSON) and the field: a missing column, a value that is not a
        finite number, a negative time, two keyframes of one DOF at the same time, a malformed, deeply nested or
        duplicate-keyed JSON document.
    ResourceLimitError
        More than :data:`~snnctl.limits.MAX_KEYFRAMES` keyframes, a time after
        :data:`~snnctl.limits.MAX_DURATION` or an angle over :data:`~snnctl.limits.MAX_KEY_DEG` degrees.
    """
    if units not in UNITS:
        raise MotionError(f"{source}: units {units!r} are unknown: allowed {', '.join(UNITS)}")
    if text.startswith("\ufeff"):
        text = text[1:]
    rows = []
    stripped = text[:4096].lstrip()
    if stripped.startswith(("[", "{")):
        data = load_json(text, source=source, what='a keyframe table (a list of {"time", "dof", "value"})',
                         limit=MAX_KEYFRAME_BYTES, error=MotionError)
        if isinstance(data, dict):
            data = data.get("keyframes")
        if not isinstance(data, list):
            raise MotionError(f"{source}: a JSON keyframe table is a list of {{\"time\", \"dof\", \"value\"}} "
                              "objects (or {\"keyframes\": [...]})")
        if len(data) > MAX_KEYFRAMES:
            raise _too_many(source)
        for i, d in enumerate(data):
            where = f"{source}: keyframes[{i}]"
            if not isinstance(d, dict) or not all(k in d for k in ("time", "dof", "value")):
                raise MotionError(f"{where}: expected an object with time, dof and value")
            rows.append((where, d["time"], d["dof"], d["value"]))
    else:
        from snnctl.motion._text import lines_from

        lines = ((n, line) for n, _, line in lines_from(text, 0, source=source) if line.split("#", 1)[0].strip())
        try:
            head_no, head = next(lines)
        except StopIteration:
            raise MotionError(f"{source}: no keyframes (expected a header time,dof,value and one row per "
                              "keyframe)") from None
        try:
            header = [h.strip().lower() for h in next(csv.reader([head.split("#", 1)[0]]))]
            missing = [c for c in ("time", "dof", "value") if c not in header]
            if missing:
                raise MotionError(f"{source}:{head_no}: the header {head.strip()[:60]!r} lacks the column(s) "
                                  f"{', '.join(missing)}; expected time,dof,value")
            col = {c: header.index(c) for c in ("time", "dof", "value")}
            for n, line in lines:
                if len(rows) >= MAX_KEYFRAMES:
                    raise _too_many(f"{source}:{n}")
                cells = [c.strip() for c in next(csv.reader([line.split("#", 1)[0]]))]
                if len(cells) < len(header):
                    raise MotionError(f"{source}:{n}: {len(cells)} cells; expected {len(header)} "
                                      f"({','.join(header)})")
                rows.append((f"{source}:{n}", cells[col["time"]], cells[col["dof"]], cells[col["value"]]))
        except csv.Error as exc:
            raise MotionError(f"{source}: not a readable CSV keyframe table ({exc})") from None
    keys: dict = {}
    for where, t, dof, v in rows:
        if not isinstance(dof, str) or not dof.strip():
            raise MotionError(f"{where}: dof is {_shown(dof)}; expected a DOF name such as RightKnee.z")
        t = _number(t, where, "time")
        if t < 0:
            raise MotionError(f"{where}: time {t!r} is negative; keyframe times are seconds from 0")
        check_duration(t, source=where, what="keyframe time")
        v = _number(v, where, "value")
        check_limit("keyframe angle", abs(math.degrees(v) if units == "rad" else v), MAX_KEY_DEG,
                    "give joint angles", source=where, unit="degrees")
        value = math.radians(v) if units == "deg" else v
        have = keys.setdefault(dof.strip(), {})
        if t in have:
            raise MotionError(f"{where}: a second keyframe of {_shown(dof.strip())} at {t:g} s")
        have[t] = value
    if not keys:
        raise MotionError(f"{source}: no keyframes")
    return {d: (np.array(sorted(kv)), np.array([kv[t] for t in sorted(kv)])) for d, kv in keys.items()}


def read_keyframes(path: Any, *, units: str = "deg") -> dict:
    """Read a keyframe table file (:func:`read_keyframes_text`); one over
    :data:`~snnctl.limits.MAX_KEYFRAME_BYTES` is refused before it is read."""
    data = read_bytes(path, MAX_KEYFRAME_BYTES, what="keyframe table", hint="key fewer frames")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MotionError(f"{path}: not a UTF-8 text file (byte {exc.start}); a keyframe table is CSV or JSON") \
            from None
    return read_keyframes_text(text, units=units, source=str(path))


def synthesize(cs: Any, keyframes: dict, skeleton: Any, *, duration: float | None = None, fps: float | None = None,
               backend: str = "reference", name: str = "synthesized") -> tuple:
    """Motion from keyframes: the controllers of ``cs`` produce the in-betweens (see the module docstring).

    Parameters
    ----------
    cs : ControllerSet
    keyframes : dict
        DOF → ``(times, values)`` (s, radians), e.g. from :func:`read_keyframes`.
    skeleton : snnctl.motion.Motion
        A motion of the skeleton the controllers drive (its first frame gives the root position).
    duration : float, optional
        Length of the motion (s); default the last keyframe's time.
    fps : float, optional
        Frame rate of the result (default the skeleton motion's).

    Returns
    -------
    (Motion, dict)
        The motion and a report: ``{"dofs": {dof: {"n_keyframes", "keyframe_error_deg" (mean |θ - value| at the
        keyframes after 0 s), "max_keyframe_error_deg"}}, "rest": [DOFs at rest], "duration", "fps",
        "tracks": {dof: {"t", "target", "snn", "key_times", "key_values"}}}``.

    Examples
    --------
    >>> from snnctl.motion import load_bundled
    >>> from snnctl.search import ControllerEntry, ControllerSet
    >>> walk = load_bundled("walk")
    >>> e = ControllerEntry("RightKnee.z", "net theta_d -> theta { bus + { ff eN => syn MN[20] } "
    ...                     "bus - { ff eN => syn MN[20] } }", None, None, (0.0, 1.0), (0.0, 0.0), scale=1.0)
    >>> cs = ControllerSet({"RightKnee.z": e}, motion="walk", duration=walk.duration)
    >>> keys = {"RightKnee.z": (np.array([0.0, 0.3, 0.6]), np.array([0.0, 0.5, 0.0]))}
    >>> motion, report = synthesize(cs, keys, walk)
    >>> motion.n_frames, report["dofs"]["RightKnee.z"]["n_keyframes"]
    (19, 3)
    """
    from snnctl.lang import parse_word
    from snnctl.motion import Triggers, drive_signal, to_frame_times
    from snnctl.network import word_to_graph
    from snnctl.sim import simulate

    unknown = [d for d in keyframes if d not in cs.entries]
    if unknown:
        raise SearchError(f"keyframes for DOF {', '.join(map(repr, unknown))}, which has no controller; the "
                          f"controller file has: {', '.join(sorted(cs.entries)[:12])}"
                          + (" ..." if len(cs.entries) > 12 else ""))
    absent = [d for d in keyframes if d not in skeleton.dof_names]
    if absent:
        raise SearchError(f"the skeleton of {skeleton.name!r} has no DOF {', '.join(map(repr, absent))}")
    params = cs.model_params()
    dt = params.dt
    last = max(float(t[-1]) for t, _ in keyframes.values())
    T = last if duration is None else float(duration)
    if not (math.isfinite(T) and T > 0):
        raise MotionError(f"the motion would last {T!r} s: give keyframes after 0 s or a positive duration")
    check_duration(T, what="duration of the synthesized motion")
    if T < last:
        raise MotionError(f"duration {T:g} s ends before the last keyframe ({last:g} s)")
    fps = float(skeleton.fps if fps is None else fps)
    check_fps(fps, what="frame rate of the synthesized motion")
    # the result is a motion within the limits of any motion (its frames and values), and the keyed DOFs'
    # simulation grid within the DOF-seconds limit, checked before anything is allocated
    check_motion_size("the synthesized motion", frames=int(round(T * fps)) + 1, duration=T, dofs=skeleton.n_dofs)
    check_dof_seconds("the synthesized motion", dofs=len(keyframes), duration=T, what="synthesis")
    n = int(round(T / dt)) + 1
    t = np.arange(n) * dt
    dofs = sorted(keyframes)
    graphs, targets, theta0, trig = [], [], [], {}
    for d in dofs:
        times, values = (np.asarray(x, dtype=float) for x in keyframes[d])
        if times[0] > 0:
            times, values = np.r_[0.0, times], np.r_[0.0, values]
        tr = Triggers(times, values, np.full(len(times), -1))
        trig[d] = tr
        e = cs.entries[d]
        targets.append(drive_signal(tr, t, e.drive, e.lead, e.ease))
        theta0.append(values[0])
        graphs.append(word_to_graph(parse_word(e.word, source=f"controller {d!r}"), seed=e.seed, gain=e.gain,
                                    speed=e.speed, scale=e.scale))
    theta = simulate(graphs, np.vstack(targets), theta0=np.array(theta0), params=params, backend=backend,
                     spikes=False).theta
    n_frames = int(round(T * fps)) + 1
    ftimes = np.arange(n_frames) / fps
    angles = np.zeros((n_frames, skeleton.n_dofs))
    report: dict = {"dofs": {}, "tracks": {}}
    for d, th, target in zip(dofs, theta, targets):
        angles[:, skeleton.dof_index(d)] = to_frame_times(t, th, ftimes)
        kt, kv = keyframes[d]
        idx = np.minimum(np.rint(np.asarray(kt) / dt).astype(int), n - 1)
        err = np.abs(th[idx] - np.asarray(kv))
        err = err[np.asarray(kt) > 0] if np.any(np.asarray(kt) > 0) else err  # θ starts at a key at 0 s
        report["dofs"][d] = {"n_keyframes": int(len(kt)), "keyframe_error_deg": float(np.degrees(err.mean())),
                             "max_keyframe_error_deg": float(np.degrees(err.max())),
                             "range_deg": float(np.degrees(np.ptp(th)))}
        report["tracks"][d] = {"t": t, "target": target, "snn": th, "key_times": np.asarray(kt),
                               "key_values": np.asarray(kv)}
    first = {k: np.repeat(v[:1], n_frames, axis=0) for k, v in (skeleton.joint_positions or {}).items()}
    motion = replace(skeleton, name=name, angles=angles, times=ftimes, fps=fps, loop=False,
                     root_positions=np.repeat(skeleton.root_positions[:1], n_frames, axis=0), joint_positions=first)
    report.update(rest=[d for d in skeleton.dof_names if d not in keyframes], duration=T, fps=fps,
                  skeleton=skeleton.name, backend=backend)
    return motion, report


def write_synthesis_report(report: dict, folder: Any) -> list:
    """Write ``report.json`` (without the tracks), ``report.md`` and ``synthesis.png`` (θ, target, keyframes)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from snnctl._io import atomic_write_bytes, atomic_write_text

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    data = {k: v for k, v in report.items() if k != "tracks"}
    atomic_write_text(folder / "report.json", json.dumps(data, indent=1) + "\n")
    md = [f"# Motion from keyframes on the skeleton of {report.get('skeleton', '?')}", "",
          f"{report['duration']:g} s at {report['fps']:g} fps; {len(report['dofs'])} keyed DOFs, "
          f"{len(report.get('rest', []))} at rest.", "",
          "| DOF | keyframes | mean \\|θ - key\\| (°) | max (°) | range (°) |", "|---|---|---|---|---|"]
    md += [f"| {d} | {r['n_keyframes']} | {r['keyframe_error_deg']:.2f} | {r['max_keyframe_error_deg']:.2f} | "
           f"{r['range_deg']:.1f} |" for d, r in report["dofs"].items()]
    atomic_write_text(folder / "report.md", "\n".join(md) + "\n\n![tracks](synthesis.png)\n")
    tracks = report["tracks"]
    fig, axes = plt.subplots(len(tracks), 1, figsize=(7, 1.9 * len(tracks) + 0.6), squeeze=False, sharex=True)
    for ax, (d, tr) in zip(axes[:, 0], tracks.items()):
        ax.plot(tr["t"], np.degrees(tr["target"]), color="0.6", lw=1, drawstyle="steps-post", label="target")
        ax.plot(tr["t"], np.degrees(tr["snn"]), color="C0", lw=1.5, label="SNN")
        ax.plot(tr["key_times"], np.degrees(tr["key_values"]), "o", color="C3", ms=5, label="keyframes")
        ax.set_ylabel(f"{d} (°)")
    axes[0, 0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small", frameon=False)
    axes[-1, 0].set_xlabel("time (s)")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    atomic_write_bytes(folder / "synthesis.png", buf.getvalue())
    return [folder / "report.json", folder / "report.md", folder / "synthesis.png"]
