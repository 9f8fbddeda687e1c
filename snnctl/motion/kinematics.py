"""Whole joint rotations, forward kinematics and rotation-faithful error measures.

A joint's DOFs are the angles of its Euler order (:attr:`Motion.rotation_orders`,
intrinsic, the BVH convention); :func:`local_rotations` turns them back into one
:class:`scipy.spatial.transform.Rotation` per frame. :func:`forward_kinematics`
follows the BVH convention: a joint's world rotation is its parent's times its
own, and its world position is its parent's plus the parent's world rotation
applied to its offset — or to its position channels where it has them (a root
with ``X/Y/Zposition`` is placed at :attr:`Motion.root_positions`, other joints
at :attr:`Motion.joint_positions`), as Blender's and three.js's importers do.

:func:`rotation_error_deg` is the geodesic angle between two rotations of the
same joint (the angle of ``R_a⁻¹ R_b``, in degrees, 0-180), which, unlike a
per-DOF Euler difference, does not depend on the Euler order and does not blow
up near gimbal lock. :func:`position_error` is the mean distance between the
joints of two motions on the same skeleton.

Examples
--------
>>> from snnctl.motion import load_bundled
>>> m = load_bundled("walk")
>>> forward_kinematics(m).shape
(39, 18, 3)
>>> float(max(rotation_error_deg(m, m).values()))
0.0
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial.transform import Rotation

from snnctl.errors import MotionError

if TYPE_CHECKING:
    from snnctl.motion.model import Motion

__all__ = ["local_rotations", "forward_kinematics", "rotation_error_deg", "position_error"]


def local_rotations(motion: Motion) -> dict:
    """Joint name → per-frame local :class:`~scipy.spatial.transform.Rotation` (every joint that is no end site).

    A joint without rotation channels gets the identity; a joint with fewer
    than three is the product of its own axes in its channel order.

    Examples
    --------
    >>> from snnctl.motion.model import Joint, Motion, Skeleton
    >>> sk = Skeleton((Joint("Hip", None, (0, 0, 0), ("Zrotation",)), Joint("Knee", "Hip", (1, 0, 0), ("Zrotation",)),
    ...                Joint("Toe", "Knee", (1, 0, 0), end_site=True)))
    >>> m = Motion("bend", sk, ("Hip.z", "Knee.z"), [[0.0, 0.0], [np.pi / 2, 0.0]], [0.0, 0.1], fps=10)
    >>> rot = local_rotations(m)
    >>> sorted(rot), np.degrees(rot["Hip"].magnitude()).round(6).tolist()
    (['Hip', 'Knee'], [0.0, 90.0])
    """
    n = motion.n_frames
    out = {}
    for j in motion.skeleton.joints:
        if j.end_site:
            continue
        order = j.rotation_order
        if not order:
            out[j.name] = Rotation.identity(n)
            continue
        angles = np.stack([motion.dof(d) for d in j.dof_names], axis=1)
        out[j.name] = Rotation.from_euler(order, angles)
    return out


def forward_kinematics(motion: Motion) -> np.ndarray:
    """World positions of every joint (end sites included) per frame, shape ``(n_frames, n_joints, 3)``.

    Lengths are in the file's unit: metres for DeepMimic and glTF, CMU's ASF unit (1/0.45 inch) for the CMU BVH
    clips; :func:`snnctl.motion.units.to_metres` converts a motion to metres.

    Examples
    --------
    >>> from snnctl.motion.model import Joint, Motion, Skeleton
    >>> sk = Skeleton((Joint("Hip", None, (0, 0, 0), ("Zrotation",)), Joint("Knee", "Hip", (1, 0, 0), ("Zrotation",)),
    ...                Joint("Toe", "Knee", (1, 0, 0), end_site=True)))
    >>> m = Motion("bend", sk, ("Hip.z", "Knee.z"), [[0.0, 0.0], [np.pi / 2, 0.0]], [0.0, 0.1], fps=10)
    >>> pos = forward_kinematics(m)
    >>> pos.shape, pos[1, 2].round(6).tolist()
    ((2, 3, 3), [0.0, 2.0, 0.0])
    """
    sk = motion.skeleton
    n = motion.n_frames
    rot = local_rotations(motion)
    index = {j.name: i for i, j in enumerate(sk.joints)}
    pos = np.zeros((n, len(sk.joints), 3))
    world = {}
    for i, j in enumerate(sk.joints):
        has_pos = any(c.endswith("position") for c in j.channels)
        if j.parent is None:
            local = motion.root_positions if has_pos else np.tile(j.offset, (n, 1))
            pos[:, i] = local
            world[j.name] = rot[j.name]
            continue
        if has_pos:
            assert motion.joint_positions is not None  # set by Motion.__post_init__
            local = np.array(motion.joint_positions[j.name])
        else:
            local = np.tile(j.offset, (n, 1))
        parent_rot = world[j.parent]
        pos[:, i] = pos[:, index[j.parent]] + parent_rot.apply(local)
        if not j.end_site:
            world[j.name] = parent_rot * rot[j.name]
    return pos


def _check_pair(a, b):
    if a.skeleton.names != b.skeleton.names or a.n_frames != b.n_frames:
        raise MotionError(f"motions {a.name!r} and {b.name!r} must have the same joints and number of frames to "
                          f"be compared ({len(a.skeleton.names)} vs {len(b.skeleton.names)} joints, "
                          f"{a.n_frames} vs {b.n_frames} frames)")


def rotation_error_deg(a: Motion, b: Motion, *, reduce: str = "mean") -> dict:
    """Per joint, the geodesic angle between the local rotations of ``a`` and ``b`` in degrees.

    Parameters
    ----------
    a, b : Motion
        On the same skeleton (joint names) with the same number of frames; the
        Euler orders may differ.
    reduce : {"mean", "max", "none"}
        Mean or maximum over frames, or the per-frame array.

    Returns
    -------
    dict
        Joint name → error (only joints with rotation channels in either motion).

    Examples
    --------
    >>> from snnctl.motion.model import Joint, Motion, Skeleton
    >>> sk = Skeleton((Joint("Hip", None, (0, 0, 0), ("Zrotation",)), Joint("Knee", "Hip", (1, 0, 0), ("Zrotation",)),
    ...                Joint("Toe", "Knee", (1, 0, 0), end_site=True)))
    >>> m = Motion("bend", sk, ("Hip.z", "Knee.z"), [[0.0, 0.0], [np.pi / 2, 0.0]], [0.0, 0.1], fps=10)
    >>> bent = m.with_angles([[0.0, 0.0], [np.pi / 2, np.pi / 2]])
    >>> rotation_error_deg(m, bent), rotation_error_deg(m, bent, reduce="max")
    ({'Hip': 0.0, 'Knee': 45.0}, {'Hip': 0.0, 'Knee': 90.0})
    """
    _check_pair(a, b)
    ra, rb = local_rotations(a), local_rotations(b)
    out = {}
    for j in a.skeleton.joints:
        if j.end_site or not (j.rotation_order or b.skeleton.joint(j.name).rotation_order):
            continue
        ang = np.degrees((ra[j.name].inv() * rb[j.name]).magnitude())
        out[j.name] = ang if reduce == "none" else float(ang.max() if reduce == "max" else ang.mean())
    return out


def position_error(a: Motion, b: Motion) -> float:
    """Mean distance between corresponding joints of ``a`` and ``b`` over every joint and frame (file units).

    Examples
    --------
    >>> from snnctl.motion.model import Joint, Motion, Skeleton
    >>> sk = Skeleton((Joint("Hip", None, (0, 0, 0), ("Zrotation",)), Joint("Knee", "Hip", (1, 0, 0), ("Zrotation",)),
    ...                Joint("Toe", "Knee", (1, 0, 0), end_site=True)))
    >>> m = Motion("bend", sk, ("Hip.z", "Knee.z"), [[0.0, 0.0], [np.pi / 2, 0.0]], [0.0, 0.1], fps=10)
    >>> bent = m.with_angles([[0.0, 0.0], [np.pi / 2, np.pi / 2]])
    >>> round(position_error(m, bent), 6)
    0.235702
    """
    _check_pair(a, b)
    return float(np.linalg.norm(forward_kinematics(a) - forward_kinematics(b), axis=-1).mean())
