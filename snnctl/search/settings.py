"""How a fit searches and how it runs, each as one frozen value: :class:`SearchSettings` and :class:`Execution`.

:class:`SearchSettings` is what a controller file records as its ``search`` settings: everything that changes
which controllers a fit finds. It is modelled on :class:`snnctl.sim.Params`: every field carries ``unit``,
``allowed`` and ``why`` in its dataclass metadata (:func:`settings_table` renders them), the value is checked
once, where it is made, and :meth:`SearchSettings.replace` derives a variant. :data:`SEARCH_PRESETS` holds the
two searches (``"refine"``, the default, and ``"paper"``, Algorithm 2 as printed; :mod:`snnctl.search.astar`
says what each does).

:class:`Execution` is how a fit runs: the simulator backend, the worker processes or the Dask scheduler, and
what it shows while it runs. None of it changes the controllers a fit finds.

A new search option is one field of :class:`SearchSettings` (with its metadata and, if it needs one, its check
in :meth:`SearchSettings.__post_init__`) and the code that reads it. Fields stored ``"unless default"`` are
written to a controller file only when they differ from their default, so that files of fits that do not use
them keep their bytes, and a file without one reads as its default.

Examples
--------
>>> s = SEARCH_PRESETS["refine"].replace(limit=60, tune=False)
>>> s.limit, s.tune, s.search
(60, False, 'refine')
>>> SearchSettings.from_dict(s.to_dict()) == s
True
>>> SearchSettings.preset("paper", eps=None, limit=100).eps
0.08
>>> SearchSettings(eps=2.0)
Traceback (most recent call last):
...
snnctl.errors.SearchError: eps = 2.0 is out of range; allowed: 0 to 1 (a per-sample ERR; the paper's 0.08)
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from snnctl import _rules
from snnctl.errors import ParameterError, ResourceLimitError, SearchError, SnnctlError
from snnctl.motion.drive import DEFAULT_DRIVE, DEFAULT_LEAD, DRIVES, check_drive
from snnctl.search.task import check_ease_policy

__all__ = ["SearchSettings", "SEARCH_PRESETS", "SEARCHES", "NEIGHBOURHOODS", "UNITS", "MAX_LIMIT", "Execution",
           "IN_PROCESS", "settings_table", "settings_difference", "record_rule"]

SEARCHES = ("refine", "paper")
NEIGHBOURHOODS = ("paper", "single", "refine")
UNITS = ("absolute", "range")
#: The most genomes a discrete search may evaluate (every genome of the language's 7-number space but a few).
MAX_LIMIT = 1568


def _s(default: Any, unit: str, allowed: str, why: str, *, stored: str = "always") -> Any:
    return field(default=default, metadata={"unit": unit, "allowed": allowed, "why": why, "stored": stored})


def _check_eps(v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not (0.0 <= v <= 1.0) or v != v:
        raise SearchError(f"eps = {v!r} is out of range; allowed: 0 to 1 (a per-sample ERR; the paper's 0.08)")
    return float(v)


def _check_limit(v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not (1 <= v <= MAX_LIMIT):
        raise SearchError(f"limit = {v!r} is out of range; allowed: a whole number from 1 to {MAX_LIMIT} "
                          "(the number of genomes; default 270)")
    return int(v)


def _check_in(what: str, allowed: tuple[str, ...], error: type[SnnctlError] = SearchError) -> Any:
    def check(v: Any) -> str:
        if not isinstance(v, str) or v not in allowed:
            raise error(f"{what} {v!r} is unknown; allowed: {', '.join(allowed)}")
        return v
    return check


def _check_flag(what: str, none: bool = False) -> Any:
    def check(v: Any) -> bool | None:
        if not (isinstance(v, bool) or (none and v is None)):
            raise ParameterError(f"{what} = {v!r}; allowed: true or false" + (" or None (automatic)" if none else ""))
        return v
    return check


@dataclass(frozen=True, kw_only=True)
class SearchSettings:
    """The settings of a search (see the module docstring); every field is checked where the value is made.

    Use :data:`SEARCH_PRESETS` (or :meth:`preset`) and :meth:`replace`; the fields are keyword-only.
    """

    # the order is the controller file's (its "search" record): keep it, so the same fit writes the same bytes
    eps: float = _s(0.0, "per-sample ERR", "a number from 0 to 1",
                    "stop a DOF's search once its best error is at most this (the paper's 0.08; refine 0: use the "
                    "whole budget)")
    limit: int = _s(270, "genomes", f"a whole number from 1 to {MAX_LIMIT}",
                    "evaluate at most this many genomes in the discrete phase (§4.7: 270)")
    neighbourhood: str = _s("refine", "", "one of " + ", ".join(NEIGHBOURHOODS),
                            "the offspring of a genome: paper (180), single (17: one value changed), refine (paper "
                            "for the first parent, single after)")
    units: str = _s("range", "", "one of " + ", ".join(UNITS),
                    "the controller's unit: radians (absolute, scale 1) or the DOF's range (range-normalised)")
    tune: bool = _s(True, "", "true or false",
                    "tune the continuous genes (gain, speed) and the lead after the discrete search")
    drive: str = _s(DEFAULT_DRIVE, "", "one of " + ", ".join(DRIVES),
                    "the signal θd the controllers are fitted with (snnctl.motion.drive)")
    lead: float = _s(DEFAULT_LEAD, "s", "0 to 0.5 (the drive's)",
                     "how far ahead the drive reads its trigger points (the search tunes each controller's lead "
                     "from here)")
    screen: bool | None = _s(None, "", "true, false or null",
                             "rank candidates on short windows of the clip first (snnctl.search.screen); null: for "
                             "clips of 12 s or more")
    search: str = _s("refine", "", "one of " + ", ".join(SEARCHES),
                     "the search these settings derive from: its pruning default and its model parameters (units) "
                     "when none are given")
    ease: str | tuple[float, ...] = _s("own", "", "own, directional, shared, coarticulated or two, four or six numbers",
                                       "how fit_character chooses the eased drive's tangents for its DOFs "
                                       "(and fit_dof for its task: own and shared keep the task's)",
                                       stored="unless default")

    def __post_init__(self) -> None:
        put = object.__setattr__
        put(self, "eps", _check_eps(self.eps))
        put(self, "limit", _check_limit(self.limit))
        put(self, "neighbourhood", _check_in("neighbourhood", NEIGHBOURHOODS)(self.neighbourhood))
        put(self, "units", _check_in("units", UNITS)(self.units))
        put(self, "tune", _check_flag("tune")(self.tune))
        drive, lead = check_drive(self.drive, self.lead)
        put(self, "drive", drive)
        put(self, "lead", lead)
        put(self, "screen", _check_flag("screen", none=True)(self.screen))
        put(self, "search", _check_in("search", SEARCHES)(self.search))
        put(self, "ease", check_ease_policy(self.ease, drive))

    @classmethod
    def preset(cls, search: str = "refine", **overrides: Any) -> SearchSettings:
        """The preset ``search`` with ``overrides`` applied; ``None`` keeps the preset's value (a command line's
        option left out).

        >>> SearchSettings.preset("refine", limit=None).limit
        270
        """
        _check_in("search", SEARCHES)(search)
        return SEARCH_PRESETS[search].replace(**{k: v for k, v in overrides.items() if v is not None})

    def replace(self, **changes: Any) -> SearchSettings:
        """A copy with ``changes`` applied (checked again).

        ``ease`` chooses the ``"ease"`` drive's tangents, so a change to another drive without an ``ease`` of its
        own also sets ``ease`` back to ``"own"`` (its only value for the other drives):

        >>> SearchSettings.preset("refine", drive="linear").ease
        'own'
        """
        names = [fl.name for fl in dataclasses.fields(self)]
        for key in changes:
            if key not in names:
                raise SearchError(f"the search settings have no field {key!r}; allowed: {', '.join(names)}")
        if changes.get("drive", "ease") != "ease" and "ease" not in changes:
            changes = {**changes, "ease": "own"}
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The JSON-ready record of a controller file (``"unless default"`` fields only when they differ)."""
        out: dict[str, Any] = {}
        for fl in dataclasses.fields(self):
            v = getattr(self, fl.name)
            if fl.metadata["stored"] == "always" or v != fl.default:
                out[fl.name] = list(v) if isinstance(v, tuple) else v
        return out

    @classmethod
    def from_dict(cls, d: Any, *, where: str = "search") -> SearchSettings:
        """The settings of a record :meth:`to_dict` wrote: every ``"always"`` field present, no unknown one.

        A missing field is never filled with today's preset (which may differ from the one the file was fitted
        with): :class:`~snnctl.errors.SearchError` names it, as it does an unknown field and a bad value.
        """
        names = [fl.name for fl in dataclasses.fields(cls)]
        if not isinstance(d, dict):
            raise SearchError(f"{where} is {_rules.show(d)}; allowed: an object with the fields {', '.join(names)}")
        unknown = [k for k in d if k not in names]
        if unknown:
            raise SearchError(f"{where}: unknown field {_rules.show(unknown[0])}; allowed: {', '.join(names)}")
        missing = [fl.name for fl in dataclasses.fields(cls) if fl.metadata["stored"] == "always" and fl.name not in d]
        if missing:
            raise SearchError(f"{where}: missing field {missing[0]!r}; the settings of a fit hold "
                              f"{', '.join(names)}")
        try:
            return cls(**d)
        except SnnctlError as exc:
            raise SearchError(f"{where}: {exc}") from None


def record_rule(name: str) -> Any:
    """The controller-file reader's rule for the record's field ``name``: the field's check, its refusal said as
    the reader says it (`` is 2; expected 0 to 1``; the lead, whose allowed range is the drive's, in its words).

    >>> record_rule("limit")(20)
    20
    """
    fl = {f.name: f for f in dataclasses.fields(SearchSettings)}[name]

    def rule(v: Any) -> Any:
        try:
            SearchSettings(**{name: v, **({"drive": "ease"} if name == "ease" else {})})
        except SnnctlError as exc:
            if name == "lead":
                raise _rules.Bad(f": {exc}") from None
            raise _rules.expected(v, fl.metadata["allowed"]) from None
        return v
    return rule


def settings_difference(a: SearchSettings, b: SearchSettings) -> str:
    """The fields in which ``a`` and ``b`` differ, as text (``"limit 20 against 21"``).

    >>> settings_difference(SEARCH_PRESETS["refine"], SEARCH_PRESETS["refine"].replace(limit=21))
    'limit 270 against 21'
    """
    diff = [f"{fl.name} {getattr(a, fl.name)!r} against {getattr(b, fl.name)!r}" for fl in dataclasses.fields(a)
            if getattr(a, fl.name) != getattr(b, fl.name)]
    return ", ".join(diff) or "none"


def settings_table() -> list[tuple[str, str, Any, str, str]]:
    """Rows ``(name, unit, default, allowed, why)`` for the documentation.

    >>> settings_table()[0][:3]
    ('eps', 'per-sample ERR', 0.0)
    """
    return [(fl.name, fl.metadata["unit"], fl.default, fl.metadata["allowed"], fl.metadata["why"])
            for fl in dataclasses.fields(SearchSettings)]


#: The two searches' settings (:mod:`snnctl.search.astar` says what each does).
SEARCH_PRESETS: dict[str, SearchSettings] = {
    "paper": SearchSettings(eps=0.08, limit=270, neighbourhood="paper", units="absolute", tune=False,
                            drive="staircase", lead=0.0, screen=False, search="paper"),
    # the co-articulated ease: chosen on the calibration pairs of validation/carry.py (docs/model.md,
    # "Co-articulation"); the field's own default stays "own", which is what a file without it was fitted with
    "refine": SearchSettings(ease="coarticulated"),
}


@dataclass(frozen=True, kw_only=True)
class Execution:
    """How a fit runs; nothing here changes which controllers it finds.

    Parameters
    ----------
    backend : {"reference", "brian2", "brian2-cython"}
        The simulator backend (:func:`snnctl.sim.available_backends`); a controller file records it.
    workers : int, optional
        Worker processes on this machine: 1 to the CPU count (default: the CPU count; 1 fits in this process).
    scheduler : str, optional
        Address of a Dask scheduler; ``client``: a ``distributed.Client``. Either one sends the DOFs to Dask.
    scheduler_timeout : float
        Seconds to wait for the scheduler before :class:`~snnctl.errors.SchedulerError`.
    batched : bool
        Evaluate each generation as one batch (default) or one simulation per genome (the paper's way).
    prune : bool, optional
        Cut hopeless candidates' simulations early (:func:`snnctl.search.fit_dof`); ``None``: the search's
        default (``paper`` prunes, ``refine`` does not).
    progress : bool or tqdm-like
        Show a progress bar on standard error, or advance an existing bar (with ``update``).
    announce : bool, optional
        Say on standard error when the simulator must be compiled first (default: with a progress bar).

    >>> Execution(workers=0)
    Traceback (most recent call last):
    ...
    snnctl.errors.SearchError: workers = 0; allowed: a whole number >= 1
    """

    backend: str = "reference"
    workers: int | None = None
    scheduler: str | None = None
    client: Any = None
    scheduler_timeout: float = 10.0
    batched: bool = True
    prune: bool | None = None
    progress: Any = True
    announce: bool | None = None

    def __post_init__(self) -> None:
        from snnctl.limits import cpu_count
        from snnctl.sim import get_backend

        get_backend(self.backend)
        w = self.workers
        if w is not None:
            if isinstance(w, bool) or not isinstance(w, int) or w < 1:
                raise SearchError(f"workers = {w!r}; allowed: a whole number >= 1")
            if w > cpu_count():
                raise ResourceLimitError(f"workers = {w}: this machine has {cpu_count()} CPUs; allowed 1 to "
                                         f"{cpu_count()} (more processes than CPUs only slow the fit down; use a "
                                         "Dask scheduler to go wider)")
        _check_flag("batched")(self.batched)
        _check_flag("prune", none=True)(self.prune)

    def replace(self, **changes: Any) -> Execution:
        """A copy with ``changes`` applied (checked again)."""
        return dataclasses.replace(self, **changes)


#: A fit in this process, without a progress bar: what a library call that fits one DOF needs.
IN_PROCESS = Execution(workers=1, progress=False)
