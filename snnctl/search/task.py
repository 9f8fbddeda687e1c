"""One DOF's fitting problem as plain data: the time grid, the reference, the triggers and the target.

The controller runs on a fixed grid of step ``dt`` from the clip's start. The reference angle is resampled
onto it (linear interpolation between frames), the trigger points of Algorithm 1 are found on the frames
(the robust variant by default for motion capture above 60 fps, whose sensor noise would otherwise put a
trigger every few frames), and the target is the Algorithm 1 staircase on the grid.

Examples
--------
>>> from snnctl.motion import load_bundled
>>> task = make_task(load_bundled("walk"), "RightKnee.z")
>>> float(task.t[1] - task.t[0]), task.t.shape == task.reference.shape == task.target.shape
(0.001, True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from snnctl.errors import MotionError, ParameterError
from snnctl.motion import Triggers, find_triggers, find_triggers_robust, resample, target_staircase
from snnctl.motion.error import FLAT_RANGE

__all__ = ["DofTask", "make_task", "task_from_track", "ROBUST_ABOVE_FPS"]

#: Motion sampled faster than this gets the robust trigger detector by default.
ROBUST_ABOVE_FPS = 60.0


@dataclass(frozen=True, eq=False)
class DofTask:
    """Everything the search needs for one DOF (picklable, so it travels to worker processes)."""

    dof: str
    t: np.ndarray
    reference: np.ndarray
    triggers: Triggers
    target: np.ndarray
    dt: float

    @property
    def range(self):
        return float(np.ptp(self.reference))


def _check_dt(dt):
    if not (isinstance(dt, (int, float)) and 1e-5 <= dt <= 0.05):
        raise ParameterError(f"dt = {dt!r} s is out of range; allowed: 1e-5 to 0.05 s (default 0.001)")
    return float(dt)


def task_from_track(dof, times, values, *, dt=1e-3, triggers=None, robust=False):
    """Build a :class:`DofTask` from one angle track (frame ``times`` and ``values`` in radians)."""
    dt = _check_dt(dt)
    times = np.asarray(times, dtype=float)
    values = np.asarray(values, dtype=float)
    if np.ptp(values) <= FLAT_RANGE:
        raise MotionError(f"DOF {dof!r} never moves (range {np.ptp(values):.3g} rad); there is nothing to fit")
    if triggers is None:
        triggers = (find_triggers_robust if robust else find_triggers)(times, values)
    t_grid, ref = resample(times, values, dt)
    t0 = times[0]
    shifted = Triggers(triggers.times - t0, triggers.values, triggers.indices)
    target = target_staircase(shifted, t_grid - t_grid[0])
    return DofTask(dof=dof, t=t_grid - t_grid[0], reference=ref, triggers=shifted, target=target, dt=dt)


def make_task(motion, dof, *, dt=1e-3, triggers=None, robust=None):
    """Build the :class:`DofTask` of DOF ``dof`` of ``motion``.

    Parameters
    ----------
    motion : snnctl.motion.Motion
    dof : str
        DOF name, e.g. ``"RightKnee.z"`` (an unknown name raises ``UnknownDOFError`` with close matches).
    dt : float
        Controller time step (s).
    triggers : snnctl.motion.Triggers, optional
        Trigger points (times on the motion's clock); found with Algorithm 1 when omitted.
    robust : bool, optional
        Use the robust trigger detector; default: when the motion's frame rate exceeds 60 fps.
    """
    values = motion.dof(dof)
    if robust is None:
        robust = motion.fps > ROBUST_ABOVE_FPS
    return task_from_track(dof, motion.times, values, dt=dt, triggers=triggers, robust=robust)
