"""The resource limits snnctl enforces before it starts work (listed with their reasons in ``docs/limits.md``).

Each limit is checked where the input enters — the word parser, the graph compiler, the simulator's entry point,
the whole-character fit, every motion reader, the keyframe reader, standard input — and a job over it is refused
at once with :class:`~snnctl.errors.ResourceLimitError`, naming the file, the quantity, its value, the limit and
what to do instead. The readers check their sizes from what a file declares or counts (a header's frame count
and frame time, a table's columns and time column, a glTF accessor's count) before they allocate the arrays that
size would cost.

Examples
--------
>>> check_limit("neurons of the word", 35, MAX_NEURONS)
>>> check_limit("neurons of the word", 20_000, MAX_NEURONS)
Traceback (most recent call last):
...
snnctl.errors.ResourceLimitError: neurons of the word: 20,000 is over the limit of 10,000
>>> check_motion_size("long.csv", frames=3, duration=1e6, dofs=1)
Traceback (most recent call last):
...
snnctl.errors.ResourceLimitError: long.csv: duration of the motion: 1,000,000 s is over the limit of 240 s; ...
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import IO, Any

import numpy as np

from snnctl.errors import InputFileNotFoundError, MotionFormatError, ResourceLimitError, SnnctlError

__all__ = ["MAX_WORD_CHARS", "MAX_NEURONS", "MAX_SYNAPSES", "MAX_STEPS", "MAX_RECORD_BYTES", "MAX_TEXT_BYTES",
           "MAX_MOTION_BYTES", "MAX_LINE_CHARS", "MAX_FRAMES", "MIN_FRAME_TIME", "MAX_FRAME_TIME", "MAX_FPS",
           "MIN_FPS", "MAX_DURATION", "MAX_JOINTS", "MAX_DOFS", "MAX_DEPTH", "MAX_VALUES", "MAX_DOF_SECONDS",
           "MAX_WRITTEN", "MAX_JSON_BYTES", "MAX_JSON_DEPTH", "MAX_KEYFRAMES", "MAX_KEYFRAME_BYTES", "MAX_KEY_DEG",
           "cpu_count", "check_limit",
           "record_bytes", "check_frame_time", "check_fps", "check_duration", "check_motion_size", "check_dof_seconds",
           "read_bytes",
           "read_stream", "json_depth", "load_json"]

# --- words, networks, simulations ------------------------------------------------------------------------------

#: Characters of one word's text (the largest genome word has under 400; a hand-written word may be longer).
MAX_WORD_CHARS = 100_000
#: Neurons of one word's network (eN, dN, PSI and MN together).
MAX_NEURONS = 10_000
#: Synapses of one word's network (motor, static, presynaptic, speed and actuation synapses).
MAX_SYNAPSES = 200_000
#: Time steps of one simulation (10,000 s at the default 1 ms step).
MAX_STEPS = 10_000_000
#: Bytes one simulation may take for what it records, counted per step: 16 per controller (θ and θd), 8 per
#: neuron for spikes (a boolean raster, then the index arrays of the spike trains made from it) and 16 per neuron
#: and recorded state variable. ``validation/bench_limits.py`` measures the peak of a run at this limit.
MAX_RECORD_BYTES = 512 * 2**20
#: Bytes of a word file or of standard input (a word of :data:`MAX_WORD_CHARS` characters is at most 400 KB of
#: UTF-8; the word parser then applies its own character limit).
MAX_TEXT_BYTES = 2**20

# --- motion files (every reader: BVH, CSV tables, DeepMimic, glTF/GLB) -----------------------------------------

#: Bytes of one motion file. A four-minute take of the 31-joint CMU skeleton at 120 fps (2.8 million values) is
#: about 22 MB of BVH (as the bundled 4-s excerpt of CMU 01_01); a file of 128 MiB is read in well under 1 GB.
MAX_MOTION_BYTES = 128 * 2**20
#: Characters of one line of a text motion file (a frame line of 10,000 joints x 6 channels written with 15
#: digits is about 1 MB); a longer line is refused before it is split into values.
MAX_LINE_CHARS = 4 * 2**20
#: Frames of one motion (a take of the longest duration at 4,167 fps).
MAX_FRAMES = 1_000_000
#: Smallest frame time (s): 10,000 frames per second, ten times a fast mocap system.
MIN_FRAME_TIME = 1e-4
#: Largest frame time (s): a pose every 10 s is already a slide show.
MAX_FRAME_TIME = 10.0
#: Highest frame rate (1 / :data:`MIN_FRAME_TIME`), also for ``snnctl synthesize --fps``.
MAX_FPS = 1.0 / MIN_FRAME_TIME
#: Lowest frame rate (1 / :data:`MAX_FRAME_TIME`).
MIN_FPS = 1.0 / MAX_FRAME_TIME
#: Duration of one motion (s): a four-minute take. Fitting, reconstructing and synthesizing resample every DOF onto
#: the 1 ms grid and a fit's search simulates its candidates over the whole clip: fitting one DOF costs about
#: 1.5 MB per second of the clip besides the program's 0.3 GB (0.63 GB at the limit), and at 600 s a fit's batch
#: is over :data:`MAX_RECORD_BYTES`. Cut longer takes.
MAX_DURATION = 240.0
#: Joints of one skeleton, end sites included. A full-body rig with fingers has 50 to 100, a production rig with
#: a face a few hundred; a flat hierarchy of 10,000 joints with an end site each is read in about a second.
MAX_JOINTS = 30_000
#: Rotation DOFs of one motion (three per joint).
MAX_DOFS = 3 * MAX_JOINTS
#: Deepest nesting of joints in a hierarchy.
MAX_DEPTH = 200
#: Values of one motion: frames x channels (80 MB as float64). A four-minute take of the CMU skeleton (96
#: channels) at 120 fps has 2.8 million.
MAX_VALUES = 10_000_000
#: DOFs x duration (s) that one fit, reconstruction or synthesis works on (not a reader's limit). A fit keeps
#: every DOF's task on the 1 ms grid while it searches (about 40 KB per DOF and second of the clip with what it
#: keeps of each finished DOF: 0.25 GB at the limit, besides the search of the DOF it is fitting). Every DOF of
#: the 93-DOF CMU skeleton for 64 s, of the 31-DOF DeepMimic humanoid for 193 s, or 25 DOFs for the longest clip.
MAX_DOF_SECONDS = 6_000.0

#: Largest value (in magnitude) written as BVH text: values are written with every digit before the point, so
#: 1e300 would take 300 characters (10 million of them 3 GB).
MAX_WRITTEN = 1e15

# --- JSON (DeepMimic clips, glTF, keyframe tables) -------------------------------------------------------------

#: Bytes of one JSON document. Python's parser takes up to about 12 bytes of memory per byte of JSON (a list of
#: small numbers); a DeepMimic clip this size holds 70,000 frames (39 minutes at 30 fps).
MAX_JSON_BYTES = 32 * 2**20
#: Deepest nesting of arrays and objects (a DeepMimic clip has 3 levels, a keyframe table 3, a glTF file about 6).
MAX_JSON_DEPTH = 64

# --- keyframe tables (snnctl synthesize) ---------------------------------------------------------------------

#: Keyframes of one table (a key every frame of 30 DOFs for 110 s at 30 fps).
MAX_KEYFRAMES = 100_000
#: Bytes of one keyframe table (about 40 bytes a keyframe).
MAX_KEYFRAME_BYTES = 8 * 2**20
#: Largest keyframe angle in magnitude, in degrees: nearly 280 turns, more than any joint or spinning root needs.
MAX_KEY_DEG = 100_000.0

#: JSON integers longer than this many characters become floats (``inf`` past 308 digits) instead of ``int``:
#: Python refuses to convert more than 4,300 digits, and no file needs more than a float holds.
_JSON_INT_CHARS = 300


def cpu_count() -> int:
    """CPUs this process may use (its affinity mask where the platform has one).

    Examples
    --------
    >>> cpu_count() >= 1
    True
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _show(x: float, unit: str = "") -> str:
    """``x`` for a message: whole numbers with thousands separators, others to 4 significant digits.

    >>> _show(20_000), _show(1e6, "s"), _show(1e-9, "s"), _show(0.25), _show(40579.7)
    ('20,000', '1,000,000 s', '1e-09 s', '0.25', '40,580')
    """
    if isinstance(x, int) or (isinstance(x, float) and math.isfinite(x) and x == int(x) and abs(x) < 1e15):
        text = f"{int(x):,}"
    elif isinstance(x, float) and math.isfinite(x) and 1000 <= abs(x) < 1e15:
        text = f"{x:,.0f}"
    else:
        text = f"{x:.4g}"
    return f"{text} {unit}" if unit else text


def check_limit(what: str, value: float, limit: float, hint: str = "", *, source: str | None = None,
                unit: str = "") -> None:
    """Raise :class:`ResourceLimitError` if ``value`` is over ``limit`` (or not a number).

    ``what`` names the quantity, ``source`` the file, ``unit`` the unit of both numbers, ``hint`` what to do
    instead.

    Examples
    --------
    >>> check_limit("frames of the motion", 100, MAX_FRAMES)
    >>> check_limit("DOFs", 500, 300, "keep fewer joints", source="take.bvh")
    Traceback (most recent call last):
    ...
    snnctl.errors.ResourceLimitError: take.bvh: DOFs: 500 is over the limit of 300; keep fewer joints
    """
    if not value <= limit:
        where = f"{source}: " if source else ""
        raise ResourceLimitError(f"{where}{what}: {_show(value, unit)} is over the limit of {_show(limit, unit)}"
                                 + (f"; {hint}" if hint else ""))


def record_bytes(n_controllers: int, n_steps: int, n_neurons: int, *, spikes: bool = True,
                 n_variables: int = 0) -> int:
    """Bytes a simulation records (see :data:`MAX_RECORD_BYTES`).

    Examples
    --------
    >>> record_bytes(1, 1000, 35)
    296000
    """
    per_step = 16 * n_controllers + n_neurons * ((8 if spikes else 0) + 16 * n_variables)
    return int(n_steps) * per_step


def check_frame_time(frame_time: float, *, source: str, what: str = "frame time") -> None:
    """Refuse a frame time (s) that is not a positive number (:class:`MotionFormatError`) or outside
    [:data:`MIN_FRAME_TIME`, :data:`MAX_FRAME_TIME`] (:class:`ResourceLimitError`).

    Examples
    --------
    >>> check_frame_time(1 / 120, source="a.bvh")
    >>> check_frame_time(60, source="a.bvh", what="Frame Time")
    Traceback (most recent call last):
    ...
    snnctl.errors.ResourceLimitError: a.bvh: Frame Time: 60 s is over the limit of 10 s; at least 0.1 frames per...
    """
    if not (math.isfinite(frame_time) and frame_time > 0):
        raise MotionFormatError(f"{source}: {what}: expected a positive number of seconds, found {frame_time!r}")
    if frame_time < MIN_FRAME_TIME:
        raise ResourceLimitError(f"{source}: {what}: {_show(frame_time, 's')} is under the limit of "
                                 f"{_show(MIN_FRAME_TIME, 's')} ({_show(MAX_FPS)} frames per second); resample "
                                 "the motion to a lower frame rate")
    check_limit(what, frame_time, MAX_FRAME_TIME, f"at least {_show(MIN_FPS)} frames per second are read: give "
                "the frames their real times", source=source, unit="s")


def check_fps(fps: float, *, source: str = "", what: str = "frame rate") -> None:
    """Refuse a frame rate outside [:data:`MIN_FPS`, :data:`MAX_FPS`] (a non-positive one as
    :class:`~snnctl.errors.MotionError`).

    Examples
    --------
    >>> check_fps(1e9, what="--fps")
    Traceback (most recent call last):
    ...
    snnctl.errors.ResourceLimitError: --fps: 1,000,000,000 fps is over the limit of 10,000 fps; ...
    """
    where = f"{source}: " if source else ""
    if not (math.isfinite(fps) and fps > 0):
        from snnctl.errors import MotionError

        raise MotionError(f"{where}{what}: expected a positive number of frames per second, found {fps!r}")
    if fps < MIN_FPS:
        raise ResourceLimitError(f"{where}{what}: {_show(fps)} is under the limit of {_show(MIN_FPS)} frames per "
                                 f"second (a frame every {_show(MAX_FRAME_TIME, 's')}); give a higher rate")
    check_limit(what, fps, MAX_FPS, "give a lower rate (the controllers themselves run at 1,000 steps a second)",
                source=source or None, unit="fps")


def check_duration(duration: float, *, source: str = "", what: str = "duration of the motion") -> None:
    """Refuse a duration (s) over :data:`MAX_DURATION`.

    Examples
    --------
    >>> check_duration(1e9, what="--duration")
    Traceback (most recent call last):
    ...
    snnctl.errors.ResourceLimitError: --duration: 1,000,000,000 s is over the limit of 240 s; ...
    """
    check_limit(what, duration, MAX_DURATION, f"cut the motion into takes of at most {_show(MAX_DURATION, 's')} "
                "(docs/limits.md)", source=source or None, unit="s")


def check_motion_size(source: str, *, frames: int, duration: float, dofs: int, values: int | None = None) -> None:
    """Refuse a motion over the limits, from what its file declares, before its arrays are built.

    Parameters
    ----------
    source : str
        The file, for the message.
    frames, duration, dofs : int, float, int
        Frames, time from the first to the last frame (s) and rotation DOFs.
    values : int, optional
        The numbers its frames hold (default ``frames * dofs``): every channel of a BVH, every column of a
        table, every key value of a glTF file.

    Examples
    --------
    >>> check_motion_size("walk.bvh", frames=40, duration=1.3, dofs=28)
    >>> check_motion_size("long.bvh", frames=100, duration=1e4, dofs=3)
    Traceback (most recent call last):
    ...
    snnctl.errors.ResourceLimitError: long.bvh: duration of the motion: 10,000 s is over the limit of 240 s; cut the ...
    """
    cut = f"cut it into takes of at most {_show(MAX_DURATION, 's')} (docs/limits.md)"
    check_limit("frames of the motion", frames, MAX_FRAMES, "resample it to a lower frame rate or " + cut,
                source=source)
    check_duration(duration, source=source)
    check_limit("DOFs of the motion", dofs, MAX_DOFS, "keep fewer joints", source=source)
    check_limit("values of the motion (frames x channels)", frames * dofs if values is None else values, MAX_VALUES,
                "resample it to a lower frame rate, keep fewer joints or " + cut, source=source)


def check_dof_seconds(source: str, *, dofs: int, duration: float, what: str = "fit") -> None:
    """Refuse a fit, reconstruction or synthesis of ``dofs`` DOFs over ``duration`` seconds above
    :data:`MAX_DOF_SECONDS`, before the DOFs are resampled to the 1 ms grid.

    Readers do not apply it: a long take with many DOFs can still be read, converted and fitted a few DOFs at a
    time (``--dofs``).

    Examples
    --------
    >>> check_dof_seconds("walk", dofs=28, duration=1.3)
    >>> check_dof_seconds("take.bvh", dofs=93, duration=120.0)
    Traceback (most recent call last):
    ...
    snnctl.errors.ResourceLimitError: take.bvh: DOF-seconds of the fit ...: 11,160 is over the limit of 6,000; ...
    """
    check_limit(f"DOF-seconds of the {what} (DOFs x duration, each DOF resampled at 1 ms)", dofs * duration,
                MAX_DOF_SECONDS, "choose fewer DOFs (--dofs) or a shorter excerpt (docs/limits.md)", source=source)


def read_bytes(path: str | os.PathLike[str], limit: int, *, what: str, hint: str = "") -> bytes:
    """The bytes of file ``path``; a file over ``limit`` bytes is refused before it is read.

    ``what`` names the file's kind for the message (``"motion file"``).

    Examples
    --------
    >>> import tempfile
    >>> p = Path(tempfile.mkdtemp()) / "a.txt"
    >>> _ = p.write_bytes(b"12345")
    >>> read_bytes(p, 10, what="text file")
    b'12345'
    >>> read_bytes(p, 4, what="text file")
    Traceback (most recent call last):
    ...
    snnctl.errors.ResourceLimitError: ...a.txt: size of the text file: 5 bytes is over the limit of 4 bytes
    """
    p = Path(path)
    if not p.is_file():
        raise InputFileNotFoundError(f"{path}: no such file")
    size = p.stat().st_size
    check_limit(f"size of the {what}", size, limit, hint, source=str(path), unit="bytes")
    with p.open("rb") as fh:
        data = fh.read(size + 1)  # read(n) sets n bytes aside first: the file's size, not the limit
        if len(data) > size:  # it grew since it was measured: read on, but only to the limit
            data += fh.read(limit + 1 - len(data))
    check_limit(f"size of the {what}", len(data), limit, hint, source=str(path), unit="bytes")
    return data


def read_stream(stream: IO[bytes], limit: int, *, source: str, what: str, hint: str = "") -> bytes:
    """At most ``limit`` bytes of a binary stream (standard input); more is refused without reading it all.

    Examples
    --------
    >>> import io
    >>> read_stream(io.BytesIO(b"x" * 10), 5, source="<stdin>", what="standard input")
    Traceback (most recent call last):
    ...
    snnctl.errors.ResourceLimitError: <stdin>: size of the standard input: more than the limit of 5 bytes
    """
    data = stream.read(limit + 1)
    if len(data) > limit:
        raise ResourceLimitError(f"{source}: size of the {what}: more than the limit of {_show(limit, 'bytes')}"
                                 + (f"; {hint}" if hint else ""))
    return data


_CHUNK = 1 << 22
_OPEN = (ord("["), ord("{"))
_CLOSE = (ord("]"), ord("}"))


def _escaped(data: np.ndarray, i: int) -> bool:
    """Whether the quote at ``data[i]`` follows an odd number of backslashes (scanned back in blocks)."""
    k = i
    while k > 0:
        lo = max(0, k - 4096)
        other = np.flatnonzero(data[lo:k] != 92)
        if other.size:
            k = lo + int(other[-1]) + 1
            break
        k = lo
    return (i - k) % 2 == 1


def json_depth(data: bytes, stop: int = MAX_JSON_DEPTH) -> int:
    """The deepest nesting of arrays and objects in JSON ``data`` (brackets inside strings do not count).

    Linear in the size, without recursion, in chunks of 4 MB; returns as soon as the depth exceeds ``stop``.

    Examples
    --------
    >>> json_depth(b'{"a": [1, [2, "[[["]]}')
    3
    """
    arr = np.frombuffer(data, dtype=np.uint8)
    escapes = b"\\" in data
    depth = best = 0
    in_string = False
    for start in range(0, arr.size, _CHUNK):
        chunk = arr[start:start + _CHUNK]
        quotes = np.flatnonzero(chunk == 34)
        if escapes and quotes.size:  # a quote after an odd run of backslashes is inside a string
            other = np.flatnonzero(chunk != 92)
            j = np.searchsorted(other, quotes) - 1
            odd = (quotes - np.where(j >= 0, other[np.maximum(j, 0)], -1) - 1) % 2 == 1
            for k in np.flatnonzero(j < 0):  # the run reaches back into the chunk before
                odd[k] = _escaped(arr, start + int(quotes[k]))
            quotes = quotes[~odd]
        marks = np.flatnonzero((chunk == _OPEN[0]) | (chunk == _OPEN[1]) | (chunk == _CLOSE[0])
                               | (chunk == _CLOSE[1]))
        outside = (np.searchsorted(quotes, marks) + in_string) % 2 == 0
        kinds = chunk[marks[outside]]
        if kinds.size:
            run = np.cumsum(np.where((kinds == _OPEN[0]) | (kinds == _OPEN[1]), 1, -1)) + depth
            best = max(best, int(run.max()))
            depth = int(run[-1])
            if best > stop:
                return best
        in_string = (int(in_string) + int(quotes.size)) % 2 == 1
    return best


class _HugeNumber(float):
    """A JSON number too large for a float: ``inf``, its repr saying how many digits it had."""

    digits: int

    def __new__(cls, text: str) -> _HugeNumber:
        obj = super().__new__(cls, float(text))
        obj.digits = len(text.lstrip("-"))
        return obj

    def __repr__(self) -> str:
        return f"a number of {self.digits:,} digits"

    __str__ = __repr__


def _json_int(text: str) -> int | float:
    return int(text) if len(text) <= _JSON_INT_CHARS else _HugeNumber(text)


def _json_float(text: str) -> float:
    x = float(text)
    return _HugeNumber(text) if math.isinf(x) else x


class _DuplicateKey(Exception):
    pass


def _json_object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out = dict(pairs)
    if len(out) != len(pairs):
        seen: set[str] = set()
        for key, _ in pairs:
            if key in seen:
                raise _DuplicateKey(key)
            seen.add(key)
    return out


def load_json(data: str | bytes, *, source: str, what: str, hint: str = "", limit: int = MAX_JSON_BYTES,
              error: type[SnnctlError] = MotionFormatError) -> Any:
    """Parse JSON ``data`` within the limits: at most ``limit`` bytes and :data:`MAX_JSON_DEPTH` levels, no
    object with a key twice, integers of thousands of digits kept as ``inf`` (Python would refuse to convert them).

    ``what`` names what the document should be (``"a DeepMimic clip"``) and ``hint`` is appended to a syntax
    error; a malformed document raises ``error``, an over-large one :class:`ResourceLimitError`. A UTF-8 byte
    order mark is skipped.

    Examples
    --------
    >>> load_json('{"Frames": [[0.1, 1e999]]}', source="a.txt", what="a clip")
    {'Frames': [[0.1, a number of 5 digits]]}
    >>> load_json('{"a": 1, "a": 2}', source="a.txt", what="a clip")
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionFormatError: a.txt: the key 'a' appears twice in one object; expected a clip
    """
    raw = data.encode("utf-8", "surrogatepass") if isinstance(data, str) else data
    check_limit("size of the JSON document", len(raw), limit, "split it or use a binary format", source=source,
                unit="bytes")
    depth = json_depth(raw)
    check_limit("nesting depth of the JSON document", depth, MAX_JSON_DEPTH, f"expected {what}", source=source)
    if isinstance(data, bytes):
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            line = data.count(b"\n", 0, exc.start) + 1
            raise error(f"{source}:{line}: not UTF-8 text (byte {exc.start}); expected {what}") from None
    else:
        text = data
    if text.startswith("\ufeff"):
        text = text[1:]
    try:
        return json.loads(text, parse_int=_json_int, parse_float=_json_float, object_pairs_hook=_json_object)
    except json.JSONDecodeError as exc:
        raise error(f"{source}:{exc.lineno}: not valid JSON ({exc.msg}, column {exc.colno}); expected {what}"
                    f"{hint}") from None
    except _DuplicateKey as exc:
        raise error(f"{source}: the key {str(exc.args[0])[:60]!r} appears twice in one object; expected {what}") \
            from None
    except RecursionError:  # pragma: no cover - json_depth bounds the nesting first
        raise error(f"{source}: JSON nested too deeply; expected {what}") from None
