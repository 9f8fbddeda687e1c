"""The studio's one door into the search layer (:mod:`snnctl.search`).

Every call the studio makes into ``snnctl.search`` is in this module, so the
search API is reconciled in one place. The app (:mod:`snnctl.studio.app`)
takes an *engine*: any object with the functions below as attributes. This
module is the default engine; tests that need control over timing pass a
small fake with the same functions, by name.

The engine works on the clip clock (0 at the first frame) and hands back
reconstructions on the motion's frame times, plus a decimated copy on the
controller grid for the plot. The controller grid's step is the model's
``params.dt`` (:data:`snnctl.sim.DEFAULT_PARAMS`, or the loaded controller
file's parameters): the studio has no time step of its own.

Functions
---------
fit(motion, dof, trigger_times, trigger_values, settings, *, params, seed, should_stop) -> Outcome
simulate(motion, dof, word, trigger_times, trigger_values, settings, *, params, spec) -> Outcome
simulate_keys(motion, edits, settings, *, params) -> dict[str, Outcome]
save_session(path, motion, entries, *, params)
session_text(motion, entries, *, params) -> str
load_session(path, motion) -> LoadedSession
read_session(doc, motion, *, source) -> LoadedSession
warm_up(motion, params, settings) -> int

A session is written only after it was read back through the controller-file reader
(:func:`snnctl.search.controllers.controllers_from_data`): the studio never writes a file that ``snnctl``
cannot load.
"""

from __future__ import annotations

import functools
import json
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

import snnctl.search as search
from snnctl.errors import ControllerFileError, SnnctlError
from snnctl.search.controllers import controllers_from_data, controllers_to_data
from snnctl.search.settings import SearchSettings
from snnctl.sim import Params
from snnctl.sim import simulate as run_batch
from snnctl.spec import SPEC_FIELDS, ControllerSpec, SpecView
from snnctl.studio import _motion

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from snnctl._types import StrPath
    from snnctl.lang import Word
    from snnctl.motion import Motion

__all__ = ["Outcome", "LoadedSession", "fit", "simulate", "simulate_keys", "save_session", "session_text",
           "load_session", "read_session", "warm_up", "drive_of", "PLOT_POINTS"]

PLOT_POINTS = 600
"""At most this many samples of the controller grid are sent for the plot."""


@dataclass(frozen=True)
class Outcome(SpecView):
    """One DOF's controller after a fit or a simulation: its spec (whose fields read as the outcome's own) and
    what it does on the motion."""

    spec: ControllerSpec      # the controller (its word canonical text; its seed, genes, unit and drive)
    error: float | None       # per-sample mean ERR on the controller grid
    theta: np.ndarray         # reconstruction on the motion's frame times
    plot_t: np.ndarray        # decimated controller grid (clip clock)
    plot_theta: np.ndarray    # reconstruction on plot_t
    n_evaluated: int
    seconds: float
    stopped: str = ""         # why a fit ended: "eps", "limit", "exhausted", "cancelled" ("" for a simulation)
    measures: dict | None = None  # per method (snn, cubic, pchip, linear): ERR and the realism measures


@dataclass(frozen=True)
class LoadedSession:
    """A controller file as the studio uses it.

    ``entries`` are dicts: the DOF, its error, trigger points and candidates evaluated, and the fields of its
    :class:`~snnctl.spec.ControllerSpec`;
    for a file fitted on another motion (``same_motion`` false) their trigger
    times are ``None``: the studio keeps the loaded motion's own triggers and
    runs the controllers on them, as ``snnctl.search.reconstruct`` does.
    """

    entries: list
    params: Params
    motion: str
    duration: float
    same_motion: bool
    search: str = "refine"
    drive: str | None = None   # the controllers' drive (None: the search's own); each entry has its "lead"
    ease_choice: Any = None    # how the fit chose the eased drive's tangents (its search settings' "ease"), if not own


def drive_of(search_name: str, drive: str | None = None, lead: float | None = None) -> tuple[str, float]:
    """The drive ``(name, lead)`` of a session: the given one, or the search's own."""
    preset = search.SEARCH_PRESETS[search_name]
    return (preset.drive if drive is None else drive), float(preset.lead if lead is None else lead)


def _task(motion, dof, times, values, params, drive, ease=None):
    # the search layer takes triggers on the motion's own clock and shifts them to the clip clock itself
    # (an "ease" drive without its ease: fitted on this DOF through these triggers)
    tr = _motion.as_triggers(times, values, t0=float(motion.times[0]))
    return search.make_task(motion, dof, params=params, triggers=tr, drive=drive[0], lead=drive[1],
                            ease=ease if drive[0] == "ease" else None)


def _outcome(motion, task, theta_grid, spec, *, error, n_evaluated, started, stopped="", measured=True):
    t = np.asarray(task.t, dtype=float)
    theta_grid = np.asarray(theta_grid, dtype=float)
    frame_t = _motion.clip_time(motion)
    theta = np.interp(frame_t, t, theta_grid)
    step = max(1, int(np.ceil(t.size / PLOT_POINTS)))
    idx = np.unique(np.r_[np.arange(0, t.size, step), t.size - 1])
    measures = dof_panel_measures(motion, task, theta_grid) if measured else None
    return Outcome(spec=spec, error=None if error is None else float(error), theta=theta, plot_t=t[idx],
                   plot_theta=theta_grid[idx], n_evaluated=int(n_evaluated), seconds=time.perf_counter() - started,
                   stopped=stopped, measures=measures)


def dof_panel_measures(motion: Motion, task: Any, theta_grid: np.ndarray) -> dict[str, Any]:
    """ERR and the realism measures of the SNN and of every baseline through the same triggers, for the DOF panel.

    ``{"snn": {"err": ..., "velocity_error": ..., "peak_timing_error": ..., "sparc_error": ...}, "cubic": ...}``;
    NaN values (a segment that does not move) become ``None``.
    """
    from snnctl.motion.baselines import BASELINES
    from snnctl.motion.error import SEARCH_ERROR
    from snnctl.motion.realism import dof_measures, smoothing_for_fps

    tracks = {"snn": np.asarray(theta_grid, dtype=float)}
    tracks.update({name: fn(task.triggers, task.t) for name, fn in BASELINES.items()})
    m = dof_measures(task.reference, tracks, task.triggers.times, task.dt, smoothing=smoothing_for_fps(motion.fps))

    def clean(x):
        x = float(x)
        return x if np.isfinite(x) else None

    return {name: {"err": clean(SEARCH_ERROR(task.reference, tr)),
                   **{k: clean(m[name][k]) for k in ("velocity_error", "peak_timing_error", "sparc_error")}}
            for name, tr in tracks.items()}


def fit(motion: Motion, dof: str, trigger_times: ArrayLike, trigger_values: ArrayLike, settings: SearchSettings, *,
        params: Params, seed: int, should_stop: Callable[[], bool]) -> Outcome:
    """The search for one DOF with the given triggers; ``should_stop()`` is polled between generations.

    ``settings.ease`` (the ``"ease"`` drive only) chooses the tangents through these triggers as a fit does
    (:func:`snnctl.search.task.with_ease_policy`): ``"own"`` the DOF's pair, ``"directional"`` a pair per
    direction, ``"coarticulated"`` those and the co-articulation gains, numbers as they are.
    """
    from snnctl.search.task import with_ease_policy

    started = time.perf_counter()
    task = _task(motion, dof, trigger_times, trigger_values, params, (settings.drive, settings.lead))
    if settings.drive == "ease":
        task = with_ease_policy(task, settings.ease)
    res = search.fit_dof(task, settings, seed=seed, params=params, should_stop=should_stop)
    return _outcome(motion, task, res.theta, res.spec, error=res.error, n_evaluated=res.n_evaluated,
                    started=started, stopped=res.stopped)


def simulate(motion: Motion, dof: str, word: Word, trigger_times: ArrayLike, trigger_values: ArrayLike,
             settings: SearchSettings, *, params: Params, spec: ControllerSpec | None = None) -> Outcome:
    """Run the controller ``word`` (a :class:`snnctl.lang.Word`) on the target of the given triggers.

    Its seed, genes, unit, lead and ease are ``spec``'s (e.g. the DOF's controller before the word was edited);
    without one, seed 0, neutral genes, the settings' lead, the ``"ease"`` drive's ease fitted on the DOF through
    these triggers, and a ``scale`` (radians per controller unit) of the DOF's range for the range-normalised
    units, 1 for the absolute ones.
    """
    from snnctl.errors import NotRepresentableError
    from snnctl.lang import format_word, word_to_genome
    from snnctl.motion.error import SEARCH_ERROR

    started = time.perf_counter()
    lead = settings.lead if spec is None else spec.lead
    ease = spec.ease if spec is not None and settings.drive == "ease" else None
    task = _task(motion, dof, trigger_times, trigger_values, params, (settings.drive, lead), ease)
    seed, gain, speed = (0, 1.0, 1.0) if spec is None else (spec.seed, spec.gain, spec.speed)
    scale = spec.scale if spec is not None else (task.scale if settings.units == "range" else 1.0)
    from snnctl.sim.reference import assemble

    # through the compiled-controller cache a key move reads: the controller is compiled once, here
    key = (format_word(word), int(seed), float(gain), float(speed), float(scale), params)
    theta = run_batch(assemble([_template(*key)], params), task.target, theta0=float(task.reference[0]), params=params,
                      spikes=False).theta[0]
    try:
        genome = word_to_genome(word)
    except NotRepresentableError:
        genome = None
    error = float(SEARCH_ERROR(task.reference, np.asarray(theta)))
    made = ControllerSpec(word=key[0], genome=genome, gain=gain, speed=speed, scale=scale, seed=seed,
                          drive=task.drive, lead=task.lead, ease=task.ease)
    return _outcome(motion, task, theta, made, error=error, n_evaluated=1, started=started)


@functools.lru_cache(maxsize=1024)
def _template(word: str, seed: int, gain: float, speed: float, scale: float, params: Params) -> Any:
    """A controller's compiled template, cached on its values: a key move never re-parses or rebuilds a word."""
    from snnctl.lang import parse_word
    from snnctl.network import word_to_graph
    from snnctl.sim.reference import graph_template

    graph = word_to_graph(parse_word(word), seed=seed, gain=gain, speed=speed, scale=scale)
    return graph_template(graph, params)


@functools.lru_cache(maxsize=16)
def _batch(keys: tuple) -> Any:
    """The assembled batch of the controllers ``keys`` (each the arguments of :func:`_template`), cached: the
    next move of a key of the same controllers reuses it."""
    from snnctl.sim.reference import assemble

    return assemble([_template(*k) for k in keys], keys[0][-1])


def simulate_keys(motion: Motion, edits: Mapping[str, tuple[ControllerSpec, ArrayLike, ArrayLike]],
                  settings: SearchSettings, *, params: Params) -> dict[str, Outcome]:
    """Regenerate the in-betweens of DOFs whose keys moved: each DOF's controller driven through its keys.

    ``edits`` maps a DOF to ``(spec, trigger_times, trigger_values)`` (its fitted controller, its keys on the
    clip clock). Nothing is refitted: every DOF's controller is simulated on its new drive, all of them in one
    batched run of the simulator, with compiled controllers cached on their values. The outcomes carry the
    reconstruction and its ERR but no panel measures (``measures`` is None).

    >>> from snnctl.motion import load_bundled
    >>> from snnctl.sim import DEFAULT_PARAMS
    >>> walk = load_bundled("walk")
    >>> st = search.SEARCH_PRESETS["paper"]
    >>> word = "net theta_d -> theta { bus + { ff eN => syn MN[20] } bus - { ff eN => syn MN[20] } }"
    >>> spec = ControllerSpec(word=word)
    >>> out = simulate_keys(walk, {"RightKnee.z": (spec, [0.0, 0.6, walk.duration], [0.2, 1.0, 0.2])}, st,
    ...                     params=DEFAULT_PARAMS)
    >>> out["RightKnee.z"].theta.shape == (walk.n_frames,), out["RightKnee.z"].measures
    (True, None)
    """
    started = time.perf_counter()
    if not edits:
        return {}
    from snnctl.motion.error import SEARCH_ERROR

    tasks, keys = [], []
    for dof, (spec, times, values) in edits.items():
        ease = spec.ease if settings.drive == "ease" else None
        tasks.append(_task(motion, dof, times, values, params, (settings.drive, spec.lead), ease))
        keys.append((spec.word, int(spec.seed), float(spec.gain), float(spec.speed), float(spec.scale), params))
    target = np.vstack([task.target for task in tasks])
    theta0 = np.array([float(task.reference[0]) for task in tasks])
    theta = run_batch(_batch(tuple(keys)), target, theta0=theta0, params=params, spikes=False).theta
    return {task.dof: _outcome(motion, task, th, spec, error=float(SEARCH_ERROR(task.reference, th)), n_evaluated=1,
                               started=started, measured=False)
            for task, th, (spec, _, _) in zip(tasks, theta, edits.values())}


def _controller_set(motion: Motion, entries: Sequence[dict[str, Any]], *, params: Params, search_name: str,
                    drive: str | None, lead: float | None, ease_choice: Any) -> search.ControllerSet:
    """The studio's controllers as a checked :class:`snnctl.search.ControllerSet` (see :func:`save_session`)."""
    from dataclasses import asdict

    dr = drive_of(search_name, drive, lead)

    def ease_of(e):
        if dr[0] != "ease":
            return None
        if e.get("ease") is not None:
            return tuple(float(m) for m in e["ease"])
        return _task(motion, e["dof"], e["trigger_times"], e["trigger_values"], params, dr).ease

    def entry(e):
        spec = {k: e[k] for k in SPEC_FIELDS if k in e}
        spec.update(drive=dr[0], lead=dr[1] if e.get("lead") is None else e["lead"], ease=ease_of(e))
        return search.ControllerEntry(e["dof"], error=e["error"], trigger_times=tuple(map(float, e["trigger_times"])),
                                      trigger_values=tuple(map(float, e["trigger_values"])),
                                      n_evaluated=int(e["n_evaluated"]), **spec)

    try:
        cs = search.ControllerSet(
            entries={e["dof"]: entry(e) for e in entries},
            motion=motion.name, duration=float(motion.duration), dt=float(params.dt), params=asdict(params),
            search={"tool": "snnctl studio", "search": search_name,
                    **({} if ease_choice is None else {"ease": ease_choice})})
        # read it back as `snnctl` would read the file: what the reader refuses is never written
        controllers_from_data(json.loads(json.dumps(controllers_to_data(cs))), source="the session")
    except (SnnctlError, TypeError, ValueError, OverflowError) as exc:
        reason = str(exc).removeprefix("the session: ")
        raise ControllerFileError(f"cannot save the session: {reason}; nothing was written") from None
    return cs


def save_session(path: StrPath, motion: Motion, entries: Sequence[dict[str, Any]], *, params: Params,
                 search_name: str = "refine", drive: str | None = None, lead: float | None = None,
                 ease_choice: Any = None) -> None:
    """Write the studio's controllers as a controller file of the search layer's format (atomically).

    An entry of the ``"ease"`` drive without its ``ease`` gets the one fitted on its DOF through its triggers.
    The file is checked by the controller-file reader first: :class:`~snnctl.errors.ControllerFileError` (and
    nothing written) for controllers that ``snnctl.search.load_controllers`` would refuse.
    """
    search.save_controllers(path, _controller_set(motion, entries, params=params, search_name=search_name,
                                                  drive=drive, lead=lead, ease_choice=ease_choice))


def session_text(motion: Motion, entries: Sequence[dict[str, Any]], *, params: Params, search_name: str = "refine",
                 drive: str | None = None, lead: float | None = None, ease_choice: Any = None) -> str:
    """The text :func:`save_session` would write (for a download), checked the same way."""
    cs = _controller_set(motion, entries, params=params, search_name=search_name, drive=drive, lead=lead,
                         ease_choice=ease_choice)
    return json.dumps(controllers_to_data(cs), indent=1) + "\n"


def load_session(path: StrPath, motion: Motion) -> LoadedSession:
    """Read a controller file for ``motion``; see :class:`LoadedSession`."""
    try:
        cs = search.load_controllers(path)
    except SnnctlError:
        raise
    except (TypeError, ValueError, AttributeError, KeyError, OverflowError) as exc:
        # a field of the wrong type that the reader does not name itself: still the file's fault
        raise ControllerFileError(f"{Path(path).name}: corrupt controller file ({type(exc).__name__}: {exc})") \
            from None
    return _loaded(cs, motion, Path(path).name)


def read_session(doc: Any, motion: Motion, *, source: str) -> LoadedSession:
    """A controller file's decoded JSON ``doc`` (an upload) for ``motion``; messages name it ``source``."""
    try:
        cs = controllers_from_data(doc, source=source)
    except SnnctlError:
        raise
    except (TypeError, ValueError, AttributeError, KeyError, OverflowError, RecursionError) as exc:
        raise ControllerFileError(f"{source}: corrupt controller file ({type(exc).__name__}: {exc})") from None
    return _loaded(cs, motion, source)


def _loaded(cs: search.ControllerSet, motion: Motion, source: str) -> LoadedSession:
    own = cs.fitted_on(motion)
    entries = [dict(dof=e.dof, error=e.error, trigger_times=list(e.trigger_times) if own else None,
                    trigger_values=list(e.trigger_values) if own else None, n_evaluated=e.n_evaluated,
                    **e.spec.to_dict())
               for e in cs.entries.values()]
    name = cs.search.get("search")
    if name not in search.SEARCH_PRESETS:  # files from before the refine search: absolute controllers
        name = "refine" if any(e.scale != 1.0 for e in cs.entries.values()) else "paper"
    drives = sorted({e.drive for e in cs.entries.values()})
    if len(drives) > 1:
        raise ControllerFileError(f"{source}: its controllers were fitted with different drives "
                                  f"({', '.join(drives)}); the studio drives a session's controllers alike: refit "
                                  "them with one drive, or split the file")
    return LoadedSession(entries=entries, params=cs.model_params(), motion=cs.motion, duration=float(cs.duration),
                         same_motion=own, search=name, drive=drives[0] if drives else None,
                         ease_choice=cs.search.get("ease"))


def warm_up(motion: Motion, params: Params, settings: SearchSettings | None = None) -> int:
    """Warm the engine up for ``motion``: the first retrain and key move after it cost what later ones do.

    Loads (or compiles, once per machine) the simulator, then runs the studio's own paths once, as a retrain
    and a key move run them, on the first 2 s of the first moving DOF: one whole search with ``settings``
    (the session's; default the refine preset) through :func:`fit`, its panel measures, and
    :func:`simulate_keys` of the result. That imports and compiles what they need and fills the caches of the
    compiled candidates the search visits first, which every DOF's search shares. Returns the number of
    controllers evaluated (0 for a motion where nothing moves).
    """
    from snnctl.motion.clean import still_dofs
    from snnctl.search.character import warm_simulator

    warm_simulator()
    n = max(2, min(motion.n_frames, int(round(2.0 * motion.fps)) + 1))
    clip = motion if n == motion.n_frames else motion.take_frames(slice(0, n))
    still = still_dofs(clip)
    dof = next((d for d in clip.dof_names if d not in still), None)
    if dof is None:
        return 0
    settings = (settings if settings is not None else SearchSettings.preset("refine")).replace(limit=270)
    times, values = _motion.find_triggers(clip, dof)
    try:
        out = fit(clip, dof, times, values, settings, params=params, seed=0, should_stop=lambda: False)
    except SnnctlError:  # e.g. a slice where this DOF barely moves: the simulator is loaded all the same
        return 0
    simulate_keys(clip, {dof: (out.spec, times, values)}, settings, params=params)
    return int(out.n_evaluated)
