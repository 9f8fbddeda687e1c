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
import re
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from snnctl._types import StrPath
from snnctl.errors import MotionError, MotionFormatError, ResourceLimitError
from snnctl.limits import (
    MAX_DOFS,
    MAX_FRAMES,
    MAX_JOINTS,
    MAX_VALUES,
    check_frame_time,
    check_limit,
    check_motion_size,
)
from snnctl.motion._text import lines_from, read_text, shown, sniff
from snnctl.motion.model import Joint, Motion, Skeleton, unwrap_columns

__all__ = ["read_table", "parse_table", "UNITS"]

UNITS = ("deg", "rad")
_DOF = re.compile(r"^(\S+)\.([xyzXYZ])$")
#: Rows converted to numbers at a time (bounds the temporary lists of text cells).
_ROWS_AT_ONCE = 4096


def _check_units(units):
    if units not in UNITS:
        raise MotionError(f"units must be 'deg' or 'rad' (how the table's angles are written), got {units!r}")


class _Lines:
    """The non-blank lines of ``text`` for :func:`csv.reader` (blank ones skipped without a Python step each),
    each over :data:`~snnctl.limits.MAX_LINE_CHARS` refused; ``no`` is the number of the last one read."""

    def __init__(self, text: str, source: str) -> None:
        self.no = 0
        self._lines = lines_from(text, 0, source=source)

    def __iter__(self) -> Iterator[str]:
        return self

    def __next__(self) -> str:
        self.no, _, line = next(self._lines)
        return line + "\n"


def _cell_error(source, line, header, row):
    for c, cell in enumerate(row):
        try:
            v = float(cell)
        except ValueError:
            return MotionFormatError(f"{source}:{line}: column {shown(header[c])}: expected a number, "
                                     f"found {cell.strip()[:20]!r}")
        if not np.isfinite(v):
            return MotionFormatError(f"{source}:{line}: column {shown(header[c])}: expected a finite number, "
                                     f"found {cell.strip()[:20]!r}")
    return MotionFormatError(f"{source}:{line}: the row is not numbers")  # pragma: no cover - a cell fails


def parse_table(text: str, *, units: str, time_column: str = "time", source: str = "<string>",
                name: str | None = None) -> Motion:
    """Parse CSV ``text``; see :func:`read_table`.

    Examples
    --------
    >>> m = parse_table("time,Knee.z,Hip.x,Hip.z\\n0,0,10,0\\n0.5,90,20,45\\n", units="deg", name="keys")
    >>> m.dof_names, m.dof("Knee.z").round(4).tolist(), m.fps
    (('Knee.z', 'Hip.x', 'Hip.z'), [0.0, 1.5708], 2.0)
    >>> parse_table("t,Knee.z\\n0,0\\n", units="deg", source="keys.csv")
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionFormatError: keys.csv:1: no time column 'time'; the header has 't', 'Knee.z'
    """
    _check_units(units)
    if text.startswith("\ufeff"):
        text = text[1:]
    if "\r" in text:  # CRLF, or the lone CR of old Mac files: each ends a line
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    first_nl = text.find("\n")
    # a header of more columns than the limit is refused from its commas, before csv splits it
    check_limit("columns of the table", text.count(",", 0, first_nl if first_nl >= 0 else len(text)) + 1,
                MAX_DOFS + 1, "keep fewer joints", source=source)
    lines_in = _Lines(text, source)
    reader = csv.reader(lines_in)
    try:
        header_line, header = next(((lines_in.no, r) for r in reader if any(c.strip() for c in r)), (0, []))
        if not header:
            raise MotionFormatError(f"{source}:1: empty file; expected a CSV header "
                                    f"'{time_column},Joint.axis,...'")
        header = [h.strip() for h in header]
        check_limit("columns of the table", len(header), MAX_DOFS + 1, "keep fewer joints", source=source)
        if time_column not in header:
            raise MotionFormatError(f"{source}:{header_line}: no time column {time_column!r}; the header has "
                                    f"{', '.join(shown(h) for h in header[:8])}{sniff(text, 'csv')}")
        seen: set[str] = set()
        for h in header:
            if h in seen:
                raise MotionFormatError(f"{source}:{header_line}: column {shown(h)} appears twice")
            seen.add(h)
        dof_cols = []
        for c, h in enumerate(header):
            if h == time_column:
                continue
            if not _DOF.match(h):
                raise MotionFormatError(f"{source}:{header_line}: column {c + 1} {shown(h)}: expected a DOF name "
                                        "'Joint.axis' with axis x, y or z (e.g. 'Wrist.x')")
            dof_cols.append(c)
        if not dof_cols:
            raise MotionFormatError(f"{source}:{header_line}: no DOF columns; expected "
                                    f"'{time_column},Joint.axis,...'")
        # joints in order of first appearance, channels in column order
        per_joint: dict[str, list[tuple[str, int]]] = {}
        for c in dof_cols:
            m = _DOF.match(header[c])
            assert m is not None  # dof_cols are the columns that match
            joint, axis = m.groups()
            per_joint.setdefault(joint, []).append((axis.lower(), c))
        check_limit("joints of the table (with its root)", len(per_joint) + 1, MAX_JOINTS, "keep fewer joints",
                    source=source)
        n_cols = len(header)
        # an array with a row for every line that is left (each row one line at least), within the limits
        max_rows = min(MAX_FRAMES, MAX_VALUES // n_cols)
        values = np.empty((min(text.count("\n") + 1, max_rows), n_cols))
        lines = np.empty(values.shape[0], dtype=np.int64)
        chunk: list[list[str]] = []
        k = 0

        def flush():
            k0 = k - len(chunk)
            try:
                block = np.array(chunk, dtype=float)
                ok = bool(np.all(np.isfinite(block)))
            except ValueError:
                ok = False
            if not ok:
                bad = next(i for i, row in enumerate(chunk) if not _finite_row(row))
                raise _cell_error(source, int(lines[k0 + bad]), header, chunk[bad])
            values[k0:k] = block
            chunk.clear()

        for row in reader:
            if not any(c.strip() for c in row):
                continue
            line = lines_in.no
            if k >= max_rows:
                which = (f"frames of the motion: more than {MAX_FRAMES:,} rows" if max_rows == MAX_FRAMES else
                         f"values of the motion (frames x columns): more than {max_rows:,} rows of {n_cols:,} "
                         f"columns is over the limit of {MAX_VALUES:,}")
                raise ResourceLimitError(f"{source}:{line}: {which}; cut the motion into shorter takes "
                                         "(docs/limits.md)")
            if len(row) != n_cols:
                raise MotionFormatError(f"{source}:{line}: expected {n_cols} columns as in the header, found "
                                        f"{len(row)}" + (" (missing columns)" if len(row) < n_cols else ""))
            lines[k] = line
            chunk.append(row)
            k += 1
            if len(chunk) >= _ROWS_AT_ONCE:
                flush()
        if chunk:
            flush()
    except csv.Error as exc:
        raise MotionFormatError(f"{source}:{lines_in.no}: not a readable CSV file ({exc})") from None
    if not k:
        raise MotionFormatError(f"{source}:{header_line}: the table has a header but zero rows (frames)")
    values = values[:k]
    tcol = header.index(time_column)
    times = values[:, tcol]
    with np.errstate(over="ignore"):  # times near ±1.8e308 differ by inf, which the duration limit then refuses
        steps = np.diff(times)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        raise MotionFormatError(f"{source}:{lines[i]}: column {time_column!r}: time must be strictly "
                                f"increasing, {float(times[i])!r} follows {float(times[i - 1])!r}")
    check_motion_size(source, frames=k, duration=float(times[-1]) - float(times[0]), dofs=len(dof_cols),
                      values=k * n_cols)
    if k > 1:
        check_frame_time(float(np.median(steps)), source=source, what="frame time (the median step of the time column)")
    root = "Root" if "Root" not in per_joint else "Root_"
    joints = [Joint(root, None, (0.0, 0.0, 0.0), ())]
    order: list[int] = []
    for joint, axes in per_joint.items():
        if len({a for a, _ in axes}) != len(axes):
            raise MotionFormatError(f"{source}:{header_line}: joint {shown(joint)} has the same axis twice "
                                    f"(columns are case-insensitive in the axis)")
        joints.append(Joint(joint, root, (0.0, 0.0, 0.0), tuple(f"{a.upper()}rotation" for a, _ in axes)))
        order.extend(c for _, c in axes)
    angles: np.ndarray = values[:, order]
    if units == "deg":
        np.deg2rad(angles, out=angles)
    unwrap_columns(angles)
    fps = 1.0 / float(np.median(steps)) if k > 1 else 1.0
    try:
        skeleton = Skeleton(tuple(joints))
        return Motion(name or Path(source).stem, skeleton, skeleton.dof_names, angles, times, fps)
    except MotionError as exc:
        raise MotionFormatError(f"{source}: {exc}") from None


def _finite_row(row):
    try:
        return bool(np.all(np.isfinite(np.array(row, dtype=float))))
    except ValueError:
        return False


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

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = tempfile.TemporaryDirectory()
    >>> p = pathlib.Path(d.name) / "keys.csv"
    >>> _ = p.write_text("time,Knee.z\\n0,0\\n0.5,1.0\\n1.0,0.5\\n", encoding="utf-8")
    >>> m = read_table(p, units="rad")
    >>> m.name, m.n_frames, m.dof("Knee.z").tolist()
    ('keys', 3, [0.0, 1.0, 0.5])
    >>> d.cleanup()
    """
    _check_units(units)
    return parse_table(read_text(path, "CSV"), units=units, time_column=time_column, source=str(path), name=name)
