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
      "search": {"eps": 0.0, "limit": 270, "neighbourhood": "refine", ..., "search": "refine"},
                                        # the fit's SearchSettings (to_dict; "error": the objective's repr)
      "params": {...},                  # the model parameter set: every snnctl.sim.Params field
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

Every field is required, and a field the file's schema does not define is refused (:data:`FILE_FIELDS`,
:data:`DOF_FIELDS`, :data:`SEARCH_FIELDS`, the :class:`~snnctl.sim.Params` fields): every writer of every
schema wrote all of them, so a missing one means a damaged file, and filling it with today's default could
change what the controllers mean. ``params`` holds every model parameter in every schema (the set of
parameters has not changed since schema 1).

Older files load as the model they were fitted with, never re-interpreted in today's. A schema defines the
fields its entries hold; for the fields it predates, the reader uses the value that schema implied
(:data:`IMPLIED`): schema 4 files (before the rising and falling segments had an ease each) keep their one
pair of tangents; schema 3 files (before the eased drive) keep their drive (``pchip``, ``linear`` or
``staircase``) and have no ease; schema 2 files (before the drive) are driven by Algorithm 1's staircase
(``drive`` "staircase", ``lead`` 0); schema 1 files (before the continuous genes and range-normalised units)
also work in radians (``scale`` 1, ``gain`` and ``speed`` 1) with the model parameters stored in the file.
Saving a loaded file writes today's schema with those values, which loads to the same controllers.

Files are written atomically (temporary file + rename), DOFs in sorted order so the same controllers give the
same bytes; :func:`merge_controllers` writes under a lock and keeps DOFs another process wrote meanwhile. Its
lock file is kept in snnctl's cache folder (``$SNNCTL_CACHE/locks``, else ``$XDG_CACHE_HOME`` or
``~/.cache``, ``snnctl/locks``; a per-user temporary folder when that cannot be written; beside the output, as
``.NAME.lock``, only when none of these can be), named by a digest of the output's absolute path.
:func:`load_controllers` refuses a file of a newer schema or a corrupt one with
:class:`~snnctl.errors.ControllerFileError` naming the file, the DOF and the field.

Examples
--------
>>> word = "net theta_d -> theta { bus + { ff eN => syn MN[5] } bus - { ff eN => syn MN[5] } }"
>>> e = ControllerEntry("Knee.z", word, (0, 0, 0, 0, 0, 5, 5), 0.1, (0.0, 1.0), (0.0, 0.5))
>>> cs = ControllerSet({"Knee.z": e}, motion="walk", duration=1.0)
>>> controllers_from_data(controllers_to_data(cs)) == cs
True
>>> data = controllers_to_data(cs)
>>> del data["params"]["k_in"]
>>> controllers_from_data(data, source="walk.json")
Traceback (most recent call last):
...
snnctl.errors.ControllerFileError: walk.json: params: missing field 'k_in'; the file must hold every model...
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import tempfile
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from snnctl import _rules
from snnctl._io import atomic_write_text
from snnctl._rules import Bad as _Bad
from snnctl._rules import show as _show
from snnctl._types import StrPath
from snnctl._version import __version__
from snnctl.errors import ControllerFileError, InputFileNotFoundError, OutputFileError, ParameterError, SnnctlError
from snnctl.lang import parse_word, word_to_genome
from snnctl.search.settings import SearchSettings, record_rule
from snnctl.search.task import check_ease_policy
from snnctl.sim import DEFAULT_PARAMS, Params
from snnctl.spec import SPEC_FIELDS, ControllerSpec, SpecView

if TYPE_CHECKING:
    from filelock import BaseFileLock

    from snnctl.motion import Motion

__all__ = ["FORMAT", "SCHEMA", "FILE_FIELDS", "DOF_FIELDS", "IMPLIED", "SEARCH_FIELDS", "ControllerEntry",
           "ControllerSet", "save_controllers", "load_controllers", "controllers_to_data", "controllers_from_data",
           "merge_controllers"]

FORMAT = "snnctl-controllers"
SCHEMA = 6

#: The fields of a controller file (every schema).
FILE_FIELDS = ("format", "schema", "snnctl_version", "motion", "duration", "dt", "backend", "search", "params",
               "dofs", "skipped")

_DOF_1 = ("genome", "word", "error", "triggers", "seed", "n_evaluated")
_SPEC = {fl.name: fl for fl in dataclasses.fields(ControllerSpec)}
#: The fields of one DOF's entry in each schema: a file of that schema holds exactly these (the fields of a
#: :class:`~snnctl.spec.ControllerSpec` each from the schema its metadata names; schemas 5 and 6 changed what
#: ``ease`` may hold, not which fields there are: four numbers from 5 on, six (the co-articulation gains) from 6).
DOF_FIELDS: dict[int, tuple[str, ...]] = {
    schema: _DOF_1 + tuple(n for n, fl in _SPEC.items() if n not in _DOF_1 and fl.metadata["since"] <= schema)
    for schema in range(1, SCHEMA + 1)}

#: The value of a field in the schemas before it existed: ``field: (first schema that holds it, value)``.
IMPLIED: dict[str, tuple[int, Any]] = {n: (fl.metadata["since"], fl.metadata["implied"]) for n, fl in _SPEC.items()
                                       if fl.metadata["since"] > 1}

_TRIGGER_FIELDS = ("times", "values")


_text, _object, _positive, _count, _error = _rules.text, _rules.json_object, _rules.positive, _rules.count, \
    _rules.error
_is_whole = _rules.is_whole
_apply = _rules.apply


def _triggers(times: Any, values: Any) -> tuple[tuple[float, ...], tuple[float, ...]]:
    times, values = (x.tolist() if isinstance(x, np.ndarray) and x.ndim == 1 else x for x in (times, values))
    if (not isinstance(times, (list, tuple)) or not isinstance(values, (list, tuple)) or len(times) != len(values)
            or len(times) < 2 or not all(_rules.is_number(x) for x in (*times, *values))):
        raise _Bad(": times and values must be lists of the same length (at least 2) of finite numbers")
    if any(b <= a for a, b in zip(times, times[1:])):
        raise _Bad(".times must be strictly increasing")
    return tuple(float(x) for x in times), tuple(float(x) for x in values)


#: The keys of a file's ``search`` record (how its controllers were fitted: a
#: :class:`~snnctl.search.SearchSettings`, or the studio's ``tool`` and ``search``), each with its rule, which is
#: the setting's own check (:func:`~snnctl.search.settings.record_rule`); ``ease`` is checked with ``drive``.
SEARCH_FIELDS: dict[str, Callable[[Any], Any]] = {
    "search": record_rule("search"),
    **{fl.name: record_rule(fl.name) for fl in dataclasses.fields(SearchSettings) if fl.name not in ("search", "ease")},
    "ease": lambda v: v, "error": _text, "tool": _text,
}


def _search(search: Any) -> dict[str, Any]:
    """The ``search`` record checked (key by key; unknown keys refused)."""
    search = _object(search)
    for key, value in search.items():
        if key not in SEARCH_FIELDS:
            raise _Bad(f": unknown field {_show(key)}; allowed: {', '.join(SEARCH_FIELDS)}")
        try:
            SEARCH_FIELDS[key](value)
        except _Bad as bad:
            raise _Bad(f".{key}{bad.tail}") from None
    if "ease" in search:  # how the fit chose the tangents (each entry carries its own)
        try:
            check_ease_policy(search["ease"], search.get("drive", "ease"))
        except ParameterError as exc:
            raise _Bad(f".ease: {exc}") from None
    return search


def _strings(v: Any) -> dict[str, str]:
    v = _object(v)
    for key, reason in v.items():
        if not isinstance(key, str) or not key or not isinstance(reason, str):
            raise _Bad(f"[{_show(key)}] is {_show(reason)}; expected a string (why the DOF was skipped)")
    return v


@dataclass(frozen=True, init=False)
class ControllerEntry(SpecView):
    """One DOF's controller in a controller file: its :class:`~snnctl.spec.ControllerSpec` (whose fields read as
    the entry's own, ``entry.gain``), its error, the trigger points it was fitted through and the candidates the
    fit evaluated.

    Give the spec, ``ControllerEntry(dof, spec=spec, error=..., trigger_times=..., trigger_values=...)``, or its
    fields directly, ``ControllerEntry(dof, word, genome, error, times, values, seed=0, gain=1.5, ...)``. Every
    field is checked where it is made (:class:`ParameterError` naming the DOF and the field).
    """

    dof: str
    spec: ControllerSpec
    error: float | None
    trigger_times: tuple
    trigger_values: tuple
    n_evaluated: int

    def __init__(self, dof: str, word: str | None = None, genome: Any = None, error: float | None = None,
                 trigger_times: Any = None, trigger_values: Any = None, seed: int = 0, n_evaluated: int = 0, *,
                 spec: ControllerSpec | None = None, **genes: Any) -> None:
        what = f"controller {dof!r}" if isinstance(dof, str) else "controller"
        put = object.__setattr__
        put(self, "dof", _apply(f"{what}: dof", _rules.name, dof))
        if spec is None:
            unknown = [k for k in genes if k not in SPEC_FIELDS]
            if unknown:
                raise ParameterError(f"{what}: unknown field {unknown[0]!r}; allowed: {', '.join(SPEC_FIELDS)}")
            spec = ControllerSpec(word=word, genome=genome, seed=seed, **genes, where=what)  # type: ignore[arg-type]
        elif word is not None or genome is not None or seed != 0 or genes:
            raise ParameterError(f"{what}: give the spec or its fields, not both")
        elif not isinstance(spec, ControllerSpec):
            raise ParameterError(f"{what}: spec is a {type(spec).__name__}; allowed: a snnctl.spec.ControllerSpec")
        put(self, "spec", spec)
        put(self, "error", _apply(f"{what}: error", _error, error))
        times, values = _apply(f"{what}: triggers", _triggers, trigger_times, trigger_values)
        put(self, "trigger_times", times)
        put(self, "trigger_values", values)
        put(self, "n_evaluated", _apply(f"{what}: n_evaluated", _count, n_evaluated))


@dataclass(frozen=True)
class ControllerSet:
    """The controllers of a character (one per fitted DOF).

    ``params`` holds every :class:`~snnctl.sim.Params` field (a :class:`ParameterError` names a missing,
    unknown or bad one) and ``dt`` is its time step; ``entries`` maps each DOF to its
    :class:`ControllerEntry`.
    """

    entries: dict
    motion: str
    duration: float
    dt: float = 1e-3
    params: dict = field(default_factory=lambda: asdict(DEFAULT_PARAMS))
    backend: str = "reference"
    search: dict = field(default_factory=dict)
    skipped: dict = field(default_factory=dict)
    snnctl_version: str = __version__

    def __post_init__(self) -> None:
        put = object.__setattr__
        if not isinstance(self.entries, Mapping) or not all(
                isinstance(e, ControllerEntry) and e.dof == d for d, e in self.entries.items()):
            raise ParameterError("ControllerSet.entries: allowed a dict of DOF -> ControllerEntry of that DOF")
        put(self, "entries", dict(self.entries))
        put(self, "motion", _apply("ControllerSet.motion", _text, self.motion))
        put(self, "duration", _apply("ControllerSet.duration", _positive, self.duration))
        put(self, "dt", _apply("ControllerSet.dt", _positive, self.dt))
        model = Params.from_dict(self.params, where="ControllerSet.params")
        if model.dt != self.dt:
            raise ParameterError(f"ControllerSet.dt {self.dt!r} differs from the model's params.dt {model.dt!r}: the "
                                 "controller grid is the model's time step")
        put(self, "params", model.to_dict())
        put(self, "backend", _apply("ControllerSet.backend", _text, self.backend))
        put(self, "search", dict(_apply("ControllerSet.search", _search, self.search)))
        put(self, "skipped", dict(_apply("ControllerSet.skipped", _strings, self.skipped)))
        put(self, "snnctl_version", _apply("ControllerSet.snnctl_version", _text, self.snnctl_version))

    def with_entry(self, entry: ControllerEntry) -> ControllerSet:
        return replace(self, entries={**self.entries, entry.dof: entry})

    def with_skipped(self, dof: str, reason: str) -> ControllerSet:
        return replace(self, skipped={**self.skipped, dof: reason})

    def fitted_on(self, motion: Motion) -> bool:
        """Whether these controllers were fitted on ``motion`` (same name and duration): the one test of it."""
        return self.motion == motion.name and abs(float(self.duration) - float(motion.duration)) < 1e-6

    def model_params(self) -> Params:
        """The :class:`~snnctl.sim.Params` these controllers were fitted with."""
        return Params.from_dict(self.params, where="ControllerSet.params")


def _entry_data(e: ControllerEntry) -> dict[str, Any]:
    spec = e.spec.to_dict()
    # the entry's own fields sit among the spec's where every schema put them: the same entry, the same bytes
    return {"genome": spec.pop("genome"), "word": spec.pop("word"), "error": e.error,
            "triggers": {"times": list(e.trigger_times), "values": list(e.trigger_values)},
            "seed": spec.pop("seed"), "n_evaluated": e.n_evaluated, **spec}


def controllers_to_data(cs: ControllerSet) -> dict[str, Any]:
    """The JSON-ready dict of a :class:`ControllerSet`; DOFs in sorted order, so equal sets give equal bytes."""
    return {
        "format": FORMAT, "schema": SCHEMA, "snnctl_version": cs.snnctl_version, "motion": cs.motion,
        "duration": cs.duration, "dt": cs.dt, "backend": cs.backend, "search": dict(cs.search),
        "params": dict(cs.params),
        "dofs": {d: _entry_data(cs.entries[d]) for d in sorted(cs.entries)},
        "skipped": {d: cs.skipped[d] for d in sorted(cs.skipped)},
    }


def _text_of(cs: ControllerSet) -> str:
    return json.dumps(controllers_to_data(cs), indent=1) + "\n"


def save_controllers(path: StrPath, cs: ControllerSet) -> None:
    """Write ``cs`` to ``path`` atomically (see :func:`merge_controllers` when other processes may write it)."""
    atomic_write_text(path, _text_of(cs))


# ---------------------------------------------------------------------------------------------- the lock

def _lock_folders() -> list[Path]:
    """Where lock files may go, in order: snnctl's cache folder, then a temporary folder of this user's."""
    out = []
    if os.environ.get("SNNCTL_CACHE"):
        out.append(Path(os.environ["SNNCTL_CACHE"]) / "locks")
    try:
        out.append(Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "snnctl" / "locks")
    except (RuntimeError, KeyError):  # no home folder to be found
        pass
    user = f"-{os.getuid()}" if hasattr(os, "getuid") else ""
    out.append(Path(tempfile.gettempdir()) / f"snnctl{user}" / "locks")
    return out


def _lock_file(path: StrPath) -> Path:
    """The lock file of output ``path``: named by a digest of its absolute path (links resolved), in the first of
    :func:`_lock_folders` where it can be created; beside the output only when none can be written."""
    full = os.path.normcase(os.path.realpath(os.path.abspath(path)))
    name = hashlib.sha256(os.fsencode(full)).hexdigest() + ".lock"
    for folder in _lock_folders():
        try:
            folder.mkdir(mode=0o700, parents=True, exist_ok=True)
            if hasattr(os, "getuid") and folder.stat().st_uid != os.getuid():
                continue  # a folder someone else made: they could take our locks away
            os.close(os.open(folder / name, os.O_WRONLY | os.O_CREAT, 0o600))
        except OSError:
            continue
        return folder / name
    p = Path(path)
    return p.with_name(f".{p.name}.lock")


def _lock(path: StrPath, timeout: float) -> BaseFileLock:
    from filelock import FileLock, Timeout

    p = Path(path)
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        lock_path = _lock_file(p)
        # filelock retries a lock file it may not create until the timeout: find out at once instead
        os.close(os.open(lock_path, os.O_WRONLY | os.O_CREAT, 0o600))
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


def _settings(cs: ControllerSet) -> dict[str, Any]:
    return dict(motion=cs.motion, duration=cs.duration, dt=cs.dt, backend=cs.backend, params=cs.params,
                search=cs.search)


def merge_controllers(path: StrPath, cs: ControllerSet, *, timeout: float = 30.0) -> ControllerSet:
    """Write ``cs`` to ``path`` under a lock, merged with what another process wrote there meanwhile.

    The file is read and written while holding a lock (:mod:`filelock`; the lock file is in snnctl's cache
    folder, see the module docstring), so two fits of the same file never lose each other's DOFs: DOFs of the
    file that ``cs`` lacks are kept. A file fitted with other settings (another motion, model, backend or
    search) is refused with :class:`ControllerFileError`.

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
        atomic_write_text(path, _text_of(cs))
    finally:
        lock.release()
    return cs


# ---------------------------------------------------------------------------------------------- the reader

class _Reader:
    """Reads one decoded file: every message names the file (``source``), the place and the field."""

    def __init__(self, source: str, motion: str = "MOTION") -> None:
        self.source = source
        self.motion = motion

    def fail(self, where: str, tail: str) -> ControllerFileError:
        """The error for the field ``where`` (``""``: the file itself) completed by ``tail``."""
        return ControllerFileError(f"{self.source}: {where}{tail}" if where else
                                   f"{self.source}: {tail.lstrip(': ')}")

    def keys(self, d: dict[str, Any], allowed: tuple[str, ...], where: str, schema: int | None = None,
             hint: str = "") -> None:
        """Refuse an unknown key of ``d``, then a missing one."""
        for key in d:
            if key not in allowed:
                later = [s for s, f in DOF_FIELDS.items() if key in f and s > (schema or SCHEMA)]
                why = f" (it belongs to schema {later[0]} and later)" if later and schema is not None else ""
                raise self.fail(where, f": unknown field {_show(key)}{why}; allowed: {', '.join(allowed)}"
                                + (f" (schema {schema})" if schema is not None else ""))
        for key in allowed:
            if key not in d:
                raise self.fail(where, f": missing field {key!r}{hint}")

    def get(self, d: dict[str, Any], key: str, rule: Callable[..., Any], where: str) -> Any:
        try:
            return rule(d[key])
        except _Bad as bad:
            raise self.fail(f"{where}.{key}" if where else key, bad.tail) from None


def _where(dof: str) -> str:
    return f"dofs[{dof!r}]"


def controllers_from_data(data: Any, *, source: str = "<data>") -> ControllerSet:
    """Check and convert a decoded controller file: every field present, of its type and range, none unknown.

    Raises :class:`~snnctl.errors.ControllerFileError` naming ``source``, the DOF and the field, and what is
    allowed (the fields of the file's schema, or how to refit a controller whose file lost one).
    """
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ControllerFileError(f"{source}: not a snnctl controller file (no \"format\": \"{FORMAT}\")")
    if not _is_whole(data.get("schema")):
        raise ControllerFileError(f"{source}: field 'schema' is {_show(data.get('schema'))}; expected a whole number")
    schema = int(data["schema"])
    if schema > SCHEMA:
        raise ControllerFileError(f"{source}: schema {schema} is newer than this snnctl "
                                  f"({__version__}) reads (schema {SCHEMA}); upgrade snnctl")
    if schema < 1:
        raise ControllerFileError(f"{source}: schema {schema} is not a valid schema number")
    r = _Reader(source)
    r.keys(data, FILE_FIELDS, "")
    motion = r.get(data, "motion", _text, "")
    r.motion = motion or "MOTION"
    duration = r.get(data, "duration", _positive, "")
    dt = r.get(data, "dt", _positive, "")
    backend = r.get(data, "backend", _text, "")
    version = r.get(data, "snnctl_version", _text, "")
    search = r.get(data, "search", _search, "")
    skipped = r.get(data, "skipped", _strings, "")
    params = r.get(data, "params", _object, "")
    names = tuple(f.name for f in fields(Params))
    refit = (f"; the file must hold every model parameter its controllers were fitted with (today's default "
             f"may differ): restore the field from the original file, or refit: snnctl fit {r.motion} -o NEW.json")
    r.keys(params, names, "params", hint=refit)
    try:
        model = Params.from_dict(params)
    except ParameterError as exc:
        raise ControllerFileError(f"{source}: {exc}") from None
    if model.dt != dt:
        raise ControllerFileError(f"{source}: dt {dt!r} differs from the model's params.dt {model.dt!r}; the "
                                  "controller grid is the model's time step")
    dofs = r.get(data, "dofs", _object, "")
    entries = {dof: _entry(r, dof, d, schema) for dof, d in dofs.items()}
    try:
        return ControllerSet(entries=entries, motion=motion, duration=duration, dt=dt, params=model.to_dict(),
                             backend=backend, search=dict(search), skipped=dict(skipped), snnctl_version=version)
    except ParameterError as exc:
        raise ControllerFileError(f"{source}: {exc}") from None


def _entry(r: _Reader, dof: str, d: Any, schema: int) -> ControllerEntry:
    where = _where(dof)
    if not dof:
        raise r.fail("dofs", ": a DOF name is empty; expected the name of a DOF of the motion")
    if not isinstance(d, dict):
        raise r.fail(where, f" is {_show(d)}; expected an object {{...}}")
    if schema < IMPLIED["ease"][0] and d.get("drive") == "ease":  # the likeliest reason for its extra 'ease'
        raise r.fail(where, f": drive 'ease' needs schema 4 (this file is schema {schema})")
    r.keys(d, DOF_FIELDS[schema], where, schema,
           hint=f" (schema {schema} entries hold {', '.join(DOF_FIELDS[schema])}); restore it, or refit this DOF: "
                f"snnctl fit {r.motion} --dofs {dof} -o NEW.json")
    word = r.get(d, "word", _text, where)
    try:
        w = parse_word(word, source=f"{r.source}: {where}.word")
    except SnnctlError as exc:
        raise ControllerFileError(str(exc)) from None
    genome = r.get(d, "genome", _rules.genome, where)
    if genome is not None:
        try:
            same = word_to_genome(w) == genome
        except SnnctlError:
            same = False
        if not same:
            raise r.fail(where, f": genome {list(genome)} does not match its word")
    error = r.get(d, "error", _error, where)
    tr = r.get(d, "triggers", _object, where)
    r.keys(tr, _TRIGGER_FIELDS, f"{where}.triggers")
    try:
        times, trigger_values = _triggers(tr["times"], tr["values"])
    except _Bad as bad:
        raise r.fail(f"{where}.triggers", bad.tail) from None
    n_evaluated = r.get(d, "n_evaluated", _count, where)
    # the spec's fields: the file's own, or the value its schema implied for those it predates
    values = {key: (IMPLIED[key][1] if key in IMPLIED and schema < IMPLIED[key][0] else d[key])
              for key in SPEC_FIELDS}
    if schema == 4 and isinstance(values["ease"], list) and len(values["ease"]) != 2:
        raise r.fail(f"{where}.ease", f" has {len(values['ease'])} numbers; a schema 4 file's ease is one pair "
                                      "(four need schema 5)")
    if schema == 5 and isinstance(values["ease"], list) and len(values["ease"]) > 4:
        raise r.fail(f"{where}.ease", f" has {len(values['ease'])} numbers; a schema 5 file's ease has two or four "
                                      "(six, with the co-articulation gains, need schema 6)")
    spec = ControllerSpec.from_dict(values, source=f"{r.source}: {where}")
    try:
        return ControllerEntry(dof, spec=spec, error=error, trigger_times=times, trigger_values=trigger_values,
                               n_evaluated=n_evaluated)
    except ParameterError as exc:
        raise ControllerFileError(f"{r.source}: {where}: {exc}") from None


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
