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

**Limits.** ``Frame Time`` must lie in [:data:`MIN_FRAME_TIME`,
:data:`MAX_FRAME_TIME`] s; at most :data:`MAX_FRAMES` frames,
:data:`MAX_JOINTS` joints, :data:`MAX_VALUES` frame values in all,
:data:`MAX_DEPTH` levels of nesting and :data:`MAX_FILE_BYTES` bytes. The
hierarchy is read in time linear in its size.

Examples
--------
>>> from snnctl.motion.datasets import bundled_path
>>> m = read_bvh(bundled_path("cmu_01_01"))
>>> m.rotation_orders["LeftArm"], m.fps
('ZYX', 120.00048000192001)
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from snnctl._io import atomic_write_text
from snnctl._types import StrPath
from snnctl.errors import InputFileNotFoundError, MotionError, MotionFormatError, MotionWarning
from snnctl.motion.model import POSITION_CHANNELS, ROTATION_CHANNELS, Joint, Motion, Skeleton

__all__ = ["read_bvh", "write_bvh", "parse_bvh", "format_bvh", "PAD_AXES", "MIN_FRAME_TIME", "MAX_FRAME_TIME",
           "MAX_FRAMES", "MAX_JOINTS", "MAX_VALUES", "MAX_DEPTH", "MAX_FILE_BYTES"]

_CHANNELS = set(POSITION_CHANNELS + ROTATION_CHANNELS)

PAD_AXES = "ZXY"
"""Order in which :func:`format_bvh` appends the rotation axes a joint lacks (with value 0)."""

MIN_FRAME_TIME = 1e-4
"""Smallest accepted ``Frame Time`` in seconds (10,000 fps)."""

MAX_FRAME_TIME = 10.0
"""Largest accepted ``Frame Time`` in seconds."""

MAX_FRAMES = 1_000_000
"""Most frames a motion file may declare or hold (2.3 hours at 120 fps)."""

MAX_JOINTS = 100_000
"""Most joints (end sites included) in a hierarchy."""

MAX_VALUES = 100_000_000
"""Most frame values (frames × channels) in one file (800 MB as float64)."""

MAX_DEPTH = 200
"""Deepest nesting of joints in a hierarchy."""

MAX_FILE_BYTES = 1 << 30
"""Largest motion file read, in bytes (1 GiB)."""


def _quirk(strict, where, problem, action, stacklevel=3):
    """Warn that ``problem`` at ``where`` was handled by ``action``, or refuse it when ``strict``."""
    if strict:
        raise MotionFormatError(f"{where}: {problem} (refused: strict reading)")
    warnings.warn(MotionWarning(f"{where}: {problem}; {action}"), stacklevel=stacklevel)


def _read_text(path, kind):
    """Return the text of ``path``; clear errors for a missing, too large or non-UTF-8 file."""
    p = Path(path)
    if not p.is_file():
        raise InputFileNotFoundError(f"{path}: no such file")
    size = p.stat().st_size
    if size > MAX_FILE_BYTES:
        raise MotionFormatError(f"{path}: the file has {size} bytes; motion files of at most {MAX_FILE_BYTES} "
                                "bytes are read")
    data = p.read_bytes()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise MotionFormatError(f"{path}:{line}: not a UTF-8 text file (byte {exc.start}); "
                                f"expected a {kind} file") from None


def _sniff(text, expected=None):
    """A hint naming the format ``text`` looks like (if not ``expected``), for wrong-extension errors."""
    head = text.lstrip()[:200]
    if head.startswith("{") or head.startswith("["):
        return "" if expected == "json" else " (the file looks like JSON, e.g. a DeepMimic clip: use a .txt/.json name)"
    if head.startswith("HIERARCHY"):
        return "" if expected == "bvh" else " (the file looks like BVH: use a .bvh name)"
    if expected != "csv" and "," in head.split("\n", 1)[0]:
        return " (the file looks like CSV: use a .csv name)"
    return ""


class _Tokens:
    """Whitespace tokens of the HIERARCHY section, each with its 1-based line."""

    def __init__(self, lines, source):
        self.source = source
        self.items: list[tuple[str, int]] = []
        self.motion_line = None
        for no, line in enumerate(lines, start=1):
            parts = line.split()
            if parts and parts[0] == "MOTION":
                self.motion_line = no
                break
            self.items.extend((tok, no) for tok in parts)
        self.pos = 0
        self.last_line = len(lines)
        self.position_joints = []  # (joint, line) of non-root joints with position channels

    def error(self, message, line=None):
        if line is None:
            line = self.items[self.pos][1] if self.pos < len(self.items) else (self.motion_line or self.last_line)
        return MotionFormatError(f"{self.source}:{line}: {message}")

    def peek(self):
        return self.items[self.pos][0] if self.pos < len(self.items) else None

    def take(self, expected=None, *, what=None):
        """Consume one token; ``expected`` is a literal it must equal, ``what`` describes any token."""
        if self.pos >= len(self.items):
            where = "MOTION" if self.motion_line else "end of file"
            wanted = repr(expected) if expected else (what or "more of the hierarchy")
            raise self.error(f"expected {wanted}, found {where} (file truncated?)")
        tok, line = self.items[self.pos]
        if expected is not None and tok != expected:
            raise self.error(f"expected {expected!r}, found {tok!r}")
        self.pos += 1
        return tok

    def number(self, what):
        tok = self.take(what=what)
        try:
            value = float(tok)
        except ValueError:
            self.pos -= 1
            raise self.error(f"expected a number for {what}, found {tok!r}") from None
        if not np.isfinite(value):
            self.pos -= 1
            raise self.error(f"{what} must be finite, found {tok!r}")
        return value


def _parse_joint(tk, name, parent, joints, depth, names):
    if depth > MAX_DEPTH:
        raise tk.error(f"hierarchy nested more than {MAX_DEPTH} levels deep")
    if len(joints) >= MAX_JOINTS:
        raise tk.error(f"more than {MAX_JOINTS} joints in the hierarchy")
    tk.take("{")
    tk.take("OFFSET")
    offset = tuple(tk.number(f"OFFSET of {name!r}") for _ in range(3))
    tk.take("CHANNELS")
    count_tok = tk.take(what="a channel count")
    if not count_tok.isdigit():
        tk.pos -= 1
        raise tk.error(f"expected a channel count (0-6) after CHANNELS, found {count_tok!r}")
    count = int(count_tok)
    channels = []
    for k in range(count):
        ch = tk.peek()
        if ch is None:
            tk.take(what=f"channel {k + 1} of {count} of {name!r}")
        if ch not in _CHANNELS:
            raise tk.error(f"CHANNELS of {name!r} declares {count} channels, but channel {k + 1} is "
                           f"{ch!r}; expected one of {', '.join(sorted(_CHANNELS))}")
        channels.append(tk.take())
    if tk.peek() in _CHANNELS:
        raise tk.error(f"CHANNELS of {name!r} declares {count} channels but more channel names follow")
    if len(set(channels)) != len(channels):
        raise tk.error(f"joint {name!r} repeats a channel in {' '.join(channels)}")
    if name in names:
        raise tk.error(f"joint name {name!r} is used twice")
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
            _parse_joint(tk, tk.take(what="a joint name"), name, joints, depth + 1, names)
        elif tok == "End":
            tk.take()
            tk.take("Site")
            tk.take("{")
            tk.take("OFFSET")
            end_offset = tuple(tk.number(f"End Site OFFSET of {name!r}") for _ in range(3))
            tk.take("}")
            end_name = f"{name}_End"
            k = 2
            while end_name in names:
                end_name, k = f"{name}_End{k}", k + 1
            if len(joints) >= MAX_JOINTS:
                raise tk.error(f"more than {MAX_JOINTS} joints in the hierarchy")
            joints.append(Joint(end_name, name, end_offset, (), end_site=True))
            names.add(end_name)
        else:
            raise tk.error(f"expected 'JOINT', 'End Site' or '}}' in joint {name!r}, found {tok!r}")


def _parse_header_value(lines, no, key, source):
    if no > len(lines):
        raise MotionFormatError(f"{source}:{no}: expected {key!r}, found end of file (file truncated?)")
    line = lines[no - 1].strip()
    if not line.startswith(key):
        raise MotionFormatError(f"{source}:{no}: expected {key!r}, found {line[:40]!r}")
    return line[len(key):].strip()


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
    lines = text.splitlines()
    first = next((i for i, line in enumerate(lines) if line.strip()), None)
    if first is None:
        raise MotionFormatError(f"{source}:1: empty file; expected a BVH file starting with 'HIERARCHY'")
    if lines[first].split()[0] != "HIERARCHY":
        raise MotionFormatError(f"{source}:{first + 1}: expected 'HIERARCHY' (a BVH file), found "
                                f"{lines[first].strip()[:40]!r}{_sniff(text)}")
    if "\r\n" in text:
        line = text.count("\n", 0, text.index("\r\n")) + 1
        _quirk(strict, f"{source}:{line}", "CRLF (Windows) line endings", "read them as plain line ends")
    tk = _Tokens(lines, source)
    tk.take("HIERARCHY")
    tk.take("ROOT")
    joints: list[Joint] = []
    _parse_joint(tk, tk.take(what="a root joint name"), None, joints, 0, set())
    if tk.peek() is not None:
        tok = tk.peek()
        raise tk.error("a second ROOT is not supported" if tok == "ROOT" else f"expected 'MOTION', found {tok!r}")
    if tk.motion_line is None:
        raise MotionFormatError(f"{source}:{len(lines)}: expected 'MOTION' after the hierarchy, "
                                "found end of file (file truncated?)")
    if tk.position_joints:
        pj = [j for j, _ in tk.position_joints]
        shown = ", ".join(map(repr, pj[:3])) + (f" and {len(pj) - 3} more" if len(pj) > 3 else "")
        _quirk(strict, f"{source}:{tk.position_joints[0][1]}",
               f"{len(pj)} joint{'s' if len(pj) > 1 else ''} other than the root ({shown}) "
               f"{'have' if len(pj) > 1 else 'has'} position channels",
               "kept them as joint translations, written back on output and not fitted")
    no = tk.motion_line + 1
    frames_tok = _parse_header_value(lines, no, "Frames:", source)
    if not frames_tok.isdigit():
        raise MotionFormatError(f"{source}:{no}: expected a whole number of frames, found {frames_tok!r}")
    n_frames = int(frames_tok)
    if n_frames == 0:
        raise MotionFormatError(f"{source}:{no}: the file declares 0 frames; a motion needs at least one")
    if n_frames > MAX_FRAMES:
        raise MotionFormatError(f"{source}:{no}: the file declares {n_frames} frames; at most {MAX_FRAMES} are "
                                "read")
    n_channels = sum(len(j.channels) for j in joints)
    if n_frames * n_channels > MAX_VALUES:
        raise MotionFormatError(f"{source}:{no}: {n_frames} frames of {n_channels} channels is "
                                f"{n_frames * n_channels} values; at most {MAX_VALUES} are read")
    ft_tok = _parse_header_value(lines, no + 1, "Frame Time:", source)
    try:
        frame_time = float(ft_tok)
    except ValueError:
        frame_time = float("nan")
    if not (np.isfinite(frame_time) and frame_time > 0):
        raise MotionFormatError(f"{source}:{no + 1}: expected a positive Frame Time in seconds, found {ft_tok!r}")
    if not MIN_FRAME_TIME <= frame_time <= MAX_FRAME_TIME:
        raise MotionFormatError(f"{source}:{no + 1}: Frame Time {ft_tok} s is out of range; allowed: "
                                f"{MIN_FRAME_TIME:g} to {MAX_FRAME_TIME:g} s")

    start = no + 1  # 0-based index of the first frame line
    rows: list[list[str]] = []
    row_lines: list[int] = []
    tab_line = None
    for i in range(start, len(lines)):
        parts = lines[i].split()
        if parts:
            if len(rows) >= MAX_FRAMES:
                raise MotionFormatError(f"{source}:{i + 1}: more than {MAX_FRAMES} frame lines; at most "
                                        f"{MAX_FRAMES} are read")
            rows.append(parts)
            row_lines.append(i + 1)
            if tab_line is None and "\t" in lines[i].strip():
                tab_line = i + 1
    if tab_line is not None:
        _quirk(strict, f"{source}:{tab_line}", "tabs between the frame values",
               "read them as spaces")
    if not rows:
        raise MotionFormatError(f"{source}:{len(lines)}: expected {n_frames} frames (line {no}), found none "
                                "(file truncated?)")
    if len(rows) < n_frames:
        _quirk(strict, f"{source}:{len(lines)}", f"expected {n_frames} frames (line {no}), found {len(rows)} "
               "(file truncated?)", f"read the {len(rows)} frames present")
        n_frames = len(rows)
    if len(rows) > n_frames:
        extra = len(rows) - n_frames
        _quirk(strict, f"{source}:{row_lines[n_frames]}",
               f"{extra} more frame line{'s' if extra > 1 else ''} than the {n_frames} declared on line {no}",
               f"read the {n_frames} declared frames, ignored the rest")
        rows, row_lines = rows[:n_frames], row_lines[:n_frames]
    for k, (parts, line) in enumerate(zip(rows, row_lines)):
        if len(parts) != n_channels:
            raise MotionFormatError(f"{source}:{line}: frame {k} has {len(parts)} values; the hierarchy "
                                    f"declares {n_channels} channels")
    try:
        values = np.array(rows, dtype=float)
    except ValueError:
        for k, (parts, line) in enumerate(zip(rows, row_lines)):
            for c, tok in enumerate(parts):
                try:
                    float(tok)
                except ValueError:
                    raise MotionFormatError(f"{source}:{line}: frame {k}, value {c + 1}: expected a "
                                            f"number, found {tok[:20]!r}") from None
        raise MotionFormatError(f"{source}:{row_lines[0]}: frame values are not numbers") from None
    if not np.all(np.isfinite(values)):
        k, c = (int(v) for v in np.argwhere(~np.isfinite(values))[0])
        raise MotionFormatError(f"{source}:{row_lines[k]}: frame {k}, value {c + 1}: expected a finite "
                                f"number, found {rows[k][c]!r}")
    return _to_motion(joints, values.reshape(len(rows), n_channels), frame_time, name or Path(source).stem,
                      source)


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
    angles = np.unwrap(np.deg2rad(values[:, angle_cols]), axis=0) if n > 1 else np.deg2rad(values[:, angle_cols])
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
    """
    return parse_bvh(_read_text(path, "BVH"), source=str(path), name=name, strict=strict)


def _fmt(values, digits):
    s = np.char.mod(f"%.{digits}f", values)
    s = np.char.rstrip(np.char.rstrip(s, "0"), ".")
    return np.where(s == "-0", "0", s)


def _padded(channels):
    """``channels`` with the rotation axes it lacks appended (in :data:`PAD_AXES` order)."""
    have = {c[0] for c in channels if c in ROTATION_CHANNELS}
    return tuple(channels) + tuple(f"{a}rotation" for a in PAD_AXES if a not in have)


def format_bvh(motion: Motion) -> str:
    """Return the BVH text of ``motion`` (angles written in degrees, unwrapped).

    Every joint gets three rotation channels, the ones it lacks written as 0
    (see the module docstring), so that Blender's importer reads the file.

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
    cols = []
    zeros = np.full(n, "0")
    for j in sk.joints:
        if j.end_site:
            continue
        own = set(j.channels)
        for ch in channels[j.name]:
            if ch in POSITION_CHANNELS:
                assert motion.root_positions is not None and motion.joint_positions is not None
                pos = motion.root_positions if j.parent is None else motion.joint_positions[j.name]
                cols.append(_fmt(pos[:, "XYZ".index(ch[0])], 8))
            elif ch in own:
                cols.append(_fmt(np.rad2deg(motion.dof(f"{j.name}.{ch[0].lower()}")), 8))
            else:
                cols.append(zeros)
    frame_time = float(np.median(np.diff(motion.times))) if n > 1 else 1.0 / motion.fps
    out += ["MOTION", f"Frames: {n}", f"Frame Time: {frame_time!r}"]
    if cols:
        table = np.stack(cols, axis=1)
        out.extend(" ".join(row) for row in table)
    else:
        out.extend("" for _ in range(n))
    return "\n".join(out) + "\n"


def write_bvh(motion: Motion, path: StrPath) -> None:
    """Write ``motion`` as a BVH file, atomically (a temporary file, then a rename).

    Frames are written at the median frame step of ``motion.times``. A root
    translation is written as ``X/Y/Zposition`` channels on the root.
    """
    atomic_write_text(path, format_bvh(motion))
