"""The studio's one door into the search layer (:mod:`snnctl.search`).

Every call the studio makes into ``snnctl.search`` is in this module, so the
names of the search API (:mod:`snnctl.search`) are reconciled in one place.
The app (:mod:`snnctl.studio.app`) takes an *engine*: any object with the
functions below as attributes. This module is the default engine; tests may
pass a small fake with the same four functions.

The engine works on the clip clock (0 at the first frame) and hands back
reconstructions on the motion's frame times, plus a decimated copy on the
controller grid for the plot.

Functions
---------
fit(motion, dof, trigger_times, trigger_values, *, limit, eps, seed, should_stop) -> Outcome
simulate(motion, dof, word, trigger_times, trigger_values, *, seed) -> Outcome
save_session(path, motion, entries)
load_session(path, motion) -> list of dict
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from snnctl.errors import EngineUnavailableError
from snnctl.studio import _motion

__all__ = ["Outcome", "fit", "simulate", "save_session", "load_session", "available", "DT", "PLOT_POINTS"]

DT = 1e-3
"""Controller time step (s): the search layer's default."""

PLOT_POINTS = 600
"""At most this many samples of the controller grid are sent for the plot."""


@dataclass(frozen=True)
class Outcome:
    """One DOF's controller after a fit or a simulation."""

    word: str                 # canonical text
    genome: tuple | None      # None for a word the 7-number genome cannot express
    error: float | None       # per-sample mean ERR on the controller grid
    theta: np.ndarray         # reconstruction on the motion's frame times
    plot_t: np.ndarray        # decimated controller grid (clip clock)
    plot_theta: np.ndarray    # reconstruction on plot_t
    n_evaluated: int
    seconds: float
    stopped: str = ""         # why a fit ended: "eps", "limit", "exhausted", "cancelled" ("" for a simulation)


def available():
    """``(True, "")`` if :mod:`snnctl.search` can be imported, else ``(False, reason)``."""
    try:
        import snnctl.search  # noqa: F401
    except ImportError as exc:
        return False, f"the search layer (snnctl.search) is not available: {exc}"
    return True, ""


def _search():
    try:
        import snnctl.search as search
    except ImportError as exc:
        raise EngineUnavailableError(f"cannot retrain or simulate: the search layer (snnctl.search) is not installed "
                          f"or not built yet ({exc})") from None
    return search


def _task(search, motion, dof, times, values):
    # the search layer takes triggers on the motion's own clock and shifts them to the clip clock itself
    tr = _motion.as_triggers(times, values, t0=float(motion.times[0]))
    return search.make_task(motion, dof, dt=DT, triggers=tr)


def _outcome(motion, task, theta_grid, *, word, genome, error, n_evaluated, started, stopped=""):
    t = np.asarray(task.t, dtype=float)
    theta_grid = np.asarray(theta_grid, dtype=float)
    frame_t = _motion.clip_time(motion)
    theta = np.interp(frame_t, t, theta_grid)
    step = max(1, int(np.ceil(t.size / PLOT_POINTS)))
    idx = np.unique(np.r_[np.arange(0, t.size, step), t.size - 1])
    return Outcome(word=word, genome=None if genome is None else tuple(int(g) for g in genome),
                   error=None if error is None else float(error), theta=theta, plot_t=t[idx],
                   plot_theta=theta_grid[idx], n_evaluated=int(n_evaluated), seconds=time.perf_counter() - started,
                   stopped=stopped)


def _err(search, task, theta_grid):
    return float(search.track_error(task.reference, np.asarray(theta_grid)))


def fit(motion, dof, trigger_times, trigger_values, *, limit, eps, seed, should_stop):
    """Algorithm 2 for one DOF with the given triggers; ``should_stop()`` is polled between generations."""
    search = _search()
    started = time.perf_counter()
    task = _task(search, motion, dof, trigger_times, trigger_values)
    res = search.fit_dof(task, eps=eps, limit=limit, seed=seed, should_stop=should_stop)
    return _outcome(motion, task, res.theta, word=res.word, genome=res.genome, error=res.error,
                    n_evaluated=res.n_evaluated, started=started, stopped=getattr(res, "stopped", ""))


def simulate(motion, dof, word, trigger_times, trigger_values, *, seed):
    """Run the controller ``word`` (a :class:`snnctl.lang.Word`) on the target of the given triggers."""
    from snnctl.errors import NotRepresentableError
    from snnctl.lang import format_word, word_to_genome

    search = _search()
    started = time.perf_counter()
    task = _task(search, motion, dof, trigger_times, trigger_values)
    theta = search.simulate_controller(word, task.target, theta0=float(task.reference[0]), seed=seed)
    try:
        genome = word_to_genome(word)
    except NotRepresentableError:
        genome = None
    return _outcome(motion, task, theta, word=format_word(word), genome=genome, error=_err(search, task, theta),
                    n_evaluated=1, started=started)


def save_session(path, motion, entries, *, search_options=None):
    """Write the studio's controllers as a controller file of the search layer's format.

    ``entries`` are dicts with the fields of ``snnctl.search.ControllerEntry``
    (trigger times on the clip clock, as in controller files).
    """
    search = _search()
    cs = search.ControllerSet(
        entries={e["dof"]: search.ControllerEntry(
            dof=e["dof"], word=e["word"], genome=None if e["genome"] is None else tuple(e["genome"]),
            error=e["error"], trigger_times=tuple(map(float, e["trigger_times"])),
            trigger_values=tuple(map(float, e["trigger_values"])), seed=int(e["seed"]),
            n_evaluated=int(e["n_evaluated"])) for e in entries},
        motion=motion.name, duration=float(motion.duration), dt=DT,
        search=dict(search_options or {"tool": "snnctl studio"}))
    search.save_controllers(path, cs)


def load_session(path, motion):
    """Read a controller file; return its entries as dicts.

    For a file fitted on another motion (name or duration differ), the trigger
    times are ``None``: the studio keeps the loaded motion's own triggers and
    runs the controllers on them, as ``snnctl.search.reconstruct`` does.
    """
    search = _search()
    cs = search.load_controllers(path)
    own = cs.motion == motion.name and abs(float(cs.duration) - motion.duration) < 1e-6
    return [dict(dof=e.dof, genome=e.genome, word=e.word, error=e.error,
                 trigger_times=list(e.trigger_times) if own else None,
                 trigger_values=list(e.trigger_values) if own else None, seed=e.seed, n_evaluated=e.n_evaluated)
            for e in cs.entries.values()]
