"""DOFs that do not really move, and rest (T-pose) frames at the start of a clip.

**Does not move.** A DOF whose range (max − min) is at most
:func:`still_tolerance` — :data:`STILL_RELATIVE` (0.1 %) of the largest DOF
range in the same clip, and never less than
:data:`~snnctl.motion.error.FLAT_RANGE` — "does not move": fitting skips it and
transfer leaves it at the clip's angles and reports it. The tolerance is
relative to the clip because rounding and axis conversions leave
numerical residue of 1e-6-3e-5° on DOFs that are really fixed (Blender's BVH
export), which is noise to any measure normalised by the DOF's range (ERR):
for the bundled walk (largest range 74°) the tolerance is 0.074°.

**Rest frames.** Mocap files often begin with a calibration pose: CMU's
start with a frame whose rotations are all zero (the T-pose). A leading frame
is a rest frame when every rotation except the root's is within
:data:`REST_TOLERANCE` of zero **and** the clip jumps out of it: the pose
change into the next frame (the Euclidean norm of the change of every DOF) is
more than :data:`REST_JUMP` times the largest frame-to-frame change anywhere
else in the clip. A smooth clip that happens to start at zero (a synthetic
sine) is therefore not cut. Measured with the first frame zeroed: bundled
DeepMimic clips 1.9-5.3 times, CMU 01_01 11.6 times; a sine starting at 0:
1.0.
:func:`drop_rest_frames` removes them; the command line reports them and drops
them with ``--drop-rest-frames``.

Examples
--------
>>> import numpy as np
>>> from snnctl.motion import load_bundled
>>> m = load_bundled("walk")
>>> rest_frames(m), round(float(np.degrees(still_tolerance(m))), 3)
(0, 0.074)
>>> posed = m.with_angles(np.vstack([np.zeros((1, m.n_dofs)), m.angles[1:]]))
>>> rest_frames(posed), drop_rest_frames(posed).n_frames
(1, 38)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from snnctl.motion.error import FLAT_RANGE

if TYPE_CHECKING:
    from snnctl.motion.model import Motion

__all__ = ["still_tolerance", "still_dofs", "rest_frames", "drop_rest_frames", "STILL_RELATIVE",
           "REST_TOLERANCE", "REST_JUMP"]

STILL_RELATIVE = 1e-3
"""A DOF moving less than this fraction of the clip's largest DOF range does not move."""

REST_TOLERANCE = float(np.deg2rad(1e-3))
"""Rotations within this of zero (radians; 0.001°, the precision of a 3-decimal BVH) count as zero in a rest pose."""

REST_JUMP = 1.5
"""A rest frame must be left by a pose change this many times the clip's largest other frame-to-frame change."""


def still_tolerance(motion: Motion) -> float:
    """Range (radians) at or below which a DOF of ``motion`` does not move.

    Examples
    --------
    >>> from snnctl.motion import load_bundled
    >>> round(float(np.degrees(still_tolerance(load_bundled("walk")))), 3)
    0.074
    """
    if motion.n_dofs == 0:
        return FLAT_RANGE
    return max(FLAT_RANGE, STILL_RELATIVE * float(np.ptp(motion.angles, axis=0).max()))


def still_dofs(motion: Motion) -> dict:
    """DOF name → range (radians) for every DOF of ``motion`` that does not move.

    Examples
    --------
    >>> from snnctl.motion import load_bundled
    >>> still_dofs(load_bundled("walk"))
    {'Neck.z': 0.0, 'Neck.y': 0.0, 'Neck.x': 0.0}
    """
    tol = still_tolerance(motion)
    ranges = np.ptp(motion.angles, axis=0) if motion.n_frames else np.zeros(motion.n_dofs)
    return {d: float(r) for d, r in zip(motion.dof_names, ranges) if r <= tol}


def rest_frames(motion: Motion) -> int:
    """Number of rest (all-zero, T-pose) frames at the start of ``motion`` (0 if none).

    Examples
    --------
    >>> from snnctl.motion import load_bundled
    >>> m = load_bundled("walk")
    >>> rest_frames(m)
    0
    >>> rest_frames(m.with_angles(np.vstack([np.zeros((2, m.n_dofs)), m.angles[2:]])))
    2
    """
    if motion.n_frames < 3 or motion.n_dofs == 0:
        return 0
    root = motion.skeleton.roots[0]
    cols = [i for i, d in enumerate(motion.dof_names) if d.rsplit(".", 1)[0] != root]
    if not cols:
        return 0
    body = motion.angles[:, cols]
    zero = np.all(np.abs(body) <= REST_TOLERANCE, axis=1)
    k = int(np.argmin(zero)) if not zero.all() else motion.n_frames
    if k == 0 or k >= motion.n_frames - 1:
        return 0
    steps = np.linalg.norm(np.diff(motion.angles, axis=0), axis=1)
    return k if steps[k - 1] > REST_JUMP * float(np.max(steps[k:])) else 0


def drop_rest_frames(motion: Motion) -> Motion:
    """``motion`` without its leading rest frames (:func:`rest_frames`), or ``motion`` itself if it has none.

    The kept frames keep their times; the clip then starts at the first kept frame.

    Examples
    --------
    >>> from snnctl.motion import load_bundled
    >>> m = load_bundled("walk")
    >>> drop_rest_frames(m) is m
    True
    >>> cut = drop_rest_frames(m.with_angles(np.vstack([np.zeros((1, m.n_dofs)), m.angles[1:]])))
    >>> cut.n_frames, float(cut.times[0]) == float(m.times[1])
    (38, True)
    """
    k = rest_frames(motion)
    return motion if k == 0 else motion.take_frames(np.s_[k:])
