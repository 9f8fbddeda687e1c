"""One DOF's fitting problem as plain data: the time grid, the reference, the triggers, the target, the scale.

The controller runs on a fixed grid of the model's time step (``params.dt``, one ``dt`` for the model, the
search, the studio and resampling) from the clip's start. The reference angle is resampled onto it (linear
interpolation between frames), the trigger points of Algorithm 1 are found on the frames (the robust variant
by default for motion capture above 60 fps, whose sensor noise would otherwise put a trigger every few
frames), and the target is the Algorithm 1 staircase on the grid.

``scale`` is the DOF's range (max - min of the reference, radians): a controller fitted on this task works
in units of it (see ``docs/model.md``, "Range-normalised units"), and keeps it when it drives another motion.

Examples
--------
>>> from snnctl.motion import load_bundled
>>> task = make_task(load_bundled("walk"), "RightKnee.z")
>>> float(task.t[1] - task.t[0]), task.t.shape == task.reference.shape == task.target.shape
(0.001, True)
>>> round(task.scale, 3) == round(task.range, 3)
True
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from snnctl.errors import MotionError
from snnctl.motion import Motion, Triggers, find_triggers, find_triggers_robust, resample, target_staircase
from snnctl.motion.error import FLAT_RANGE
from snnctl.sim import DEFAULT_PARAMS, Params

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
    scale: float

    @property
    def range(self) -> float:
        """max - min of the reference (radians)."""
        return float(np.ptp(self.reference))


def task_from_track(dof: str, times: Any, values: Any, *, params: Params = DEFAULT_PARAMS,
                    triggers: Triggers | None = None, robust: bool = False, scale: float | None = None) -> DofTask:
    """Build a :class:`DofTask` from one angle track (frame ``times`` and ``values`` in radians).

    ``scale`` defaults to the track's range; pass a controller's own scale to drive it on another track.
    """
    dt = params.dt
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
    scale = float(np.ptp(ref)) if scale is None else float(scale)
    if not (np.isfinite(scale) and scale > 0):
        raise MotionError(f"DOF {dof!r}: scale {scale!r} is not a positive number of radians")
    return DofTask(dof=dof, t=t_grid - t_grid[0], reference=ref, triggers=shifted, target=target, dt=dt,
                   scale=scale)


def make_task(motion: Motion, dof: str, *, params: Params = DEFAULT_PARAMS, triggers: Triggers | None = None,
              robust: bool | None = None, scale: float | None = None) -> DofTask:
    """Build the :class:`DofTask` of DOF ``dof`` of ``motion``.

    Parameters
    ----------
    motion : snnctl.motion.Motion
    dof : str
        DOF name, e.g. ``"RightKnee.z"`` (an unknown name raises ``UnknownDOFError`` with close matches).
    params : Params
        The model parameters; their ``dt`` is the grid step.
    triggers : snnctl.motion.Triggers, optional
        Trigger points (times on the motion's clock); found with Algorithm 1 when omitted.
    robust : bool, optional
        Use the robust trigger detector; default: when the motion's frame rate exceeds 60 fps.
    scale : float, optional
        The controller's unit in radians (default: the DOF's range on this motion).
    """
    values = motion.dof(dof)
    if robust is None:
        robust = motion.fps > ROBUST_ABOVE_FPS
    return task_from_track(dof, motion.times, values, params=params, triggers=triggers, robust=robust,
                           scale=scale)
