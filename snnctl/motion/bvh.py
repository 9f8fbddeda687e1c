"""Read and write BVH (Biovision Hierarchy) motion files.

The parser is written by hand rather than taken from a BVH library. Of the PyPI
candidates, ``bvhio`` 1.5.4 pins ``pyglm==2.8.2`` and ``spatial-transform==1.3.3``
exactly; ``pybvh`` 0.9.0 assumes six channels on the root and three on every other
joint (not "any channel order and count"), silently snaps ``Frame Time`` to ``1/N``
(breaking an exact round trip) and reports bad input as ``ValueError`` without
line numbers; ``bvh`` 0.3 (2017) is unmaintained and has no writer. BVH is a small
format, and owning the parser gives :class:`~snnctl.errors.MotionFormatError`
with file and line for every defect.

What is supported: one ``ROOT``; any number of joints; any number and order of
rotation channels per joint (the order is the joint's intrinsic Euler order);
position channels on the root only (kept as ``Motion.root_positions``);
``End Site`` blocks (kept as end-site joints named ``<Parent>_End``); one frame
per line. Angles are stored in radians and unwrapped; :func:`write_bvh` writes
the unwrapped values, so an angle read as ``-179`` after ``179`` is written back
as ``181`` (the same rotation).

Examples
--------
>>> from snnctl.motion.datasets import bundled_path
>>> m = read_bvh(bundled_path("cmu_01_01"))
>>> m.rotation_orders["LeftArm"], m.fps
('ZYX', 120.00048000192001)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from snnctl._io import atomic_write_text
from snnctl.errors import InputFileNotFoundError, MotionError, MotionFormatError
from snnctl.motion.model import POSITION_CHANNELS, ROTATION_CHANNELS, Joint, Motion, Skeleton

__all__ = ["read_bvh", "write_bvh", "parse_bvh", "format_bvh"]

_CHANNELS = set(POSITION_CHANNELS + ROTATION_CHANNELS)


def _read_text(path, kind):
    """Return the text of ``path``; clear errors for a missing or non-UTF-8 file."""
    p = Path(path)
    if not p.is_file():
        raise InputFileNotFoundError(f"{path}: no such file")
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
        self.items = []
        self.motion_line = None
        for no, line in enumerate(lines, start=1):
            parts = line.split()
            if parts and parts[0] == "MOTION":
                self.motion_line = no
                break
            self.items.extend((tok, no) for tok in parts)
        self.pos = 0
        self.last_line = len(lines)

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


def _parse_joint(tk, name, parent, joints, depth):
    if depth > 200:
        raise tk.error("hierarchy nested more than 200 levels deep")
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
    if parent is not None and any(c in POSITION_CHANNELS for c in channels):
        raise tk.error(f"joint {name!r} has position channels; only the root may have them")
    if len(set(channels)) != len(channels):
        raise tk.error(f"joint {name!r} repeats a channel in {' '.join(channels)}")
    if any(j.name == name for j in joints):
        raise tk.error(f"joint name {name!r} is used twice")
    joints.append(Joint(name, parent, offset, tuple(channels)))
    while True:
        tok = tk.peek()
        if tok is None:
            tk.take(what=f"'JOINT', 'End Site' or '}}' in joint {name!r}")
        if tok == "}":
            tk.take()
            return
        if tok == "JOINT":
            tk.take()
            _parse_joint(tk, tk.take(what="a joint name"), name, joints, depth + 1)
        elif tok == "End":
            tk.take()
            tk.take("Site")
            tk.take("{")
            tk.take("OFFSET")
            end_offset = tuple(tk.number(f"End Site OFFSET of {name!r}") for _ in range(3))
            tk.take("}")
            end_name = f"{name}_End"
            k = 2
            while any(j.name == end_name for j in joints):
                end_name, k = f"{name}_End{k}", k + 1
            joints.append(Joint(end_name, name, end_offset, (), end_site=True))
        else:
            raise tk.error(f"expected 'JOINT', 'End Site' or '}}' in joint {name!r}, found {tok!r}")


def _parse_header_value(lines, no, key, source):
    if no > len(lines):
        raise MotionFormatError(f"{source}:{no}: expected {key!r}, found end of file (file truncated?)")
    line = lines[no - 1].strip()
    if not line.startswith(key):
        raise MotionFormatError(f"{source}:{no}: expected {key!r}, found {line[:40]!r}")
    return line[len(key):].strip()


def parse_bvh(text, *, source="<string>", name=None):
    """Parse BVH ``text`` into a :class:`~snnctl.motion.model.Motion`.

    Parameters
    ----------
    text : str
        The whole file.
    source : str
        File name used in error messages.
    name : str, optional
        Motion name (default: the stem of ``source``).

    Raises
    ------
    MotionFormatError
        With ``source:line`` and what was expected.
    """
    lines = text.splitlines()
    first = next((i for i, l in enumerate(lines) if l.strip()), None)
    if first is None:
        raise MotionFormatError(f"{source}:1: empty file; expected a BVH file starting with 'HIERARCHY'")
    if lines[first].split()[0] != "HIERARCHY":
        raise MotionFormatError(f"{source}:{first + 1}: expected 'HIERARCHY' (a BVH file), found "
                                f"{lines[first].strip()[:40]!r}{_sniff(text)}")
    tk = _Tokens(lines, source)
    tk.take("HIERARCHY")
    tk.take("ROOT")
    joints = []
    _parse_joint(tk, tk.take(what="a root joint name"), None, joints, 0)
    if tk.peek() is not None:
        tok = tk.peek()
        raise tk.error("a second ROOT is not supported" if tok == "ROOT" else f"expected 'MOTION', found {tok!r}")
    if tk.motion_line is None:
        raise MotionFormatError(f"{source}:{len(lines)}: expected 'MOTION' after the hierarchy, "
                                "found end of file (file truncated?)")
    no = tk.motion_line + 1
    frames_tok = _parse_header_value(lines, no, "Frames:", source)
    if not frames_tok.isdigit():
        raise MotionFormatError(f"{source}:{no}: expected a whole number of frames, found {frames_tok!r}")
    n_frames = int(frames_tok)
    if n_frames == 0:
        raise MotionFormatError(f"{source}:{no}: the file declares 0 frames; a motion needs at least one")
    ft_tok = _parse_header_value(lines, no + 1, "Frame Time:", source)
    try:
        frame_time = float(ft_tok)
    except ValueError:
        frame_time = float("nan")
    if not (np.isfinite(frame_time) and frame_time > 0):
        raise MotionFormatError(f"{source}:{no + 1}: expected a positive Frame Time in seconds, found {ft_tok!r}")

    start = no + 1  # 0-based index of the first frame line
    rows, row_lines = [], []
    for i in range(start, len(lines)):
        parts = lines[i].split()
        if parts:
            rows.append(parts)
            row_lines.append(i + 1)
    n_channels = sum(len(j.channels) for j in joints)
    if len(rows) < n_frames:
        raise MotionFormatError(f"{source}:{len(lines)}: expected {n_frames} frames (line {no}), found "
                                f"{len(rows)} (file truncated?)")
    if len(rows) > n_frames:
        raise MotionFormatError(f"{source}:{row_lines[n_frames]}: more frame lines than the {n_frames} "
                                f"declared on line {no}")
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
    return _to_motion(joints, values, frame_time, name or Path(source).stem, source)


def _to_motion(joints, values, frame_time, name, source):
    n = values.shape[0]
    angle_cols, roots = [], np.zeros((n, 3))
    col = 0
    for j in joints:
        for ch in j.channels:
            if ch in POSITION_CHANNELS:
                roots[:, "XYZ".index(ch[0])] = values[:, col]
            else:
                angle_cols.append(col)
            col += 1
    angles = np.unwrap(np.deg2rad(values[:, angle_cols]), axis=0) if n > 1 else np.deg2rad(values[:, angle_cols])
    try:
        skeleton = Skeleton(tuple(joints))
        return Motion(name, skeleton, skeleton.dof_names, angles.reshape(n, len(angle_cols)),
                      np.arange(n) * frame_time, 1.0 / frame_time, roots)
    except MotionError as exc:
        raise MotionFormatError(f"{source}: {exc}") from None


def read_bvh(path, *, name=None):
    """Read a BVH file into a :class:`~snnctl.motion.model.Motion` (angles in radians).

    Parameters
    ----------
    path : str or Path
    name : str, optional
        Motion name (default: the file stem).

    Raises
    ------
    InputFileNotFoundError
        If ``path`` is not a file.
    MotionFormatError
        For any defect, naming file and line.
    """
    return parse_bvh(_read_text(path, "BVH"), source=str(path), name=name)


def _fmt(values, digits):
    s = np.char.mod(f"%.{digits}f", values)
    s = np.char.rstrip(np.char.rstrip(s, "0"), ".")
    return np.where(s == "-0", "0", s)


def format_bvh(motion):
    """Return the BVH text of ``motion`` (angles written in degrees, unwrapped)."""
    sk = motion.skeleton
    channels = {j.name: j.channels for j in sk.joints}
    root = sk.joints[0]
    if len(sk.roots) != 1:
        raise MotionError(f"motion {motion.name!r}: BVH needs exactly one root joint, the skeleton has "
                          f"{len(sk.roots)} ({', '.join(sk.roots)})")
    if np.any(motion.root_positions != 0) and not any(c in POSITION_CHANNELS for c in root.channels):
        channels[root.name] = POSITION_CHANNELS + root.channels
    out = ["HIERARCHY"]
    kids = {j.name: [] for j in sk.joints}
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
    for j in sk.joints:
        for ch in channels[j.name]:
            if ch in POSITION_CHANNELS:
                cols.append(_fmt(motion.root_positions[:, "XYZ".index(ch[0])], 8))
            else:
                cols.append(_fmt(np.rad2deg(motion.dof(f"{j.name}.{ch[0].lower()}")), 8))
    frame_time = float(np.median(np.diff(motion.times))) if n > 1 else 1.0 / motion.fps
    out += ["MOTION", f"Frames: {n}", f"Frame Time: {frame_time!r}"]
    if cols:
        table = np.stack(cols, axis=1)
        out.extend(" ".join(row) for row in table)
    else:
        out.extend("" for _ in range(n))
    return "\n".join(out) + "\n"


def write_bvh(motion, path):
    """Write ``motion`` as a BVH file, atomically (a temporary file, then a rename).

    Frames are written at the median frame step of ``motion.times``. A root
    translation is written as ``X/Y/Zposition`` channels on the root.
    """
    atomic_write_text(path, format_bvh(motion))
