"""Read and write BVH (Biovision Hierarchy) motion files.

The parser is written by hand rather than taken from a BVH library. Of the PyPI
candidates, ``bvhio`` 1.5.4 pins ``pyglm==2.8.2`` and ``spatial-transform==1.3.3``
exactly (too tight for a runtime dependency; the tests use it as an independent
reader of what we write); ``pybvh`` 0.9.0 assumes six channels on the root and three on every other
joint (not "any channel order and count"), silently snaps ``Frame Time`` to ``1/N``
(breaking an exact round trip) and reports bad input as ``ValueError`` without
line numbers; ``bvh`` 0.3 (2017) is unmaintained and has no writer. BVH is a small
format, and owning the parser gives :class:`~snnctl.errors.MotionFormatError`
with file and line for every defect.

**Units.** BVH does not say its length unit; offsets and positions are kept in the file's own unit
(``Motion.length_unit_m`` is ``None``) and written back in it: BVH output keeps its input's units. glTF output
is converted to metres (:mod:`snnctl.motion.units` chooses the unit).

What is supported: one ``ROOT``; any number of joints; any number and order of
rotation channels per joint (the order is the joint's intrinsic Euler order);
position channels on the root (kept as ``Motion.root_positions``) and on other
joints (kept as ``Motion.joint_positions``, written back, never fitted);
``End Site`` blocks (kept as end-site joints named ``<Parent>_End``); one frame
per line. Angles are stored in radians and unwrapped; :func:`write_bvh` writes
the unwrapped values, so an angle read as ``-179`` after ``179`` is written back
as ``181`` (the same rotation).

**Three rotation channels on every joint.** Blender's BVH importer accepts only
joints with exactly three rotation channels (it fails with ``KeyError`` on
``CHANNELS 1 Zrotation``), so :func:`format_bvh` pads every joint to three: the
joint's own rotation channels in their order, then the missing axes (in
``Z, X, Y`` order) with the value 0, which leaves every rotation unchanged. The
reader keeps **every** channel of a file as a DOF (it never guesses that an
all-zero channel was padding, which would lose a DOF that really is zero in
this clip), so reading back a knee written as ``Zrotation Xrotation
Yrotation`` gives ``Knee.z`` with the written angles and ``Knee.x``, ``Knee.y``
at exactly 0, which fitting and transfer skip as "does not move". The file
round trip is exact: writing what was read gives the same text, and
``read_bvh(out).select(m.dof_names)`` has ``m``'s angles.

**Lenient reading.** Files that real programs write but that break the letter
of the format are read with a one-line :class:`~snnctl.errors.MotionWarning`
saying what was done; ``strict=True`` refuses them with
:class:`~snnctl.errors.MotionFormatError` instead:

* more frame lines than ``Frames:`` declares (the declared frames are read) or
  fewer (the frames present are read);
* position channels on joints other than the root (kept, carried through);
* CRLF line endings, or tabs between the values of a line.

Broken data (a value that is not a number, a wrong number of values on a
line, a truncated hierarchy) is always refused, naming file and line.

**Limits** (:mod:`snnctl.limits`, the same for every motion reader). ``Frame
Time`` must lie in [:data:`MIN_FRAME_TIME`, :data:`MAX_FRAME_TIME`] s; at
most :data:`MAX_FRAMES` frames, :data:`~snnctl.limits.MAX_DURATION` seconds,
:data:`MAX_JOINTS` joints, :data:`MAX_VALUES` frame values in all,
:data:`~snnctl.limits.MAX_DOF_SECONDS` DOF-seconds, :data:`MAX_DEPTH` levels
of nesting, :data:`~snnctl.limits.MAX_LINE_CHARS` characters a line and
:data:`MAX_FILE_BYTES` bytes. They are checked from the header (``Frames:``,
``Frame Time:`` and the channels) before any frame line is read; the
hierarchy is split into tokens only as far as it is parsed, and the frames are
converted a few thousand lines at a time into one array, so a file is read in
time linear in its size and memory a few times its size.

Examples
--------
>>> from snnctl.motion.datasets import bundled_path
>>> m = read_bvh(bundled_path("cmu_01_01"))
>>> m.rotation_orders["LeftArm"], m.fps
('ZYX', 120.00048000192001)
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from snnctl._io import atomic_write_text
from snnctl._types import StrPath
from snnctl.errors import MotionError, MotionFormatError, ResourceLimitError
from snnctl.limits import (
    MAX_DEPTH,
    MAX_FRAME_TIME,
    MAX_FRAMES,
    MAX_JOINTS,
    MAX_LINE_CHARS,
    MAX_MOTION_BYTES,
    MAX_VALUES,
    MAX_WRITTEN,
    MIN_FRAME_TIME,
    check_frame_time,
    check_limit,
    check_motion_size,
)
from snnctl.motion._text import lines_from, quirk, read_text, shown, sniff
from snnctl.motion.model import POSITION_CHANNELS, ROTATION_CHANNELS, Joint, Motion, Skeleton, unwrap_columns

__all__ = ["read_bvh", "write_bvh", "parse_bvh", "format_bvh", "PAD_AXES", "MIN_FRAME_TIME", "MAX_FRAME_TIME",
           "MAX_FRAMES", "MAX_JOINTS", "MAX_VALUES", "MAX_DEPTH", "MAX_FILE_BYTES", "MAX_WRITTEN"]

_CHANNELS = set(POSITION_CHANNELS + ROTATION_CHANNELS)
_TOKEN = re.compile(r"\S+")

PAD_AXES = "ZXY"
"""Order in which :func:`format_bvh` appends the rotation axes a joint lacks (with value 0)."""

MAX_FILE_BYTES = MAX_MOTION_BYTES
"""Largest motion file read, in bytes (:data:`snnctl.limits.MAX_MOTION_BYTES`)."""

_TOO_MANY_JOINTS = f"joints of the hierarchy (end sites included): more than {MAX_JOINTS:,} is over the limit"
#: Frame lines converted to numbers at a time (bounds the temporary lists of text values).
_ROWS_AT_ONCE = 4096


class _Tokens:
    """Whitespace tokens of the HIERARCHY section, each with its 1-based line, read as the parser asks for them.

    A file of garbage is refused at its first unexpected token without the rest of it being split.
    """

    def __init__(self, text: str, start: int, line: int, source: str) -> None:
        self.text = text
        self.source = source
        self.items: list[tuple[str, int]] = []
        self.motion_line: int | None = None
        self.motion_start = -1
        self.pos = 0
        self._matches = _TOKEN.finditer(text, start)
        self._line = line
        self._at = start
        self._done = False
        self.position_joints: list[tuple[str, int]] = []  # (joint, line) of non-root joints with position channels

    def _fill(self) -> bool:
        """Read tokens up to ``self.pos``; False at the end of the hierarchy."""
        while self.pos >= len(self.items):
            if self._done:
                return False
            m = next(self._matches, None)
            if m is None:
                self._done = True
                return False
            self._line += self.text.count("\n", self._at, m.start())
            self._at = m.start()
            tok = m.group()
            if tok == "MOTION" and not self.text[self.text.rfind("\n", 0, m.start()) + 1:m.start()].strip():
                self.motion_line, self.motion_start, self._done = self._line, m.start(), True
                return False
            self.items.append((tok, self._line))
        return True

    @property
    def last_line(self) -> int:
        text = self.text
        return text.count("\n") + (0 if not text or text.endswith("\n") else 1)

    def error(self, message: str, line: int | None = None) -> MotionFormatError:
        if line is None:
            line = self.items[self.pos][1] if self._fill() else (self.motion_line or self.last_line)
        return MotionFormatError(f"{self.source}:{line}: {message}")

    def over_limit(self, message: str) -> ResourceLimitError:
        err = self.error(message)
        return ResourceLimitError(f"{err}; keep fewer joints (docs/limits.md)")

    def peek(self) -> str | None:
        return self.items[self.pos][0] if self._fill() else None

    def take(self, expected: str | None = None, *, what: str | None = None) -> str:
        """Consume one token; ``expected`` is a literal it must equal, ``what`` describes any token."""
        if not self._fill():
            where = "MOTION" if self.motion_line else "end of file"
            wanted = repr(expected) if expected else (what or "more of the hierarchy")
            raise self.error(f"expected {wanted}, found {where} (file truncated?)")
        tok, line = self.items[self.pos]
        if expected is not None and tok != expected:
            raise self.error(f"expected {expected!r}, found {shown(tok)}")
        self.pos += 1
        return tok

    def number(self, what: str) -> float:
        tok = self.take(what=what)
        try:
            value = float(tok)
        except ValueError:
            self.pos -= 1
            raise self.error(f"expected a number for {what}, found {shown(tok)}") from None
        if not np.isfinite(value):
            self.pos -= 1
            raise self.error(f"{what} must be finite, found {shown(tok)}")
        return value


def _parse_joint(tk, name, parent, joints, depth, names, end_sites):
    if depth > MAX_DEPTH:
        raise tk.over_limit(f"nesting of the hierarchy: more than {MAX_DEPTH} levels is over the limit")
    if len(joints) >= MAX_JOINTS:
        raise tk.over_limit(_TOO_MANY_JOINTS)
    tk.take("{")
    tk.take("OFFSET")
    offset = tuple(tk.number(f"OFFSET of {name!r}") for _ in range(3))
    tk.take("CHANNELS")
    count_tok = tk.take(what="a channel count")
    if not (count_tok.isascii() and count_tok.isdigit() and len(count_tok) <= 2 and int(count_tok) <= 6):
        tk.pos -= 1
        raise tk.error(f"expected a channel count (0-6) after CHANNELS, found {shown(count_tok)}")
    count = int(count_tok)
    channels = []
    for k in range(count):
        ch = tk.peek()
        if ch is None:
            tk.take(what=f"channel {k + 1} of {count} of {name!r}")
        if ch not in _CHANNELS:
            raise tk.error(f"CHANNELS of {name!r} declares {count} channels, but channel {k + 1} is "
                           f"{shown(str(ch))}; expected one of {', '.join(sorted(_CHANNELS))}")
        channels.append(tk.take())
    if tk.peek() in _CHANNELS:
        raise tk.error(f"CHANNELS of {name!r} declares {count} channels but more channel names follow")
    if len(set(channels)) != len(channels):
        raise tk.error(f"joint {name!r} repeats a channel in {' '.join(channels)}")
    if name in names:
        raise tk.error(f"joint name {shown(name)} is used twice")
    if parent is not None and any(c in POSITION_CHANNELS for c in channels):
        tk.position_joints.append((name, tk.items[tk.pos - 1][1]))
    try:
        joints.append(Joint(name, parent, offset, tuple(channels)))
    except MotionError as exc:
        raise tk.error(str(exc)) from None
    names.add(name)
    while True:
        tok = tk.peek()
        if tok is None:
            tk.take(what=f"'JOINT', 'End Site' or '}}' in joint {name!r}")
        if tok == "}":
            tk.take()
            return
        if tok == "JOINT":
            tk.take()
            _parse_joint(tk, tk.take(what="a joint name"), name, joints, depth + 1, names, end_sites)
        elif tok == "End":
            tk.take()
            tk.take("Site")
            tk.take("{")
            tk.take("OFFSET")
            end_offset = tuple(tk.number(f"End Site OFFSET of {name!r}") for _ in range(3))
            tk.take("}")
            end_name = f"{name}_End"
            k = end_sites.get(name, 2)  # the next suffix to try: linear in the number of end sites
            while end_name in names:
                end_name, k = f"{name}_End{k}", k + 1
            end_sites[name] = k
            if len(joints) >= MAX_JOINTS:
                raise tk.over_limit(_TOO_MANY_JOINTS)
            joints.append(Joint(end_name, name, end_offset, (), end_site=True))
            names.add(end_name)
        else:
            raise tk.error(f"expected 'JOINT', 'End Site' or '}}' in joint {name!r}, found {shown(tok)}")


def _line_after(text, pos):
    """The offset of the start of the line after the one holding offset ``pos`` (``len(text)`` at the end)."""
    nl = text.find("\n", pos)
    return len(text) if nl < 0 else nl + 1


def _header_value(text, at, no, key, source):
    """The value after ``key`` on the line starting at offset ``at`` (line ``no``), and the next line's offset."""
    if at >= len(text):
        raise MotionFormatError(f"{source}:{no}: expected {key!r}, found end of file (file truncated?)")
    end = _line_after(text, at)
    check_limit(f"characters of line {no}", end - at, MAX_LINE_CHARS, f"expected {key!r}", source=source)
    line = text[at:end].strip()
    if not line.startswith(key):
        raise MotionFormatError(f"{source}:{no}: expected {key!r}, found {line[:40]!r}")
    return line[len(key):].strip(), end


def _bad_value(source, parts, line, k):
    """The error for the first value of frame ``k`` (line ``line``) that is not a number."""
    for c, tok in enumerate(parts):
        try:
            float(tok)
        except ValueError:
            return MotionFormatError(f"{source}:{line}: frame {k}, value {c + 1}: expected a number, found "
                                     f"{tok[:20]!r}")
    return MotionFormatError(f"{source}:{line}: frame values are not numbers")


def parse_bvh(text: str, *, source: str = "<string>", name: str | None = None, strict: bool = False) -> Motion:
    r"""Parse BVH ``text`` into a :class:`~snnctl.motion.model.Motion`.

    Parameters
    ----------
    text : str
        The whole file.
    source : str
        File name used in error messages.
    name : str, optional
        Motion name (default: the stem of ``source``).
    strict : bool
        Refuse the quirks that are otherwise read with a
        :class:`~snnctl.errors.MotionWarning` (see the module docstring).

    Raises
    ------
    MotionFormatError
        With ``source:line`` and what was expected.
    ResourceLimitError
        A motion over the limits of :mod:`snnctl.limits`, found from the header before the frames are read.

    Examples
    --------
    >>> import warnings
    >>> text = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n}\nMOTION\nFrames: 1\n"
    >>> text += "Frame Time: 0.1\n5\n6\n"
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     m = parse_bvh(text, source="x.bvh")
    >>> m.n_frames, str(caught[0].message)
    (1, 'x.bvh:11: 1 more frame line than the 1 declared on line 8; read the 1 declared frames, ignored the rest')
    """
    if text.startswith("\ufeff"):
        text = text[1:]
    crlf = text.find("\r\n")
    crlf_line = text.count("\n", 0, crlf) + 1 if crlf >= 0 else None
    if "\r" in text:  # CRLF, or the lone CR of old Mac files: each ends a line
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    first = next(lines_from(text, 0, source=source), None)
    if first is None:
        raise MotionFormatError(f"{source}:1: empty file; expected a BVH file starting with 'HIERARCHY'")
    first_no, first_end, first_line = first
    if first_line.split()[0] != "HIERARCHY":
        raise MotionFormatError(f"{source}:{first_no}: expected 'HIERARCHY' (a BVH file), found "
                                f"{first_line.strip()[:40]!r}{sniff(text)}")
    if crlf_line is not None:
        quirk(strict, f"{source}:{crlf_line}", "CRLF (Windows) line endings", "read them as plain line ends")
    tk = _Tokens(text, first_end - len(first_line), first_no, source)
    tk.take("HIERARCHY")
    tk.take("ROOT")
    joints: list[Joint] = []
    _parse_joint(tk, tk.take(what="a root joint name"), None, joints, 0, set(), {})
    if tk.peek() is not None:
        tok = tk.peek()
        raise tk.error("a second ROOT is not supported" if tok == "ROOT"
                       else f"expected 'MOTION', found {shown(str(tok))}")
    if tk.motion_line is None:
        raise MotionFormatError(f"{source}:{tk.last_line}: expected 'MOTION' after the hierarchy, "
                                "found end of file (file truncated?)")
    if tk.position_joints:
        pj = [j for j, _ in tk.position_joints]
        listed = ", ".join(map(repr, pj[:3])) + (f" and {len(pj) - 3} more" if len(pj) > 3 else "")
        quirk(strict, f"{source}:{tk.position_joints[0][1]}",
              f"{len(pj)} joint{'s' if len(pj) > 1 else ''} other than the root ({listed}) "
              f"{'have' if len(pj) > 1 else 'has'} position channels",
              "kept them as joint translations, written back on output and not fitted")
    no = tk.motion_line + 1
    frames_tok, at = _header_value(text, _line_after(text, tk.motion_start), no, "Frames:", source)
    if not (frames_tok.isascii() and frames_tok.isdigit()):
        raise MotionFormatError(f"{source}:{no}: expected a whole number of frames, found {frames_tok[:40]!r}")
    if len(frames_tok) > 18:  # int() of thousands of digits is refused by Python itself
        raise ResourceLimitError(f"{source}:{no}: frames of the motion: a number of {len(frames_tok):,} digits is "
                                 f"over the limit of {MAX_FRAMES:,}; resample the motion to a lower frame rate or "
                                 "cut it into shorter takes (docs/limits.md)")
    n_frames = int(frames_tok)
    if n_frames == 0:
        raise MotionFormatError(f"{source}:{no}: the file declares 0 frames; a motion needs at least one")
    n_channels = sum(len(j.channels) for j in joints)
    ft_tok, at = _header_value(text, at, no + 1, "Frame Time:", source)
    try:
        frame_time = float(ft_tok) if len(ft_tok) <= 100 else float("nan")
    except ValueError:
        frame_time = float("nan")
    if not (np.isfinite(frame_time) and frame_time > 0):
        raise MotionFormatError(f"{source}:{no + 1}: expected a positive Frame Time in seconds, found "
                                f"{ft_tok[:40]!r}")
    check_frame_time(frame_time, source=f"{source}:{no + 1}", what="Frame Time")
    n_dofs = sum(len(j.rotation_channels) for j in joints)
    check_motion_size(f"{source}:{no}", frames=n_frames, duration=(n_frames - 1) * frame_time, dofs=n_dofs,
                      values=n_frames * n_channels)

    # the frame lines: the declared number is read into an array made for them, a few thousand lines at a time
    values = np.empty((min(n_frames, text.count("\n", at) + 1), n_channels))
    row_lines = np.empty(values.shape[0], dtype=np.int64)
    chunk: list[list[str]] = []
    n_rows = extra = 0
    extra_line = tab_line = None

    def flush():
        k0 = n_rows - len(chunk)
        try:
            block = np.array(chunk, dtype=float).reshape(len(chunk), n_channels)
        except ValueError:
            k = next(k for k, parts in enumerate(chunk) if _not_numbers(parts))
            raise _bad_value(source, chunk[k], int(row_lines[k0 + k]), k0 + k) from None
        if not np.all(np.isfinite(block)):
            k, c = (int(v) for v in np.argwhere(~np.isfinite(block))[0])
            raise MotionFormatError(f"{source}:{row_lines[k0 + k]}: frame {k0 + k}, value {c + 1}: expected a "
                                    f"finite number, found {chunk[k][c][:20]!r}")
        values[k0:n_rows] = block
        chunk.clear()

    for line_no, _, line in lines_from(text, at, no + 2, source=source):
        if n_rows >= n_frames:  # lines past the declared frames are counted, never converted
            extra += 1
            extra_line = extra_line or line_no
            if n_rows + extra > MAX_FRAMES:
                raise ResourceLimitError(f"{source}:{line_no}: frame lines: more than {MAX_FRAMES:,} is over the "
                                         f"limit of {MAX_FRAMES:,}; at most {MAX_FRAMES:,} are read (docs/limits.md)")
            continue
        if tab_line is None and "\t" in line.strip():
            tab_line = line_no
        parts = line.split()
        if len(parts) != n_channels:
            raise MotionFormatError(f"{source}:{line_no}: frame {n_rows} has {len(parts)} values; the hierarchy "
                                    f"declares {n_channels} channels")
        row_lines[n_rows] = line_no
        chunk.append(parts)
        n_rows += 1
        if len(chunk) >= _ROWS_AT_ONCE:
            flush()
    if chunk:
        flush()
    if tab_line is not None:
        quirk(strict, f"{source}:{tab_line}", "tabs between the frame values", "read them as spaces")
    if not n_rows:
        raise MotionFormatError(f"{source}:{tk.last_line}: expected {n_frames} frames (line {no}), found none "
                                "(file truncated?)")
    if n_rows < n_frames:
        quirk(strict, f"{source}:{tk.last_line}", f"expected {n_frames} frames (line {no}), found {n_rows} "
              "(file truncated?)", f"read the {n_rows} frames present")
    if extra:
        quirk(strict, f"{source}:{extra_line}",
              f"{extra} more frame line{'s' if extra > 1 else ''} than the {n_frames} declared on line {no}",
              f"read the {n_frames} declared frames, ignored the rest")
    return _to_motion(joints, values[:n_rows], frame_time, name or Path(source).stem, source)


def _not_numbers(parts):
    try:
        np.array(parts, dtype=float)
    except ValueError:
        return True
    return False


def _to_motion(joints, values, frame_time, name, source):
    n = values.shape[0]
    angle_cols, roots, others = [], np.zeros((n, 3)), dict[str, np.ndarray]()
    col = 0
    for j in joints:
        for ch in j.channels:
            if ch in POSITION_CHANNELS:
                if j.parent is None:
                    roots[:, "XYZ".index(ch[0])] = values[:, col]
                else:
                    others.setdefault(j.name, np.zeros((n, 3)))[:, "XYZ".index(ch[0])] = values[:, col]
            else:
                angle_cols.append(col)
            col += 1
    angles = values[:, angle_cols]
    unwrap_columns(np.deg2rad(angles, out=angles))
    try:
        skeleton = Skeleton(tuple(joints))
        return Motion(name, skeleton, skeleton.dof_names, angles.reshape(n, len(angle_cols)),
                      np.arange(n) * frame_time, 1.0 / frame_time, roots, joint_positions=others)
    except MotionError as exc:
        raise MotionFormatError(f"{source}: {exc}") from None


def read_bvh(path: StrPath, *, name: str | None = None, strict: bool = False) -> Motion:
    """Read a BVH file into a :class:`~snnctl.motion.model.Motion` (angles in radians).

    Parameters
    ----------
    path : str or Path
    name : str, optional
        Motion name (default: the file stem).
    strict : bool
        Refuse instead of warn about the quirks listed in the module docstring.

    Raises
    ------
    InputFileNotFoundError
        If ``path`` is not a file.
    MotionFormatError
        For any defect, naming file and line.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = tempfile.TemporaryDirectory()
    >>> p = pathlib.Path(d.name) / "hip.bvh"
    >>> text = "HIERARCHY\\nROOT Hip\\n{\\nOFFSET 0 0 0\\nCHANNELS 1 Zrotation\\n}\\n"
    >>> text += "MOTION\\nFrames: 2\\nFrame Time: 0.1\\n0\\n90\\n"
    >>> _ = p.write_text(text, encoding="utf-8")
    >>> m = read_bvh(p)
    >>> m.name, m.dof_names, np.degrees(m.dof("Hip.z")).tolist(), m.fps
    ('hip', ('Hip.z',), [0.0, 90.0], 10.0)
    >>> d.cleanup()
    >>> read_bvh("no-such.bvh")
    Traceback (most recent call last):
    ...
    snnctl.errors.InputFileNotFoundError: no-such.bvh: no such file
    """
    return parse_bvh(read_text(path, "BVH"), source=str(path), name=name, strict=strict)


def _fmt(values, digits):
    s = np.char.mod(f"%.{digits}f", values)
    s = np.char.rstrip(np.char.rstrip(s, "0"), ".")
    return np.where(s == "-0", "0", s)


def _padded(channels):
    """``channels`` with the rotation axes it lacks appended (in :data:`PAD_AXES` order)."""
    have = {c[0] for c in channels if c in ROTATION_CHANNELS}
    return tuple(channels) + tuple(f"{a}rotation" for a in PAD_AXES if a not in have)


def _check_writable(motion, arrays):
    worst = max((float(np.abs(a).max()) for a in arrays if a.size), default=0.0)
    if worst >= MAX_WRITTEN:
        raise MotionError(f"motion {motion.name!r}: a value of {worst:.3g} (an angle in degrees, a position or an "
                          f"offset) cannot be written as BVH text; at most {MAX_WRITTEN:g} in magnitude")


def format_bvh(motion: Motion) -> str:
    """Return the BVH text of ``motion`` (angles written in degrees, unwrapped).

    Every joint gets three rotation channels, the ones it lacks written as 0
    (see the module docstring), so that Blender's importer reads the file.

    Examples
    --------
    >>> from snnctl.motion.datasets import load_bundled
    >>> lines = [l.strip() for l in format_bvh(load_bundled("walk")).splitlines()]
    >>> lines[lines.index("JOINT RightKnee") + 3]
    'CHANNELS 3 Zrotation Xrotation Yrotation'
    """
    sk = motion.skeleton
    channels = {j.name: _padded(j.channels) for j in sk.joints if not j.end_site}
    root = sk.joints[0]
    if len(sk.roots) != 1:
        raise MotionError(f"motion {motion.name!r}: BVH needs exactly one root joint, the skeleton has "
                          f"{len(sk.roots)} ({', '.join(sk.roots)})")
    if np.any(motion.root_positions != 0) and not any(c in POSITION_CHANNELS for c in root.channels):
        channels[root.name] = POSITION_CHANNELS + channels[root.name]
    out = ["HIERARCHY"]
    kids: dict[str, list[Joint]] = {j.name: [] for j in sk.joints}
    for j in sk.joints:
        if j.parent is not None:
            kids[j.parent].append(j)

    def emit(j, depth):
        ind = "\t" * depth
        off = " ".join(format(v, ".10g") for v in j.offset)
        if j.end_site:
            out.extend([f"{ind}End Site", f"{ind}{{", f"{ind}\tOFFSET {off}", f"{ind}}}"])
            return
        out.append(f"{ind}{'ROOT' if j.parent is None else 'JOINT'} {j.name}")
        out.extend([f"{ind}{{", f"{ind}\tOFFSET {off}"])
        chans = channels[j.name]
        out.append(f"{ind}\tCHANNELS {len(chans)}" + "".join(f" {c}" for c in chans))
        for child in kids[j.name]:
            emit(child, depth + 1)
        out.append(f"{ind}}}")

    emit(root, 0)
    n = motion.n_frames
    cols = []  # per written channel: its values (None for a padded axis) and the digits they are written with
    for j in sk.joints:
        if j.end_site:
            continue
        own = set(j.channels)
        for ch in channels[j.name]:
            if ch in POSITION_CHANNELS:
                assert motion.root_positions is not None and motion.joint_positions is not None
                pos = motion.root_positions if j.parent is None else motion.joint_positions[j.name]
                cols.append((pos[:, "XYZ".index(ch[0])], 8))
            elif ch in own:
                cols.append((np.rad2deg(motion.dof(f"{j.name}.{ch[0].lower()}")), 8))
            else:
                cols.append((None, 0))
    frame_time = float(np.median(np.diff(motion.times))) if n > 1 else 1.0 / motion.fps
    out += ["MOTION", f"Frames: {n}", f"Frame Time: {frame_time!r}"]
    _check_writable(motion, [v for v, _ in cols if v is not None] + [np.array([j.offset for j in sk.joints])])
    if cols:
        rows = max(1, 200_000 // len(cols))  # frames formatted at a time: numpy's text arrays stay small
        for a in range(0, n, rows):
            m = min(rows, n - a)
            table = np.stack([np.full(m, "0") if v is None else _fmt(v[a:a + m], d) for v, d in cols], axis=1)
            out.extend(" ".join(row) for row in table)
    else:
        out.extend("" for _ in range(n))
    return "\n".join(out) + "\n"


def write_bvh(motion: Motion, path: StrPath) -> None:
    """Write ``motion`` as a BVH file, atomically (a temporary file, then a rename).

    Frames are written at the median frame step of ``motion.times``. A root
    translation is written as ``X/Y/Zposition`` channels on the root.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = tempfile.TemporaryDirectory()
    >>> p = pathlib.Path(d.name) / "hip.bvh"
    >>> text = "HIERARCHY\\nROOT Hip\\n{\\nOFFSET 0 0 0\\nCHANNELS 1 Zrotation\\n}\\n"
    >>> text += "MOTION\\nFrames: 2\\nFrame Time: 0.1\\n0\\n90\\n"
    >>> write_bvh(parse_bvh(text), p)
    >>> lines = p.read_text().splitlines()
    >>> lines[4].split(), lines[-2:]
    (['CHANNELS', '3', 'Zrotation', 'Xrotation', 'Yrotation'], ['0 0 0', '90 0 0'])
    >>> d.cleanup()
    """
    atomic_write_text(path, format_bvh(motion))
