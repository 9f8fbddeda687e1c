"""Desired-angle inputs θd(t): specs like ``step:0.5`` and CSV files, turned into arrays.

Specs (angles in radians, times in seconds):

* ``step:AMP[:T0]`` — 0 before ``T0`` (default 0.1 s), ``AMP`` from then on;
* ``ramp:AMP[:T0[:T1]]`` — 0 until ``T0`` (default 0.1 s), rising linearly to
  ``AMP`` at ``T1`` (default: the end), then constant;
* ``sine:AMP:FREQ[:PHASE]`` — ``AMP*sin(2π*FREQ*t + PHASE)`` (FREQ in Hz, PHASE in rad);
* a CSV file of ``time,angle`` rows (an optional header line), linearly
  interpolated onto the time grid and held constant after the last row.

Examples
--------
>>> import numpy as np
>>> x = input_from_spec("step:0.5:0.002", duration=0.005, dt=0.001)
>>> x.tolist()
[0.0, 0.0, 0.5, 0.5, 0.5]
>>> input_from_spec("square:1", duration=1.0)
Traceback (most recent call last):
...
snnctl.errors.SimulationInputError: input spec 'square:1': unknown kind 'square': allowed step:AMP[:T0], ...
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from snnctl._types import StrPath
from snnctl.errors import InputFileNotFoundError, ParameterError, SimulationInputError

__all__ = ["input_from_spec", "read_angle_csv", "check_theta_d", "check_theta0", "n_steps_for", "SPEC_HELP"]

SPEC_HELP = "step:AMP[:T0], ramp:AMP[:T0[:T1]], sine:AMP:FREQ[:PHASE], or a CSV file of time,angle"
_ARITY = {"step": (1, 2), "ramp": (1, 3), "sine": (2, 3)}


def n_steps_for(duration: float, dt: float) -> int:
    """Number of steps of a run of ``duration`` seconds; ``ParameterError`` unless both are positive.

    Examples
    --------
    >>> n_steps_for(0.25, 0.001)
    250
    >>> n_steps_for(0.0, 0.001)
    Traceback (most recent call last):
    ...
    snnctl.errors.ParameterError: duration = 0.0 s is out of range: allowed a positive, finite time in seconds
    """
    for name, value in (("duration", duration), ("dt", dt)):
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"{name} = {value!r} is not a number: allowed a positive time in seconds") from None
        if not math.isfinite(value) or value <= 0:
            raise ParameterError(f"{name} = {value!r} s is out of range: allowed a positive, finite time in seconds")
    return max(1, int(round(float(duration) / float(dt))))


def input_from_spec(spec: str, *, duration: float, dt: float = 1e-3) -> NDArray[np.float64]:
    """Return θd as an array of shape (n_steps,) for ``spec`` (see the module docstring).

    Examples
    --------
    >>> input_from_spec("ramp:1:0:0.004", duration=0.005).tolist()
    [0.0, 0.25, 0.5, 0.75, 1.0]
    >>> input_from_spec("sine:1:250", duration=0.004).round(3).tolist()
    [0.0, 1.0, 0.0, -1.0]
    """
    n = n_steps_for(duration, dt)
    text = str(spec).strip()
    kind, _, rest = text.partition(":")
    if kind not in _ARITY:
        if Path(text).suffix.lower() in (".csv", ".txt") or Path(text).is_file():
            return read_angle_csv(text, duration=duration, dt=dt)
        raise SimulationInputError(f"input spec {text!r}: unknown kind {kind!r}: allowed {SPEC_HELP}")
    parts = rest.split(":") if rest else []
    lo, hi = _ARITY[kind]
    if not lo <= len(parts) <= hi:
        raise SimulationInputError(f"input spec {text!r}: {kind} takes {lo} to {hi} numbers, got {len(parts)}: "
                                   f"allowed {SPEC_HELP}")
    vals = []
    for p in parts:
        try:
            x = float(p)
        except ValueError:
            raise SimulationInputError(f"input spec {text!r}: {p!r} is not a number: allowed {SPEC_HELP}") from None
        if not math.isfinite(x):
            raise SimulationInputError(f"input spec {text!r}: {p!r} is not finite: allowed finite numbers")
        vals.append(x)
    t = np.arange(n) * float(dt)
    if kind == "step":
        amp, t0 = vals[0], (vals[1] if len(vals) > 1 else 0.1)
        return np.where(t >= t0 - 1e-12, amp, 0.0)
    if kind == "ramp":
        amp = vals[0]
        t0 = vals[1] if len(vals) > 1 else 0.1
        t1 = vals[2] if len(vals) > 2 else n * float(dt)
        if t1 <= t0:
            raise SimulationInputError(f"input spec {text!r}: ramp end {t1} must be after its start {t0}")
        return amp * np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
    amp, freq = vals[0], vals[1]
    phase = vals[2] if len(vals) > 2 else 0.0
    if freq < 0:
        raise SimulationInputError(f"input spec {text!r}: frequency {freq} Hz is negative: allowed FREQ >= 0")
    return np.asarray(amp * np.sin(2 * np.pi * freq * t + phase), dtype=np.float64)


def read_angle_csv(path: StrPath, *, duration: float | None = None, dt: float = 1e-3) -> NDArray[np.float64]:
    """Read a CSV of ``time,angle`` rows (seconds, radians) onto the grid ``k*dt``.

    ``duration`` defaults to the last time plus one step. Times must increase;
    NaN or a row without exactly two numbers is a
    :class:`~snnctl.errors.SimulationInputError` naming the file and line.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp, "angle.csv")
    ...     _ = path.write_text("time,angle\\n0.0,0.0\\n0.004,0.4\\n")
    ...     read_angle_csv(path, dt=0.001).round(3).tolist()
    [0.0, 0.1, 0.2, 0.3, 0.4]
    """
    p = Path(path)
    if not p.is_file():
        raise InputFileNotFoundError(f"{path}: no such file")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise SimulationInputError(f"{path}: not a text file: allowed a CSV of 'time,angle' rows") from None
    rows: list[list[float]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        cells = [c.strip() for c in line.split(",")]
        try:
            nums = [float(c) for c in cells]
        except ValueError:
            if not rows and lineno == 1 or (not rows and all(not _isnum(c) for c in cells)):
                continue  # a header
            raise SimulationInputError(f"{path}:{lineno}: {line!r} is not two numbers: allowed rows "
                                       f"'time,angle' (seconds, radians)") from None
        if len(nums) != 2:
            raise SimulationInputError(f"{path}:{lineno}: {len(nums)} columns: allowed exactly 2 (time,angle)")
        if not all(math.isfinite(x) for x in nums):
            raise SimulationInputError(f"{path}:{lineno}: {line!r} contains NaN or infinity: allowed finite numbers")
        rows.append(nums)
    if not rows:
        raise SimulationInputError(f"{path}: no 'time,angle' rows")
    arr = np.array(rows)
    if np.any(np.diff(arr[:, 0]) <= 0):
        k = int(np.argmax(np.diff(arr[:, 0]) <= 0)) + 1
        raise SimulationInputError(f"{path}: times must increase, but row {k + 1} has time {arr[k, 0]} after "
                                   f"{arr[k - 1, 0]}")
    if duration is None:
        duration = arr[-1, 0] - min(arr[0, 0], 0.0) + float(dt)
    n = n_steps_for(duration, dt)
    t = np.arange(n) * float(dt)
    return np.asarray(np.interp(t, arr[:, 0], arr[:, 1]), dtype=np.float64)


def _isnum(c: str) -> bool:
    try:
        float(c)
        return True
    except ValueError:
        return False


def check_theta_d(theta_d: ArrayLike, n_graphs: int) -> NDArray[np.float64]:
    """Return ``theta_d`` as a float64 array of shape (B, n_steps), checked (read-only).

    Accepts (n_steps,) (the same input for every controller, returned as a broadcast view of it) or
    (B, n_steps).

    Examples
    --------
    >>> check_theta_d([0.0, 1.0], 3).shape
    (3, 2)
    >>> check_theta_d([[0.0, float("nan")]], 1)
    Traceback (most recent call last):
    ...
    snnctl.errors.SimulationInputError: theta_d contains NaN or infinity at controller 0, step 1: allowed finite...
    """
    try:
        arr = _numbers(theta_d)
    except (TypeError, ValueError):
        raise SimulationInputError(f"theta_d of type {type(theta_d).__name__} is not an array of numbers: "
                                   f"allowed shape (n_steps,) or (B, n_steps) in radians") from None
    one = arr.ndim == 1  # one input for every controller: checked once, before it is repeated
    if one:
        arr = np.broadcast_to(arr, (n_graphs, arr.shape[0]))
    if arr.ndim != 2 or arr.shape[0] != n_graphs or arr.shape[1] < 1:
        raise SimulationInputError(f"theta_d has shape {arr.shape}: allowed (n_steps,) or ({n_graphs}, n_steps) "
                                   f"for {n_graphs} controller(s), n_steps >= 1")
    bad = ~np.isfinite(arr[:1] if one else arr)
    if bad.any():
        b, k = (int(x) for x in np.argwhere(bad)[0])
        raise SimulationInputError(f"theta_d contains NaN or infinity at controller {b}, step {k}: allowed finite "
                                   f"angles in radians")
    # one row for every controller stays a read-only broadcast view: no engine writes to it, and the compiled
    # engine reads the one row instead of B copies
    return arr if one else np.ascontiguousarray(arr)


def check_theta0(theta0: ArrayLike, n_graphs: int) -> NDArray[np.float64]:
    """Return the initial angles ``theta0`` (one for all, or one per controller) as a float64 array (B,).

    Examples
    --------
    >>> check_theta0(0.5, 2).tolist()
    [0.5, 0.5]
    >>> check_theta0([0.0, 1.0, 2.0], 2)
    Traceback (most recent call last):
    ...
    snnctl.errors.ParameterError: theta0 has shape (3,): allowed one angle, or one per controller (2,), in radians
    """
    try:
        arr = _numbers(theta0)
    except (TypeError, ValueError):
        raise ParameterError(f"theta0 of type {type(theta0).__name__} is not a number: allowed angles in "
                             "radians") from None
    if arr.shape not in ((), (1,), (n_graphs,)):
        raise ParameterError(f"theta0 has shape {arr.shape}: allowed one angle, or one per controller "
                             f"({n_graphs},), in radians")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"theta0 = {theta0!r} is not finite: allowed finite angles in radians")
    return np.array(np.broadcast_to(arr, (n_graphs,)))


def _numbers(x: ArrayLike) -> NDArray[np.float64]:
    """``x`` as float64, refusing what NumPy would convert silently: text ("1" -> 1.0), booleans, objects."""
    raw = np.asarray(x)
    if raw.dtype.kind not in "iuf":
        raise TypeError(f"{raw.dtype} values")
    return np.asarray(raw, dtype=np.float64)
