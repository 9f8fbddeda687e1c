"""Read joint-angle tables: CSV with a time column and one column per DOF.

This is the shape glove and hand-kinematics data comes in (e.g. the paper's
Jarque-Bou et al. 2020 database, after calibration to joint angles). The first
row names the columns: a time column (seconds, strictly increasing) and one
column per DOF named ``Joint.axis`` with axis ``x``, ``y`` or ``z``
(``Index1.z``, ``Wrist.x``). Units are **declared by the user**
(``units="deg"`` or ``"rad"``); nothing is guessed.

The skeleton is flat: a root ``Root`` with no channels and every table joint
as its child at offset zero, with its rotation channels in column order (that
order is also its Euler order if the motion is written as BVH).

Examples
--------
>>> text = "time,Wrist.x,Wrist.z\\n0.0,0,10\\n0.1,5,20\\n0.2,10,15\\n"
>>> m = parse_table(text, units="deg")
>>> m.dof_names, round(float(m.dof("Wrist.z")[1]), 4)
(('Wrist.x', 'Wrist.z'), 0.3491)
"""

from __future__ import annotations

import csv
import io
import re
from pathlib import Path

import numpy as np

from snnctl._types import StrPath
from snnctl.errors import MotionError, MotionFormatError
from snnctl.motion.bvh import MAX_FRAMES, MAX_VALUES, _read_text, _sniff
from snnctl.motion.model import Joint, Motion, Skeleton

__all__ = ["read_table", "parse_table", "UNITS"]

UNITS = ("deg", "rad")
_DOF = re.compile(r"^(\S+)\.([xyzXYZ])$")


def _check_units(units):
    if units not in UNITS:
        raise MotionError(f"units must be 'deg' or 'rad' (how the table's angles are written), got {units!r}")


def parse_table(text: str, *, units: str, time_column: str = "time", source: str = "<string>",
                name: str | None = None) -> Motion:
    """Parse CSV ``text``; see :func:`read_table`."""
    _check_units(units)
    try:
        rows = list(csv.reader(io.StringIO(text)))
    except csv.Error as exc:
        raise MotionFormatError(f"{source}: not a readable CSV file ({exc})") from None
    numbered = [(i + 1, r) for i, r in enumerate(rows) if any(c.strip() for c in r)]
    if not numbered:
        raise MotionFormatError(f"{source}:1: empty file; expected a CSV header '{time_column},Joint.axis,...'")
    header_line, header = numbered[0]
    header = [h.strip() for h in header]
    if time_column not in header:
        raise MotionFormatError(f"{source}:{header_line}: no time column {time_column!r}; the header has "
                                f"{', '.join(repr(h) for h in header[:8])}{_sniff(text, 'csv')}")
    if len(set(header)) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        raise MotionFormatError(f"{source}:{header_line}: column {dup!r} appears twice")
    dof_cols = []
    for c, h in enumerate(header):
        if h == time_column:
            continue
        if not _DOF.match(h):
            raise MotionFormatError(f"{source}:{header_line}: column {c + 1} {h!r}: expected a DOF name "
                                    "'Joint.axis' with axis x, y or z (e.g. 'Wrist.x')")
        dof_cols.append(c)
    if not dof_cols:
        raise MotionFormatError(f"{source}:{header_line}: no DOF columns; expected '{time_column},Joint.axis,...'")
    body = numbered[1:]
    if not body:
        raise MotionFormatError(f"{source}:{header_line}: the table has a header but zero rows (frames)")
    if len(body) > MAX_FRAMES:
        raise MotionFormatError(f"{source}:{body[MAX_FRAMES][0]}: more than {MAX_FRAMES} rows (frames); at most "
                                f"{MAX_FRAMES} are read")
    if len(body) * len(header) > MAX_VALUES:
        raise MotionFormatError(f"{source}: {len(body)} rows of {len(header)} columns; at most {MAX_VALUES} values "
                                "are read")
    values = np.empty((len(body), len(header)))
    for k, (line, row) in enumerate(body):
        if len(row) != len(header):
            raise MotionFormatError(f"{source}:{line}: expected {len(header)} columns as in the header, found "
                                    f"{len(row)}" + (" (missing columns)" if len(row) < len(header) else ""))
        for c, cell in enumerate(row):
            try:
                v = float(cell)
            except ValueError:
                raise MotionFormatError(f"{source}:{line}: column {header[c]!r}: expected a number, "
                                        f"found {cell.strip()[:20]!r}") from None
            if not np.isfinite(v):
                raise MotionFormatError(f"{source}:{line}: column {header[c]!r}: expected a finite number, "
                                        f"found {cell.strip()!r}")
            values[k, c] = v
    tcol = header.index(time_column)
    times = values[:, tcol]
    steps = np.diff(times)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0)) + 1
        raise MotionFormatError(f"{source}:{body[k][0]}: column {time_column!r}: time must be strictly "
                                f"increasing, {times[k]!r} follows {times[k - 1]!r}")
    # joints in order of first appearance, channels in column order
    per_joint: dict[str, list[tuple[str, int]]] = {}
    for c in dof_cols:
        m = _DOF.match(header[c])
        assert m is not None  # dof_cols are the columns that match
        joint, axis = m.groups()
        per_joint.setdefault(joint, []).append((axis.lower(), c))
    root = "Root" if "Root" not in per_joint else "Root_"
    joints = [Joint(root, None, (0.0, 0.0, 0.0), ())]
    order: list[int] = []
    for joint, axes in per_joint.items():
        if len({a for a, _ in axes}) != len(axes):
            raise MotionFormatError(f"{source}:{header_line}: joint {joint!r} has the same axis twice "
                                    f"(columns are case-insensitive in the axis)")
        joints.append(Joint(joint, root, (0.0, 0.0, 0.0), tuple(f"{a.upper()}rotation" for a, _ in axes)))
        order.extend(c for _, c in axes)
    angles: np.ndarray = values[:, order]
    if units == "deg":
        angles = np.deg2rad(angles)
    if len(body) > 1:
        angles = np.unwrap(angles, axis=0)
    fps = 1.0 / float(np.median(steps)) if len(body) > 1 else 1.0
    try:
        skeleton = Skeleton(tuple(joints))
        return Motion(name or Path(source).stem, skeleton, skeleton.dof_names, angles, times, fps)
    except MotionError as exc:
        raise MotionFormatError(f"{source}: {exc}") from None


def read_table(path: StrPath, *, units: str, time_column: str = "time", name: str | None = None) -> Motion:
    """Read a joint-angle CSV table into a :class:`~snnctl.motion.model.Motion`.

    Parameters
    ----------
    path : str or Path
    units : {"deg", "rad"}
        The unit the angle columns are written in (required: never guessed).
    time_column : str
        Name of the time column (seconds, strictly increasing).
    name : str, optional
        Motion name (default: the file stem).

    Raises
    ------
    MotionFormatError
        Missing time column, a bad column name, a row with missing columns, a
        non-numeric or non-finite cell, non-monotonic time, zero rows; the
        message names the file, line and column.
    """
    _check_units(units)
    return parse_table(_read_text(path, "CSV"), units=units, time_column=time_column, source=str(path), name=name)
