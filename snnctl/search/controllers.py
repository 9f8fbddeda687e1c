"""The controller file: fitted controllers of a character, as versioned JSON.

Schema 5 (``"format": "snnctl-controllers"``)::

    {
      "format": "snnctl-controllers",
      "schema": 5,
      "snnctl_version": "0.1.0",
      "motion": "walk",                 # name of the motion the controllers were fitted on
      "duration": 1.27,                 # its duration (s), to recognise it again
      "dt": 0.001,                      # controller time step (s)
      "backend": "reference",
      "search": {"search": "refine", "eps": 0.0, "limit": 270, "neighbourhood": "refine", ...},
      "params": {...},                  # the model parameter set (snnctl.sim.Params fields)
      "dofs": {
        "RightKnee.z": {
          "genome": [1, 0, 1, 1, 0, 15, 15],   # or null for a hand-written word without genome
          "word": "net theta_d -> theta {...}",
          "gain": 1.19, "speed": 0.84,         # the continuous genes (eN drive gain, MN pool strength)
          "scale": 2.09,                       # radians per controller unit (the DOF's range when fitted)
          "drive": "ease", "lead": 0.03,       # the signal θd it was fitted with (snnctl.motion.drive)
          "ease": [0.42, 1.37, 0.3, 0.9],      # the "ease" drive's tangents: rising segments, falling ones
                                               # (or one pair for both; null for the other drives)
          "error": 0.043,                      # per-sample mean ERR on the fitted motion (or null)
          "triggers": {"times": [...], "values": [...]},   # seconds from the clip's start, radians
          "seed": 0,
          "n_evaluated": 181
        }
      },
      "skipped": {"Hips.Xposition": "never moves"}
    }

Older files still load as the model they were fitted with, never re-interpreted in today's: schema 4 files
(before the rising and falling segments had an ease each) keep their one pair of tangents; schema 3 files
(before the eased drive) keep their drive (``pchip``, ``linear`` or ``staircase``); schema 2 files
(before the drive) are driven by Algorithm 1's staircase (``drive`` "staircase", ``lead`` 0); schema 1 files
(before the continuous genes and range-normalised units) also work in radians (``scale`` 1, gains 1) with the
model parameters stored in the file.

Files are written atomically (temporary file + rename), DOFs in sorted order so the same controllers give the
same bytes; :func:`merge_controllers` writes under a lock and keeps DOFs another process wrote meanwhile.
:func:`load_controllers` refuses a file of a newer schema or a corrupt one with
:class:`~snnctl.errors.ControllerFileError` naming the file and the field.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from snnctl._io import atomic_write_text
from snnctl._types import StrPath
from snnctl._version import __version__
from snnctl.errors import ControllerFileError, InputFileNotFoundError, OutputFileError, ParameterError, SnnctlError
from snnctl.lang import parse_word, validate_genome, word_to_genome
from snnctl.motion.drive import check_drive, check_ease
from snnctl.search.task import check_ease_policy
from snnctl.sim import DEFAULT_PARAMS, Params

if TYPE_CHECKING:
    from snnctl.motion import Motion

__all__ = ["FORMAT", "SCHEMA", "ControllerEntry", "ControllerSet", "save_controllers", "load_controllers",
           "controllers_to_data", "controllers_from_data", "merge_controllers"]

FORMAT = "snnctl-controllers"
SCHEMA = 5


@dataclass(frozen=True)
class ControllerEntry:
    """One DOF's controller."""

    dof: str
    word: str
    genome: tuple | None
    error: float | None
    trigger_times: tuple
    trigger_values: tuple
    seed: int = 0
    n_evaluated: int = 0
    gain: float = 1.0
    speed: float = 1.0
    scale: float = 1.0
    drive: str = "staircase"
    lead: float = 0.0
    ease: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        # the "ease" drive needs its tangents, the other drives have none (ParameterError otherwise)
        object.__setattr__(self, "ease", check_ease(self.drive, self.ease))


@dataclass(frozen=True)
class ControllerSet:
    """The controllers of a character (one per fitted DOF)."""

    entries: dict
    motion: str
    duration: float
    dt: float = 1e-3
    params: dict = field(default_factory=lambda: asdict(DEFAULT_PARAMS))
    backend: str = "reference"
    search: dict = field(default_factory=dict)
    skipped: dict = field(default_factory=dict)
    snnctl_version: str = __version__

    def with_entry(self, entry: ControllerEntry) -> ControllerSet:
        return replace(self, entries={**self.entries, entry.dof: entry})

    def with_skipped(self, dof: str, reason: str) -> ControllerSet:
        return replace(self, skipped={**self.skipped, dof: reason})

    def fitted_on(self, motion: Motion) -> bool:
        """Whether these controllers were fitted on ``motion`` (same name and duration): the one test of it."""
        return self.motion == motion.name and abs(float(self.duration) - float(motion.duration)) < 1e-6

    def model_params(self) -> Params:
        """The :class:`~snnctl.sim.Params` these controllers were fitted with."""
        return Params(**self.params)


def controllers_to_data(cs: ControllerSet) -> dict[str, Any]:
    """The JSON-ready dict of a :class:`ControllerSet`; DOFs in sorted order, so equal sets give equal bytes."""
    return {
        "format": FORMAT, "schema": SCHEMA, "snnctl_version": cs.snnctl_version, "motion": cs.motion,
        "duration": cs.duration, "dt": cs.dt, "backend": cs.backend, "search": dict(cs.search),
        "params": dict(cs.params),
        "dofs": {e.dof: {"genome": None if e.genome is None else list(e.genome), "word": e.word,
                         "error": e.error,
                         "triggers": {"times": list(e.trigger_times), "values": list(e.trigger_values)},
                         "seed": e.seed, "n_evaluated": e.n_evaluated, "gain": e.gain, "speed": e.speed,
                         "scale": e.scale, "drive": e.drive, "lead": e.lead,
                         "ease": None if e.ease is None else list(e.ease)}
                 for e in (cs.entries[d] for d in sorted(cs.entries))},
        "skipped": {d: cs.skipped[d] for d in sorted(cs.skipped)},
    }


def _text(cs):
    return json.dumps(controllers_to_data(cs), indent=1) + "\n"


def save_controllers(path: StrPath, cs: ControllerSet) -> None:
    """Write ``cs`` to ``path`` atomically (see :func:`merge_controllers` when other processes may write it)."""
    atomic_write_text(path, _text(cs))


def _lock(path, timeout):
    from filelock import FileLock, Timeout

    p = Path(path)
    lock_path = p.with_name(f".{p.name}.lock")
    try:  # filelock retries a lock file it may not create until the timeout: find out at once instead
        p.parent.mkdir(parents=True, exist_ok=True)
        os.close(os.open(lock_path, os.O_WRONLY | os.O_CREAT, 0o644))
    except OSError as exc:
        raise OutputFileError(f"{path}: cannot write ({exc.strerror or exc}); choose a place you can "
                              "write to") from None
    lock = FileLock(str(lock_path), timeout=timeout)
    try:
        lock.acquire()
    except Timeout:
        raise ControllerFileError(f"{path}: another snnctl process holds its lock for over {timeout:g} s; "
                                  "wait for it to finish, or write to another file") from None
    except OSError as exc:
        raise OutputFileError(f"{path}: cannot lock it ({exc.strerror or exc}); choose a place you can "
                              "write to") from None
    return lock


def _settings(cs):
    return dict(motion=cs.motion, duration=cs.duration, dt=cs.dt, backend=cs.backend, params=cs.params,
                search=cs.search)


def merge_controllers(path: StrPath, cs: ControllerSet, *, timeout: float = 30.0) -> ControllerSet:
    """Write ``cs`` to ``path`` under a lock, merged with what another process wrote there meanwhile.

    The file is read and written while holding ``.NAME.lock`` (:mod:`filelock`), so two fits of the same file
    never lose each other's DOFs: DOFs of the file that ``cs`` lacks are kept. A file fitted with other
    settings (another motion, model, backend or search) is refused with :class:`ControllerFileError`.

    Returns
    -------
    ControllerSet
        What the file now holds.
    """
    lock = _lock(path, timeout)
    try:
        if Path(path).exists():
            have = load_controllers(path)
            a, b = _settings(have), _settings(cs)
            diff = [k for k in a if a[k] != b[k]]
            if diff:
                raise ControllerFileError(f"{path} was written meanwhile with other settings ({', '.join(diff)}) "
                                          "by another process; refusing to overwrite it: choose another output")
            cs = replace(cs, entries={**have.entries, **cs.entries}, skipped={**have.skipped, **cs.skipped})
        atomic_write_text(path, _text(cs))
    finally:
        lock.release()
    return cs


def _kind_ok(v, kind):
    if kind is float:
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
    if kind is int:
        return isinstance(v, int) and not isinstance(v, bool)
    return isinstance(v, kind)


_KIND_WORDS = {float: "a finite number", int: "a whole number", str: "a string", dict: "an object {...}",
               list: "a list [...]"}


_MISSING = object()


def _need(d, key, kind, where, source, *, default=_MISSING, minimum=None):
    if not isinstance(d, dict):
        raise ControllerFileError(f"{source}: {where} is {_show(d)}; expected an object {{...}}")
    if key not in d:
        if default is not _MISSING:
            return default
        raise ControllerFileError(f"{source}: {where}: missing field {key!r}")
    v = d[key]
    if not _kind_ok(v, kind) or (minimum is not None and v < minimum):
        allowed = _KIND_WORDS.get(kind, getattr(kind, "__name__", str(kind)))
        if minimum is not None:
            allowed += f" >= {minimum}"
        raise ControllerFileError(f"{source}: {where}.{key} is {_show(v)}; expected {allowed}")
    return v


def _show(v):
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."


def _check_search(search, source):
    kinds = {"eps": float, "limit": int, "neighbourhood": str}
    for key, value in search.items():
        if key in kinds:
            _need(search, key, kinds[key], "search", source)
    if "ease" in search:  # how the fit chose the tangents (each entry carries its own)
        try:
            check_ease_policy(search["ease"], search.get("drive", "ease"))
        except ParameterError as exc:
            raise ControllerFileError(f"{source}: search.ease: {exc}") from None


def controllers_from_data(data: Any, *, source: str = "<data>") -> ControllerSet:
    """Check and convert a decoded controller file; every field is checked for its type and range."""
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ControllerFileError(f"{source}: not a snnctl controller file (no \"format\": \"{FORMAT}\")")
    schema = data.get("schema")
    if not isinstance(schema, int) or isinstance(schema, bool):
        raise ControllerFileError(f"{source}: field 'schema' is {_show(schema)}; expected a whole number")
    if schema > SCHEMA:
        raise ControllerFileError(f"{source}: schema {schema} is newer than this snnctl "
                                  f"({__version__}) reads (schema {SCHEMA}); upgrade snnctl")
    if schema < 1:
        raise ControllerFileError(f"{source}: schema {schema} is not a valid schema number")
    motion = _need(data, "motion", str, "file", source)
    duration = _need(data, "duration", float, "file", source)
    dt = _need(data, "dt", float, "file", source)
    if duration <= 0 or dt <= 0:
        raise ControllerFileError(f"{source}: duration {duration!r} and dt {dt!r} must be positive times (s)")
    backend = _need(data, "backend", str, "file", source, default="reference")
    version = _need(data, "snnctl_version", str, "file", source, default="?")
    search = _need(data, "search", dict, "file", source, default={})
    _check_search(search, source)
    skipped = _need(data, "skipped", dict, "file", source, default={})
    for dof in skipped:
        _need(skipped, dof, str, "skipped", source)
    params = _need(data, "params", dict, "file", source)
    try:
        Params(**params)
    except (TypeError, ValueError, SnnctlError) as exc:
        raise ControllerFileError(f"{source}: params: {exc}") from None
    if float(params.get("dt", dt)) != float(dt):
        raise ControllerFileError(f"{source}: dt {dt!r} differs from the model's params.dt {params.get('dt')!r}; "
                                  "the controller grid is the model's time step")
    dofs = _need(data, "dofs", dict, "file", source)
    entries = {}
    for dof, d in dofs.items():
        where = f"dofs[{dof!r}]"
        word = _need(d, "word", str, where, source)
        try:
            w = parse_word(word, source=f"{source}: {where}.word")
        except SnnctlError as exc:
            raise ControllerFileError(str(exc)) from None
        genome = _need(d, "genome", list, where, source, default=None) if d.get("genome") is not None else None
        if genome is not None:
            try:
                genome = validate_genome(genome)
            except (SnnctlError, TypeError, ValueError) as exc:
                raise ControllerFileError(f"{source}: {where}.genome: {exc}") from None
            try:
                same = word_to_genome(w) == genome
            except SnnctlError:
                same = False
            if not same:
                raise ControllerFileError(f"{source}: {where}: genome {list(genome)} does not match its word")
        error = d.get("error")
        if error is not None:
            error = _need(d, "error", float, where, source, minimum=0)
        tr = _need(d, "triggers", dict, where, source)
        times = _need(tr, "times", list, f"{where}.triggers", source)
        values = _need(tr, "values", list, f"{where}.triggers", source)
        if len(times) != len(values) or len(times) < 2 or not all(_kind_ok(x, float) for x in times + values):
            raise ControllerFileError(f"{source}: {where}.triggers: times and values must be lists of the same "
                                      "length (at least 2) of finite numbers")
        if any(b <= a for a, b in zip(times, times[1:])):
            raise ControllerFileError(f"{source}: {where}.triggers.times must be strictly increasing")
        seed = _need(d, "seed", int, where, source, default=0, minimum=0)
        n_evaluated = _need(d, "n_evaluated", int, where, source, default=0, minimum=0)
        genes = {}
        for key in ("gain", "speed", "scale"):
            if schema >= 2:
                v = _need(d, key, float, where, source)
                if not v > 0:
                    raise ControllerFileError(f"{source}: {where}.{key} is {v!r}; expected a positive number")
                genes[key] = float(v)
            else:
                genes[key] = 1.0  # schema 1: the absolute model
        drive, lead = "staircase", 0.0  # schema 1 and 2: Algorithm 1's staircase
        if schema >= 3:
            drive = _need(d, "drive", str, where, source)
            lead = _need(d, "lead", float, where, source)
            try:
                drive, lead = check_drive(drive, lead)
            except SnnctlError as exc:
                raise ControllerFileError(f"{source}: {where}: {exc}") from None
        ease = None
        if schema >= 4:
            if "ease" not in d:
                raise ControllerFileError(f"{source}: {where}: missing field 'ease' (null, or the 'ease' drive's "
                                          "tangents)")
            ease = d["ease"]
            if schema == 4 and isinstance(ease, list) and len(ease) != 2:
                raise ControllerFileError(f"{source}: {where}.ease has {len(ease)} numbers; a schema 4 file's "
                                          "ease is one pair (four need schema 5)")
        elif drive == "ease":
            raise ControllerFileError(f"{source}: {where}: drive 'ease' needs schema 4 (this file is schema "
                                      f"{schema})")
        try:
            ease = check_ease(drive, ease)
        except SnnctlError as exc:
            raise ControllerFileError(f"{source}: {where}.ease: {exc}") from None
        entries[dof] = ControllerEntry(dof=dof, word=word, genome=genome, error=error, **genes,
                                       trigger_times=tuple(float(x) for x in times),
                                       trigger_values=tuple(float(x) for x in values),
                                       seed=seed, n_evaluated=n_evaluated, drive=drive, lead=lead, ease=ease)
    return ControllerSet(entries=entries, motion=motion, duration=float(duration), dt=float(dt), params=params,
                         backend=backend, search=dict(search), skipped=dict(skipped), snnctl_version=version)


def load_controllers(path: StrPath) -> ControllerSet:
    """Read a controller file; :class:`ControllerFileError` if it is corrupt or from a newer schema."""
    p = Path(path)
    if not p.is_file():
        raise InputFileNotFoundError(f"{path}: no such controller file")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise ControllerFileError(f"{path}: not a text file; a controller file is JSON") from None
    except json.JSONDecodeError as exc:
        raise ControllerFileError(f"{path}:{exc.lineno}:{exc.colno}: corrupt JSON ({exc.msg})") from None
    except ValueError as exc:  # a number of more digits than int() converts
        raise ControllerFileError(f"{path}: corrupt JSON ({exc})"[:300]) from None
    except RecursionError:
        raise ControllerFileError(f"{path}: corrupt JSON (nested too deeply)") from None
    return controllers_from_data(data, source=str(path))
