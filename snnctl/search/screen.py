"""Screening windows: a long clip's search scores candidates on a few short windows, the whole clip only at the end.

A DOF's search costs (candidates × steps): every candidate runs over the whole clip, so a 38-s capture costs
38 times a 1-s one. Most of those candidates are only compared with each other, and a ranking needs far less
of the clip than a final score. :func:`screen_task` makes a :class:`WindowedTask`: ``n`` windows of ``seconds``
each, evenly spread over the clip, each simulated from ``burn_in`` seconds before it (a controller starting at
rest needs time to settle, and facilitation builds up with a time constant of 333 ms; the burn-in is
simulated, not scored). The windows cover at
least :data:`MIN_FRACTION` of the clip. The search ranks on the windows and then scores its finalists on the
whole clip (successive halving in two rungs; :func:`snnctl.search.fit_dof`), so the chosen controller's error
is always the exact whole-clip ERR.

The windowed error is the per-sample ERR pooled over the scored samples of every window, relative to the
*whole* clip's range (so a window where the joint hardly moves weighs no more than its samples); with a
custom ``error`` objective, the windows' errors are averaged, weighted by their scored samples.

Examples
--------
>>> from snnctl.motion import load_bundled
>>> from snnctl.search.task import make_task
>>> task = make_task(load_bundled("cmu_01_01"), "RightUpLeg.z")
>>> w = screen_task(task, seconds=0.5, n=3)
>>> len(w.windows), w.scored_samples < task.t.size
(3, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from snnctl.motion.triggers import Triggers

__all__ = ["WindowedTask", "screen_task", "screen_plan", "SCREEN_MIN_S", "WINDOW_S", "MIN_FRACTION", "MIN_WINDOWS",
           "BURN_IN_S", "FINALISTS"]

#: Clips at least this long (s) are screened by default.
SCREEN_MIN_S = 12.0
#: Length (s) of one screening window.
WINDOW_S = 1.5
#: The windows cover at least this fraction of the clip.
MIN_FRACTION = 0.25
#: At least this many windows.
MIN_WINDOWS = 4
#: Simulated, unscored lead-in of each window (s).
BURN_IN_S = 0.5
#: Candidates of each phase (discrete, tuning) scored on the whole clip.
FINALISTS = 6


@dataclass(frozen=True, eq=False)
class WindowedTask:
    """A :class:`~snnctl.search.DofTask` seen through windows; scoring attributes are the whole task's.

    A view of one clip (:class:`~snnctl.search.task.Task`): its ``members`` are itself, its ``windows`` the
    slices it is scored on.
    """

    full: Any
    windows: tuple        # DofTasks: slices of the full task (burn-in included)
    skip: tuple           # per window: samples of burn-in (simulated, not scored)
    offsets: tuple        # per window: index of its first sample in the full task

    @property
    def dof(self) -> str:
        return str(self.full.dof)

    @property
    def scale(self) -> float:
        return float(self.full.scale)

    @property
    def drive(self) -> str:
        return str(self.full.drive)

    @property
    def lead(self) -> float:
        return float(self.full.lead)

    @property
    def ease(self) -> Any:
        return self.full.ease

    @property
    def dt(self) -> float:
        return float(self.full.dt)

    @property
    def members(self) -> tuple[WindowedTask]:
        """One clip, seen through its windows: a family of one."""
        return (self,)

    def with_members(self, members: tuple[Any, ...]) -> Any:
        """The one member given (a family of one is that member)."""
        (member,) = members
        return member

    @property
    def scored_samples(self) -> int:
        """Samples scored over all windows."""
        return int(sum(w.t.size - k for w, k in zip(self.windows, self.skip)))


def screen_plan(duration: float, *, seconds: float = WINDOW_S, fraction: float = MIN_FRACTION) -> int:
    """How many windows of ``seconds`` cover ``fraction`` of a clip of ``duration`` s (0: do not screen).

    >>> screen_plan(4.0), screen_plan(12.0), screen_plan(37.6), screen_plan(60.0)
    (0, 4, 7, 10)
    """
    if duration < SCREEN_MIN_S:
        return 0
    return max(MIN_WINDOWS, int(math.ceil(fraction * duration / seconds)))


def _slice(task: Any, lo: int, hi: int) -> Any:
    t0 = float(task.t[lo])
    times, values = task.triggers.times, task.triggers.values
    inside = (times > t0) & (times < float(task.t[hi - 1]))
    # the window's own triggers: its ends (the reference there) and the triggers inside
    tr = Triggers(np.r_[0.0, times[inside] - t0, float(task.t[hi - 1]) - t0],
                  np.r_[task.reference[lo], values[inside], task.reference[hi - 1]],
                  np.full(int(inside.sum()) + 2, -1))
    return replace(task, t=task.t[lo:hi] - t0, reference=task.reference[lo:hi], target=task.target[lo:hi],
                   triggers=tr)


def screen_task(task: Any, *, seconds: float = WINDOW_S, n: int | None = None,
                burn_in: float = BURN_IN_S) -> Any:
    """The :class:`WindowedTask` of ``task`` (a family: each member windowed), or ``task`` if it is too short.

    ``n`` windows (default :func:`screen_plan`) of ``seconds`` each, evenly spaced from the clip's start to
    its end. The drive is sliced from the whole task's target, so every window sees exactly what the
    controller sees on the whole clip.
    """
    return task.with_members(tuple(_screen_clip(m, seconds=seconds, n=n, burn_in=burn_in) for m in task.members))


def _screen_clip(task: Any, *, seconds: float, n: int | None, burn_in: float) -> Any:
    size = task.t.size
    duration = float(task.t[-1] - task.t[0])
    n = screen_plan(duration, seconds=seconds) if n is None else int(n)
    w = int(round(seconds / task.dt))
    b = int(round(burn_in / task.dt))
    if n <= 0 or n * (w + b) >= size:
        return task
    starts = np.linspace(0, size - w, n).round().astype(int)
    windows, skip, offsets = [], [], []
    for s in starts:
        lo = max(0, int(s) - b)
        windows.append(_slice(task, lo, int(s) + w))
        skip.append(int(s) - lo)
        offsets.append(lo)
    return WindowedTask(full=task, windows=tuple(windows), skip=tuple(skip), offsets=tuple(offsets))
