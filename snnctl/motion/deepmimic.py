"""Read DeepMimic humanoid clips (JSON ``{"Loop": ..., "Frames": [[44 numbers], ...]}``).

Each frame is ``[duration, root_pos(3), root_rot(4), chest(4), neck(4),
right_hip(4), right_knee(1), right_ankle(4), right_shoulder(4), right_elbow(1),
left_hip(4), left_knee(1), left_ankle(4), left_shoulder(4), left_elbow(1)]``
with quaternions ``(w, x, y, z)`` and single angles in radians. ``duration`` is
the time to the next frame, so frame ``k`` is at ``sum(duration[:k])``.

**Euler order, per joint and per clip.** Every quaternion joint becomes three
DOFs ``Joint.z``, ``Joint.y``, ``Joint.x`` through
``scipy.spatial.transform.Rotation.as_euler(order)``. By default the order is
``"ZYX"`` (intrinsic Z, then Y, then X: BVH channels ``Zrotation Yrotation
Xrotation``, the CMU order): the character is y-up and faces +x, so z is the
flexion axis and comes first. But a spherical joint that moves far (a
shoulder raised above the head, a root in a spin or a roll) drives the middle
angle towards ±90°, where the decomposition is singular (gimbal lock) and
single frames show Euler jumps far larger than the rotation change. So each
joint keeps ``ZYX`` only while its middle angle stays within
±:data:`GIMBAL_LIMIT_DEG` (60°) over the clip; otherwise it gets, of the six
Tait-Bryan orders, the one whose largest middle angle is smallest
(:func:`choose_euler_order`; ``euler="ZYX"`` forces one order). The order is
in the BVH channels, so the file plays with the same rotations. :func:`~snnctl.motion.bvh.write_bvh` writes the
same order, so a clip written as BVH plays with the same poses. Knees and
elbows are DeepMimic revolute joints about z and stay one DOF
(``RightKnee.z``).

**Skeleton.** Joint offsets (metres) are DeepMimic's ``humanoid3d`` character
(``data/characters/humanoid3d.txt``, ``AttachX/Y/Z`` of each joint, copied in
:data:`HUMANOID3D_OFFSETS`). The wrist end sites are that file's fixed wrist
joints. The head and toe end sites are **approximations** from the drawn
shapes (head: the neck sphere's centre, 0.175 m above the neck; toe: the front
of the 0.177 m foot box centred 0.045 m ahead of the ankle).

Examples
--------
>>> from snnctl.motion.datasets import bundled_path
>>> m = read_deepmimic(bundled_path("walk"))
>>> m.n_frames, round(m.duration, 2), m.dof("RightKnee.z").shape
(39, 1.27, (39,))
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from snnctl._types import StrPath
from snnctl.errors import MotionError, MotionFormatError
from snnctl.limits import MAX_FRAMES, MAX_JSON_BYTES, check_frame_time, check_limit, check_motion_size, load_json
from snnctl.motion._text import quirk, read_text, sniff
from snnctl.motion.model import POSITION_CHANNELS, Joint, Motion, Skeleton, unwrap_columns

__all__ = ["read_deepmimic", "parse_deepmimic", "humanoid3d_skeleton", "HUMANOID3D_OFFSETS", "EULER_ORDER",
           "EULER_ORDERS", "GIMBAL_LIMIT_DEG", "choose_euler_order", "QUAT_NORM_TOLERANCE", "MIN_QUAT_NORM"]

QUAT_NORM_TOLERANCE = 1e-3
"""Quaternion norms within this of 1 are normalised silently (rounding in the file); others with a warning."""

MIN_QUAT_NORM = 1e-6
"""Quaternions shorter than this are refused: they name no rotation."""

EULER_ORDER = "ZYX"
"""Default Euler order of a DeepMimic quaternion joint (intrinsic, BVH channel order)."""

EULER_ORDERS = ("ZYX", "ZXY", "YZX", "YXZ", "XYZ", "XZY")
"""The six Tait-Bryan orders :func:`choose_euler_order` picks from (the default first)."""

GIMBAL_LIMIT_DEG = 60.0
"""A joint keeps :data:`EULER_ORDER` while its middle Euler angle stays within ±this many degrees."""

# name, parent, offset, number of values in a frame (4 = quaternion, 1 = revolute about z, 0 = end site)
HUMANOID3D_OFFSETS = (
    ("Root", None, (0.0, 0.0, 0.0), 4),
    ("Chest", "Root", (0.0, 0.236151, 0.0), 4),
    ("Neck", "Chest", (0.0, 0.223894, 0.0), 4),
    ("Neck_End", "Neck", (0.0, 0.175, 0.0), 0),
    ("RightShoulder", "Chest", (-0.02405, 0.24350, 0.18311), 4),
    ("RightElbow", "RightShoulder", (0.0, -0.274788, 0.0), 1),
    ("RightElbow_End", "RightElbow", (0.0, -0.258947, 0.0), 0),
    ("LeftShoulder", "Chest", (-0.02405, 0.24350, -0.18311), 4),
    ("LeftElbow", "LeftShoulder", (0.0, -0.274788, 0.0), 1),
    ("LeftElbow_End", "LeftElbow", (0.0, -0.258947, 0.0), 0),
    ("RightHip", "Root", (0.0, 0.0, 0.084887), 4),
    ("RightKnee", "RightHip", (0.0, -0.421546, 0.0), 1),
    ("RightAnkle", "RightKnee", (0.0, -0.409870, 0.0), 4),
    ("RightAnkle_End", "RightAnkle", (0.1335, -0.0225, 0.0), 0),
    ("LeftHip", "Root", (0.0, 0.0, -0.084887), 4),
    ("LeftKnee", "LeftHip", (0.0, -0.421546, 0.0), 1),
    ("LeftAnkle", "LeftKnee", (0.0, -0.409870, 0.0), 4),
    ("LeftAnkle_End", "LeftAnkle", (0.1335, -0.0225, 0.0), 0),
)

# Joint order of the frame vector after duration and root position.
_FRAME_ORDER = ("Root", "Chest", "Neck", "RightHip", "RightKnee", "RightAnkle", "RightShoulder", "RightElbow",
                "LeftHip", "LeftKnee", "LeftAnkle", "LeftShoulder", "LeftElbow")
_FRAME_LEN = 44


def choose_euler_order(rotations: Rotation, *, default: str = EULER_ORDER, limit_deg: float = GIMBAL_LIMIT_DEG) -> str:
    """The Euler order for one joint's rotations over a clip that keeps clear of gimbal lock.

    ``default`` unless its middle angle exceeds ``limit_deg`` somewhere in the clip; then the order of
    :data:`EULER_ORDERS` whose largest middle angle is smallest.

    Examples
    --------
    >>> import numpy as np
    >>> from scipy.spatial.transform import Rotation
    >>> spin = Rotation.from_euler("Y", np.linspace(0, 2 * np.pi, 50)[:, None])  # a full turn about y
    >>> choose_euler_order(Rotation.from_euler("Z", np.linspace(0, 1, 50)[:, None])), choose_euler_order(spin)
    ('ZYX', 'ZXY')
    """
    def worst(order):
        return float(np.degrees(np.abs(rotations.as_euler(order)[:, 1])).max())

    if worst(default) <= limit_deg:
        return default
    return min(EULER_ORDERS, key=worst)


def humanoid3d_skeleton(orders: dict[str, str] | None = None) -> Skeleton:
    """The DeepMimic humanoid3d skeleton (metres, y up, facing +x).

    ``orders`` maps quaternion joints to their Euler order (default :data:`EULER_ORDER` for every one).

    Examples
    --------
    >>> sk = humanoid3d_skeleton()
    >>> sk.roots, len(sk.dof_names), sk.joint("RightKnee").dof_names, sk.joint("Chest").rotation_order
    (('Root',), 31, ('RightKnee.z',), 'ZYX')
    >>> humanoid3d_skeleton({"Chest": "XYZ"}).joint("Chest").rotation_order
    'XYZ'
    """
    orders = orders or {}
    joints = []
    for name, parent, offset, size in HUMANOID3D_OFFSETS:
        if size == 0:
            joints.append(Joint(name, parent, offset, (), end_site=True))
            continue
        order = orders.get(name, EULER_ORDER)
        rot = tuple(f"{a}rotation" for a in order) if size == 4 else ("Zrotation",)
        joints.append(Joint(name, parent, offset, (POSITION_CHANNELS + rot) if parent is None else rot))
    return Skeleton(tuple(joints))


def _err(source, msg):
    return MotionFormatError(f"{source}: {msg}")


def _finite(v):
    try:
        return math.isfinite(float(v))
    except OverflowError:  # an integer too large for a float (JSON allows any number of digits)
        return False


def _show(v):
    text = repr(v)
    return text if len(text) <= 60 else f"{text[:57]}..."


def parse_deepmimic(text: str, *, source: str = "<string>", name: str | None = None, strict: bool = False,
                    euler: str = "auto") -> Motion:
    """Parse the JSON text of a DeepMimic clip; see :func:`read_deepmimic`.

    Examples
    --------
    >>> import json
    >>> q = [1.0, 0.0, 0.0, 0.0]
    >>> frame = [0.5, 0.0, 0.9, 0.0] + q * 4 + [0.3] + q * 2 + [0.0] + q + [0.3] + q * 2 + [0.0]
    >>> text = json.dumps({"Loop": "wrap", "Frames": [frame, frame]})
    >>> m = parse_deepmimic(text, name="still")
    >>> m.n_frames, m.loop, m.fps, m.dof("RightKnee.z").tolist(), m.root_positions[0].tolist()
    (2, True, 2.0, [0.3, 0.3], [0.0, 0.9, 0.0])
    >>> parse_deepmimic(json.dumps({"Frames": [frame[:40]]}), source="clip.txt")
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionFormatError: clip.txt: frame 0: expected a list of 44 numbers (duration, root position, ...
    """
    if euler != "auto" and euler not in EULER_ORDERS:
        raise MotionError(f"euler={euler!r}: allowed: auto, {', '.join(EULER_ORDERS)}")
    doc = load_json(text, source=source, what="a DeepMimic clip", hint=sniff(text, "json"))
    if not isinstance(doc, dict) or "Frames" not in doc:
        raise _err(source, 'expected a JSON object with a "Frames" list (a DeepMimic clip)')
    frames = doc["Frames"]
    loop = doc.get("Loop", "none")
    if not isinstance(loop, str):
        raise _err(source, f'"Loop" must be "wrap" or "none", found {_show(loop)}')
    if not isinstance(frames, list) or not frames:
        raise _err(source, '"Frames" must be a non-empty list of frames; found '
                   + ("an empty list (zero frames)" if frames == [] else type(frames).__name__))
    check_limit("frames of the motion", len(frames), MAX_FRAMES, "cut it into shorter takes (docs/limits.md)",
                source=source)
    for k, fr in enumerate(frames):
        if not isinstance(fr, list) or len(fr) != _FRAME_LEN:
            size = len(fr) if isinstance(fr, list) else type(fr).__name__
            raise _err(source, f"frame {k}: expected a list of {_FRAME_LEN} numbers "
                       "(duration, root position, 13 joint rotations), found " + str(size))
        for c, v in enumerate(fr):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not _finite(v):
                raise _err(source, f"frame {k}, value {c}: expected a finite number, found {_show(v)}")
    n = len(frames)
    # the time to the next frame; the last frame's is not used unless it is the only one
    for k in range(max(1, n - 1)):
        d = float(frames[k][0])
        if not d > 0:
            raise _err(source, f"frame {k}, value 0: the frame duration must be positive, found {d!r}")
        check_frame_time(d, source=f"{source}: frame {k}, value 0", what="the frame duration")
    duration = math.fsum(float(fr[0]) for fr in frames[:-1])
    check_motion_size(source, frames=n, duration=duration, dofs=len(humanoid3d_skeleton().dof_names),
                      values=n * _FRAME_LEN)
    data = np.array(frames, dtype=float)
    durations = data[:, 0]
    times = np.concatenate([[0.0], np.cumsum(durations[:-1])])
    fps = 1.0 / float(np.median(durations[:-1] if n > 1 else durations))

    tracks = {}
    orders = {}
    unit = []  # (joint, first column, frames, norms) of quaternions that are not unit
    col = 4
    for joint in _FRAME_ORDER:
        size = 1 if joint.endswith(("Knee", "Elbow")) else 4
        vals = data[:, col:col + size]
        if size == 1:
            tracks[f"{joint}.z"] = vals[:, 0]
        else:
            norms = np.linalg.norm(vals, axis=1)
            zero = norms < MIN_QUAT_NORM
            if np.any(zero):
                k = int(np.argmax(zero))
                raise _err(source, f"frame {k}, values {col}-{col + 3} ({joint}): expected a unit quaternion "
                           f"(w, x, y, z), found norm {norms[k]:.3g}, which is no rotation")
            off = np.abs(norms - 1.0) > QUAT_NORM_TOLERANCE
            if np.any(off):
                unit.append((joint, col, np.flatnonzero(off), norms))
            quat_xyzw = vals[:, [1, 2, 3, 0]] / norms[:, None]
            rot = Rotation.from_quat(quat_xyzw)
            order = choose_euler_order(rot) if euler == "auto" else euler
            orders[joint] = order
            angles = rot.as_euler(order)
            for a, axis in enumerate(order.lower()):
                tracks[f"{joint}.{axis}"] = angles[:, a]
        col += size
    if unit:
        frames = sorted({int(k) for _, _, ks, _ in unit for k in ks})
        lo = min(float(nm[ks].min()) for _, _, ks, nm in unit)
        hi = max(float(nm[ks].max()) for _, _, ks, nm in unit)
        joints = ", ".join(j for j, _, _, _ in unit)
        shown = ", ".join(map(str, frames[:5])) + (f" ... ({len(frames)} frames)" if len(frames) > 5 else "")
        k0 = int(unit[0][2][0])
        problem = (f"quaternions with norms {lo:.3g} to {hi:.3g} (not 1) for {joints} in frame"
                   f"{'s' if len(frames) > 1 else ''} {shown}")
        quirk(strict, f"{source}: frame {k0}, values {unit[0][1]}-{unit[0][1] + 3}", problem,
              "normalised them to unit length (as DeepMimic does)")
    skeleton = humanoid3d_skeleton(orders)
    angles = unwrap_columns(np.stack([tracks[d] for d in skeleton.dof_names], axis=1))
    try:
        return Motion(name or Path(source).stem, skeleton, skeleton.dof_names, angles, times, fps,
                      data[:, 1:4], loop=(loop == "wrap"), length_unit_m=1.0)
    except MotionError as exc:
        raise _err(source, str(exc)) from None


def read_deepmimic(path: StrPath, *, name: str | None = None, strict: bool = False, euler: str = "auto") -> Motion:
    """Read a DeepMimic clip into a :class:`~snnctl.motion.model.Motion`.

    Parameters
    ----------
    path : str or Path
        A ``.txt`` or ``.json`` file holding the clip's JSON.
    name : str, optional
        Motion name (default: the file stem).
    strict : bool
        Refuse quaternions whose norm differs from 1 by more than
        :data:`QUAT_NORM_TOLERANCE` instead of normalising them with a
        :class:`~snnctl.errors.MotionWarning` (DeepMimic itself normalises).
        A norm below :data:`MIN_QUAT_NORM` is always refused.
    euler : str
        ``"auto"`` (default): each quaternion joint's Euler order is chosen for this clip by
        :func:`choose_euler_order`; or one of :data:`EULER_ORDERS` for every joint.

    Returns
    -------
    Motion
        On :func:`humanoid3d_skeleton`, with ``Root`` translation in metres,
        ``ZYX`` Euler DOFs for the quaternion joints and one ``.z`` DOF per knee
        and elbow; ``loop`` is True for ``"Loop": "wrap"``.

    Raises
    ------
    MotionFormatError
        Naming the file, the frame and the value that is wrong.

    Examples
    --------
    >>> from snnctl.motion.datasets import bundled_path
    >>> m = read_deepmimic(bundled_path("walk"), name="walk")
    >>> m.n_frames, m.n_dofs, m.loop, m.length_unit_m
    (39, 31, True, 1.0)
    """
    return parse_deepmimic(read_text(path, "DeepMimic JSON", limit=MAX_JSON_BYTES), source=str(path), name=name,
                           strict=strict, euler=euler)
