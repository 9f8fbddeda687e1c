"""Thin adapters over the motion layer (:mod:`snnctl.motion`) that the studio needs.

The motion layer is being built at the same time as the studio; where a function
the studio needs is not there yet (trigger points, the target staircase), the
studio uses the small implementation below, written to the same definition
(Algorithm 1 of §3.5). Each adapter first tries the motion layer's own function.
"""

from __future__ import annotations

import numpy as np

from snnctl.errors import MotionError

__all__ = ["load_motion", "load_default_motion", "DEFAULT_MOTION", "find_triggers", "target_staircase",
           "reference_at", "format_bvh"]

DEFAULT_MOTION = "walk"
"""The bundled clip the studio opens when no motion file is named."""


def load_motion(path):
    """Read a motion file, or a bundled clip when ``path`` names one (``walk``, ``cmu_01_01``...)."""
    from snnctl.motion.datasets import BUNDLED, load_bundled
    from snnctl.motion.load import load_motion as _load

    if str(path) in BUNDLED:
        return load_bundled(str(path))
    return _load(path)


def load_default_motion():
    """The bundled walking clip."""
    return load_motion(DEFAULT_MOTION)


def clip_time(motion):
    """Frame times on the controller's clock (0 at the first frame)."""
    return np.asarray(motion.times, dtype=float) - float(motion.times[0])


def reference_at(motion, dof, times):
    """The reference angle of ``dof`` at arbitrary clip ``times`` (linear between frames)."""
    return np.interp(np.asarray(times, dtype=float), clip_time(motion), motion.dof(dof))


def find_triggers(motion, dof):
    """Algorithm 1: ``(times, values)`` of the trigger points of ``dof`` on the clip clock.

    Start and end, and every frame where the sign of the derivative changes.
    Uses ``snnctl.motion.find_triggers_robust`` when the motion layer has it
    (its defaults are chosen for noisy 120 fps capture), else the exact algorithm.
    """
    try:  # the motion layer's own implementation, when it has landed
        from snnctl.motion import triggers as _tr  # type: ignore[attr-defined]

        fn = getattr(_tr, "find_triggers_robust" if motion.fps > 60 else "find_triggers")
        trig = fn(motion, dof) if _takes_motion(fn) else fn(clip_time(motion), motion.dof(dof))
        return np.asarray(trig.times, float), np.asarray(trig.values, float)
    except (ImportError, AttributeError, TypeError):
        pass
    t = clip_time(motion)
    theta = np.asarray(motion.dof(dof), dtype=float)
    if t.size < 2:
        return t.copy(), theta.copy()
    d = np.sign(np.diff(theta))
    # carry the last non-zero slope over flat stretches so a plateau is not a turning point
    for i in range(1, d.size):
        if d[i] == 0:
            d[i] = d[i - 1]
    turns = [i + 1 for i in range(d.size - 1) if d[i] != 0 and d[i + 1] != 0 and d[i] != d[i + 1]]
    idx = np.array(sorted({0, *turns, t.size - 1}), dtype=int)
    return t[idx].copy(), theta[idx].copy()


def _takes_motion(fn):
    import inspect

    try:
        first = next(iter(inspect.signature(fn).parameters))
    except (TypeError, ValueError, StopIteration):
        return False
    return first in ("motion", "m")


def target_staircase(trigger_times, trigger_values, t):
    """The Algorithm 1 target on times ``t``: the value of the next trigger at or after each time.

    Times after the last trigger hold the last value.
    """
    s = np.asarray(trigger_times, dtype=float)
    g = np.asarray(trigger_values, dtype=float)
    if s.size == 0:
        raise MotionError("a target staircase needs at least one trigger point")
    k = np.searchsorted(s, np.asarray(t, dtype=float) - 1e-12, side="left")
    return g[np.minimum(k, s.size - 1)]


def format_bvh(motion):
    """The BVH text of ``motion`` (the motion layer's writer)."""
    from snnctl.motion.bvh import format_bvh as _fmt

    return _fmt(motion)
