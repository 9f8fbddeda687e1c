"""The few motion-layer calls the studio makes, on the studio's clock.

The studio keeps trigger times on the *clip clock* (0 at the first frame), the
clock of controller files and of the search layer's ``DofTask``; the motion
layer's functions take the motion's own frame times. These adapters convert.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from snnctl._types import StrPath
    from snnctl.motion import Motion, Triggers

__all__ = ["load_motion", "load_default_motion", "DEFAULT_MOTION", "clip_time", "reference_at", "find_triggers",
           "as_triggers", "target_staircase", "drive_target", "fitted_ease", "format_bvh"]

DEFAULT_MOTION = "walk"
"""The bundled clip the studio opens when no motion file is named."""


def load_motion(path: StrPath) -> Motion:
    """Read a motion file, or a bundled clip when ``path`` names one (``walk``, ``cmu_01_01``...)."""
    from pathlib import Path

    from snnctl.motion import load_bundled
    from snnctl.motion import load_motion as _load
    from snnctl.motion.datasets import BUNDLED

    if str(path) in BUNDLED and not Path(path).exists():
        return load_bundled(str(path))
    return _load(path)


def load_default_motion() -> Motion:
    """The bundled walking clip."""
    return load_motion(DEFAULT_MOTION)


def clip_time(motion: Motion) -> np.ndarray:
    """Frame times on the controller's clock (0 at the first frame)."""
    return np.asarray(motion.times, dtype=float) - float(motion.times[0])


def reference_at(motion: Motion, dof: str, times: ArrayLike) -> np.ndarray:
    """The reference angle of ``dof`` at arbitrary clip ``times`` (linear between frames)."""
    return np.interp(np.asarray(times, dtype=float), clip_time(motion), motion.dof(dof))


def find_triggers(motion: Motion, dof: str, mode: str = "auto") -> tuple[np.ndarray, np.ndarray]:
    """Algorithm 1: ``(times, values)`` of the trigger points of ``dof``, times on the clip clock.

    ``mode``: ``snnctl.motion.detect_triggers``'s (``auto`` chooses exact or robust from the track's measured
    noise, as the search layer does).
    """
    from snnctl.motion.triggers import detect_triggers

    tr = detect_triggers(motion.times, motion.dof(dof), mode=mode)
    return np.asarray(tr.times, dtype=float) - float(motion.times[0]), np.asarray(tr.values, dtype=float)


def as_triggers(trigger_times: ArrayLike, trigger_values: ArrayLike, *, t0: float = 0.0) -> Triggers:
    """A :class:`snnctl.motion.Triggers` from studio lists (``t0`` shifts clip times to another clock)."""
    from snnctl.motion import Triggers

    times = np.asarray(trigger_times, dtype=float) + float(t0)
    return Triggers(times, np.asarray(trigger_values, dtype=float), np.full(times.size, -1))


def target_staircase(trigger_times: ArrayLike, trigger_values: ArrayLike, t: ArrayLike) -> np.ndarray:
    """The Algorithm 1 target at clip times ``t`` (``snnctl.motion.target_staircase``)."""
    from snnctl.motion import target_staircase as staircase

    return staircase(as_triggers(trigger_times, trigger_values), np.asarray(t, dtype=float))


def drive_target(trigger_times: ArrayLike, trigger_values: ArrayLike, t: ArrayLike, drive: str,
                 lead: float, ease: Any = None) -> np.ndarray:
    """The controller's drive at clip times ``t`` (``snnctl.motion.drive_signal``; ``ease`` for ``"ease"``)."""
    from snnctl.motion import drive_signal

    return drive_signal(as_triggers(trigger_times, trigger_values), np.asarray(t, dtype=float), drive, lead, ease)


def fitted_ease(trigger_times: ArrayLike, trigger_values: ArrayLike, t: ArrayLike,
                reference: ArrayLike, policy: Any = "own") -> tuple[float, ...]:
    """The ease a fit with the ease ``policy`` would give a DOF (its angles ``reference`` at clip times ``t``)
    through these triggers: ``"own"`` (and ``"shared"``) one pair, ``"directional"`` four numbers,
    ``"coarticulated"`` six (:func:`snnctl.motion.drive.fit_ease`), numbers as they are."""
    from snnctl.motion.drive import fit_ease

    if not isinstance(policy, str):
        return tuple(float(m) for m in policy)
    return fit_ease([(as_triggers(trigger_times, trigger_values), np.asarray(t, dtype=float),
                      np.asarray(reference, dtype=float))], directional=policy == "directional",
                    coarticulated=policy == "coarticulated")


def format_bvh(motion: Motion) -> str:
    """The BVH text of ``motion`` (the motion layer's writer)."""
    from snnctl.motion import format_bvh as _fmt

    return _fmt(motion)
