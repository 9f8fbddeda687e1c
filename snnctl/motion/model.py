"""The motion model: a skeleton and one angle track per degree of freedom.

A :class:`Skeleton` is a tuple of :class:`Joint` in depth-first BVH order. Each
joint names its parent, its rest offset from the parent and its BVH channels
(``Xposition``... for the root's translation, ``Zrotation``... for angles).
Joints with ``end_site=True`` are BVH ``End Site`` markers: no channels, no
children, they only carry the length of the last bone.

A :class:`Motion` holds, for every rotation channel of the skeleton, one angle
track in **radians**. A DOF is named ``Joint.axis`` after its channel
(``RightKnee.z``, ``LeftArm.x``). The order of a joint's rotation channels is
its Euler order (``rotation_orders["LeftArm"] == "ZYX"`` means intrinsic
Z, then Y, then X, i.e. ``scipy.spatial.transform.Rotation.from_euler("ZYX",
...)``, the BVH convention). Tracks are unwrapped with :func:`numpy.unwrap`
by the readers so no track jumps by 2π.

Examples
--------
>>> import numpy as np
>>> from snnctl.motion.model import Joint, Skeleton, Motion
>>> sk = Skeleton((Joint("Hip", None, (0.0, 0.0, 0.0), ("Zrotation",)),
...                Joint("Knee", "Hip", (0.0, -1.0, 0.0), ("Zrotation",))))
>>> m = Motion("demo", sk, ("Hip.z", "Knee.z"), np.zeros((3, 2)), np.array([0.0, 0.1, 0.2]), 10.0)
>>> m.n_frames, m.duration, m.skeleton.children("Hip")
(3, 0.2, ('Knee',))
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from snnctl.errors import MotionError, UnknownDOFError

__all__ = ["Joint", "Skeleton", "Motion", "ROTATION_CHANNELS", "POSITION_CHANNELS", "unwrap_columns"]

ROTATION_CHANNELS = ("Xrotation", "Yrotation", "Zrotation")
POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
_ALL_CHANNELS = frozenset(ROTATION_CHANNELS + POSITION_CHANNELS)


@dataclass(frozen=True)
class Joint:
    """One joint of a skeleton.

    Parameters
    ----------
    name : str
        Unique joint name (no whitespace).
    parent : str or None
        Name of the parent joint; ``None`` for a root.
    offset : tuple of 3 float
        Rest position relative to the parent, in the file's length unit.
    channels : tuple of str
        BVH channel names in file order. Position channels on a joint other
        than the root (Blender, MotionBuilder and Rokoko write them) are kept
        in :attr:`Motion.joint_positions`; they are not DOFs.
    end_site : bool
        True for a BVH ``End Site`` (no channels, no children).

    Examples
    --------
    >>> j = Joint("LeftArm", "Spine", (1, 0, 0), ("Zrotation", "Yrotation", "Xrotation"))
    >>> j.offset, j.rotation_order, j.dof_names
    ((1.0, 0.0, 0.0), 'ZYX', ('LeftArm.z', 'LeftArm.y', 'LeftArm.x'))
    >>> Joint("Left Arm", None, (0, 0, 0))
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionError: joint name 'Left Arm': must be a non-empty string without spaces or control characters
    """

    name: str
    parent: str | None
    offset: tuple[float, float, float]
    channels: tuple[str, ...] = ()
    end_site: bool = False
    if TYPE_CHECKING:  # set by __post_init__
        _rot: tuple[str, ...] = field(init=False)
        _dofs: tuple[str, ...] = field(init=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise MotionError(f"joint name {self.name!r}: must be a non-empty string")
        if self.name.split() != [self.name] or not self.name.isprintable():
            raise MotionError(f"joint name {self.name[:60]!r}: must be a non-empty string without spaces or "
                              "control characters")
        offset = tuple(float(v) for v in self.offset)
        if len(offset) != 3 or not all(math.isfinite(v) for v in offset):
            raise MotionError(f"joint {self.name!r}: offset must be 3 finite numbers, got {self.offset!r}")
        object.__setattr__(self, "offset", offset)
        channels = tuple(self.channels)
        for ch in channels:
            if ch not in _ALL_CHANNELS:
                raise MotionError(f"joint {self.name!r}: unknown channel {ch!r}; allowed: "
                                  f"{', '.join(POSITION_CHANNELS + ROTATION_CHANNELS)}")
        if len(set(channels)) != len(channels):
            raise MotionError(f"joint {self.name!r}: repeated channel in {channels!r}")
        if self.end_site and channels:
            raise MotionError(f"end site {self.name!r} cannot have channels")
        object.__setattr__(self, "channels", channels)
        rot = tuple(c for c in channels if c in ROTATION_CHANNELS)
        object.__setattr__(self, "_rot", rot)
        object.__setattr__(self, "_dofs", tuple(f"{self.name}.{c[0].lower()}" for c in rot))

    @property
    def rotation_channels(self) -> tuple[str, ...]:
        """The rotation channels, in file (= Euler) order.

        Examples
        --------
        >>> Joint("Hip", None, (0, 0, 0), ("Xposition", "Zrotation", "Xrotation")).rotation_channels
        ('Zrotation', 'Xrotation')
        """
        return self._rot

    @property
    def rotation_order(self) -> str:
        """Euler order as upper-case axes, e.g. ``"ZYX"`` (empty if none).

        Examples
        --------
        >>> Joint("Hip", None, (0, 0, 0), ("Xposition", "Zrotation", "Xrotation")).rotation_order
        'ZX'
        """
        return "".join(c[0] for c in self._rot)

    @property
    def dof_names(self) -> tuple[str, ...]:
        """DOF names ``Joint.axis`` of this joint, in channel order.

        Examples
        --------
        >>> Joint("Hip", None, (0, 0, 0), ("Xposition", "Zrotation", "Xrotation")).dof_names
        ('Hip.z', 'Hip.x')
        """
        return self._dofs


@dataclass(frozen=True)
class Skeleton:
    """A joint hierarchy in depth-first BVH order.

    Parameters
    ----------
    joints : tuple of Joint
        Every parent comes before its children; names are unique.

    Examples
    --------
    >>> hip = Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"))
    >>> sk = Skeleton((hip,
    ...                Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
    ...                Joint("Foot", "Knee", (0, -1, 0), end_site=True)))
    >>> sk.dof_names, sk.children("Hip")
    (('Hip.z', 'Hip.x', 'Knee.z'), ('Knee',))
    >>> Skeleton((Joint("Knee", "Hip", (0, -1, 0)),))
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionError: joint 'Knee': parent 'Hip' must come before it (depth-first order)
    """

    joints: tuple[Joint, ...]
    if TYPE_CHECKING:  # set by __post_init__
        _dof_names: tuple[str, ...] = field(init=False)
        _index: dict[str, int] = field(init=False)
        _children: dict[str, tuple[str, ...]] = field(init=False)

    def __post_init__(self) -> None:
        joints = tuple(self.joints)
        if not joints:
            raise MotionError("a skeleton needs at least one joint")
        seen: dict[str, Joint] = {}
        children: dict[str, list[str]] = {}
        for j in joints:  # one pass, dictionary look-ups only: linear in the number of joints
            if j.name in seen:
                raise MotionError(f"joint name {j.name!r} appears twice in the skeleton")
            if j.parent is not None:
                if j.parent not in seen:
                    raise MotionError(f"joint {j.name!r}: parent {j.parent!r} must come before it "
                                      "(depth-first order)")
                if seen[j.parent].end_site:
                    raise MotionError(f"joint {j.name!r}: parent {j.parent!r} is an end site")
                children.setdefault(j.parent, []).append(j.name)
            seen[j.name] = j
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "_index", {j.name: i for i, j in enumerate(joints)})
        object.__setattr__(self, "_children", {k: tuple(v) for k, v in children.items()})
        object.__setattr__(self, "_dof_names", tuple(d for j in joints for d in j.dof_names))

    @property
    def names(self) -> tuple[str, ...]:
        """Joint names in skeleton order (end sites included).

        Examples
        --------
        >>> hip = Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"))
        >>> sk = Skeleton((hip,
        ...                Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
        ...                Joint("Foot", "Knee", (0, -1, 0), end_site=True)))
        >>> sk.names
        ('Hip', 'Knee', 'Foot')
        """
        return tuple(j.name for j in self.joints)

    @property
    def roots(self) -> tuple[str, ...]:
        """Names of the joints without a parent.

        Examples
        --------
        >>> hip = Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"))
        >>> sk = Skeleton((hip,
        ...                Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
        ...                Joint("Foot", "Knee", (0, -1, 0), end_site=True)))
        >>> sk.roots
        ('Hip',)
        """
        return tuple(j.name for j in self.joints if j.parent is None)

    @property
    def dof_names(self) -> tuple[str, ...]:
        """All rotation DOFs ``Joint.axis`` in skeleton and channel order.

        Examples
        --------
        >>> hip = Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"))
        >>> sk = Skeleton((hip,
        ...                Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
        ...                Joint("Foot", "Knee", (0, -1, 0), end_site=True)))
        >>> sk.dof_names
        ('Hip.z', 'Hip.x', 'Knee.z')
        """
        return self._dof_names

    def joint(self, name: str) -> Joint:
        """Return the joint called ``name``; raise :class:`MotionError` listing close names.

        Examples
        --------
        >>> hip = Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"))
        >>> sk = Skeleton((hip,
        ...                Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
        ...                Joint("Foot", "Knee", (0, -1, 0), end_site=True)))
        >>> sk.joint("Knee").offset
        (0.0, -1.0, 0.0)
        >>> sk.joint("Kne")
        Traceback (most recent call last):
        ...
        snnctl.errors.MotionError: no joint 'Kne' in the skeleton; did you mean Knee?
        """
        try:
            return self.joints[self._index[name]]
        except KeyError:
            close = difflib.get_close_matches(str(name), self.names, n=5)
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            raise MotionError(f"no joint {name!r} in the skeleton{hint}") from None

    def children(self, name: str) -> tuple[str, ...]:
        """Names of the direct children of ``name`` (end sites included).

        Examples
        --------
        >>> hip = Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"))
        >>> sk = Skeleton((hip,
        ...                Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
        ...                Joint("Foot", "Knee", (0, -1, 0), end_site=True)))
        >>> sk.children("Hip"), sk.children("Foot")
        (('Knee',), ())
        """
        self.joint(name)
        return self._children.get(name, ())

    @property
    def position_joints(self) -> tuple[str, ...]:
        """Names of the non-root joints that have position channels (kept, carried to output, never fitted).

        Examples
        --------
        >>> sk = Skeleton((Joint("Hip", None, (0, 0, 0), ("Xposition", "Zrotation")),
        ...                Joint("Knee", "Hip", (0, -1, 0), ("Xposition", "Zrotation"))))
        >>> sk.position_joints
        ('Knee',)
        """
        return tuple(j.name for j in self.joints
                     if j.parent is not None and any(c in POSITION_CHANNELS for c in j.channels))

    def rest_pose(self) -> np.ndarray:
        """World positions of every joint at rest (all rotations zero), shape ``(n_joints, 3)``.

        Examples
        --------
        >>> hip = Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"))
        >>> sk = Skeleton((hip,
        ...                Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
        ...                Joint("Foot", "Knee", (0, -1, 0), end_site=True)))
        >>> sk.rest_pose().tolist()
        [[0.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, -2.0, 0.0]]
        """
        pos = np.zeros((len(self.joints), 3))
        for i, j in enumerate(self.joints):
            parent = pos[self._index[j.parent]] if j.parent is not None else 0.0
            pos[i] = parent + np.asarray(j.offset)
        return pos

    def select(self, dofs: Iterable[str]) -> Skeleton:
        """A skeleton keeping every joint but only the rotation channels named in ``dofs``.

        Examples
        --------
        >>> hip = Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"))
        >>> sk = Skeleton((hip,
        ...                Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
        ...                Joint("Foot", "Knee", (0, -1, 0), end_site=True)))
        >>> small = sk.select(["Knee.z"])
        >>> small.dof_names, small.joint("Hip").channels
        (('Knee.z',), ('Xposition', 'Yposition', 'Zposition'))
        """
        keep = set(dofs)
        out = []
        for j in self.joints:
            chans = tuple(c for c in j.channels
                          if c in POSITION_CHANNELS or f"{j.name}.{c[0].lower()}" in keep)
            out.append(replace(j, channels=chans))
        return Skeleton(tuple(out))


def unwrap_columns(angles: np.ndarray) -> np.ndarray:
    """:func:`numpy.unwrap` each column of ``angles`` (frames x DOFs, radians) along the frames, in place.

    A few columns at a time, so that unwrap's temporaries stay a few MB for a motion of millions of values; the
    result is the same as one call on the whole array.

    Examples
    --------
    >>> a = np.array([[3.0, 0.0], [-3.0, 1.0]])
    >>> unwrap_columns(a).round(4).tolist()
    [[3.0, 0.0], [3.2832, 1.0]]
    """
    if angles.shape[0] > 1 and angles.size:
        step = max(1, (4 << 20) // angles.shape[0])
        for i in range(0, angles.shape[1], step):
            angles[:, i:i + step] = np.unwrap(angles[:, i:i + step], axis=0)
    return angles


def _as_array(name, value, shape, what):
    arr = np.array(value, dtype=float)
    if arr.shape != shape:
        raise MotionError(f"{what}: {name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise MotionError(f"{what}: {name} has a non-finite value at index {tuple(int(i) for i in bad)}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Motion:
    """A clip: a skeleton plus one angle track (radians) per rotation DOF.

    Parameters
    ----------
    name : str
        Clip name.
    skeleton : Skeleton
        The joint hierarchy.
    dof_names : tuple of str
        Must equal ``skeleton.dof_names`` (one per rotation channel).
    angles : ndarray, shape (n_frames, n_dofs)
        Joint angles in radians.
    times : ndarray, shape (n_frames,)
        Frame times in seconds, strictly increasing.
    fps : float
        Nominal frame rate (frames per second).
    root_positions : ndarray, shape (n_frames, 3), optional
        Root translation (x, y, z) per frame; zeros if omitted.
    rotation_orders : dict, optional
        Joint name → Euler order (``"ZYX"``); derived from the channels if omitted.
    loop : bool
        True if the clip is meant to wrap around.
    joint_positions : dict, optional
        Joint name → ``(n_frames, 3)`` translation (x, y, z) for every non-root
        joint with position channels (:attr:`Skeleton.position_joints`); zeros
        where a joint lacks an axis. Kept and written back, never fitted.
    length_unit_m : float, optional
        Metres per length unit of offsets and positions when the format fixes it
        (1.0 for DeepMimic and glTF); ``None`` when unknown (BVH, CSV).

    Examples
    --------
    >>> hip = Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"))
    >>> sk = Skeleton((hip,
    ...                Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
    ...                Joint("Foot", "Knee", (0, -1, 0), end_site=True)))
    >>> angles = [[0, 0, 0], [0.1, 0, 0.5], [0.2, 0, 1]]
    >>> m = Motion("demo", sk, ("Hip.z", "Hip.x", "Knee.z"), angles, [0, 0.1, 0.2], fps=10)
    >>> m.n_frames, m.n_dofs, m.rotation_orders
    (3, 3, {'Hip': 'ZX', 'Knee': 'Z'})
    >>> m.dof("Knee.z").tolist()
    [0.0, 0.5, 1.0]
    """

    name: str
    skeleton: Skeleton
    dof_names: tuple[str, ...]
    angles: np.ndarray
    times: np.ndarray
    fps: float
    root_positions: np.ndarray | None = None
    rotation_orders: dict | None = None
    loop: bool = False
    joint_positions: dict | None = None
    length_unit_m: float | None = None
    _index: dict = field(init=False, repr=False)

    def __post_init__(self) -> None:
        what = f"motion {self.name!r}"
        dofs = tuple(self.dof_names)
        if dofs != self.skeleton.dof_names:
            raise MotionError(f"{what}: dof_names must match the skeleton's rotation channels "
                              f"{self.skeleton.dof_names!r}, got {dofs!r}")
        object.__setattr__(self, "dof_names", dofs)
        times = np.array(self.times, dtype=float)
        if times.ndim != 1 or times.size == 0:
            raise MotionError(f"{what}: times must be a non-empty 1-D array, got shape {times.shape}")
        n = times.size
        times = _as_array("times", times, (n,), what)
        if n > 1 and not np.all(np.diff(times) > 0):
            k = int(np.argmax(~(np.diff(times) > 0)))
            raise MotionError(f"{what}: times must be strictly increasing; frame {k + 1} "
                              f"({times[k + 1]!r} s) is not after frame {k} ({times[k]!r} s)")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "angles", _as_array("angles", self.angles, (n, len(dofs)), what))
        roots = np.zeros((n, 3)) if self.root_positions is None else self.root_positions
        object.__setattr__(self, "root_positions", _as_array("root_positions", roots, (n, 3), what))
        fps = float(self.fps)
        if not (np.isfinite(fps) and fps > 0):
            raise MotionError(f"{what}: fps must be a positive number, got {self.fps!r}")
        object.__setattr__(self, "fps", fps)
        derived = {j.name: j.rotation_order for j in self.skeleton.joints if j.rotation_order}
        if self.rotation_orders is not None and dict(self.rotation_orders) != derived:
            raise MotionError(f"{what}: rotation_orders {dict(self.rotation_orders)!r} do not match the "
                              f"skeleton's channel orders {derived!r}")
        object.__setattr__(self, "rotation_orders", derived)
        object.__setattr__(self, "loop", bool(self.loop))
        if self.length_unit_m is not None:
            unit = float(self.length_unit_m)
            if not (math.isfinite(unit) and unit > 0):
                raise MotionError(f"{what}: length_unit_m must be a positive number of metres, got "
                                  f"{self.length_unit_m!r}")
            object.__setattr__(self, "length_unit_m", unit)
        wanted = self.skeleton.position_joints
        given = dict(self.joint_positions or {})
        if set(given) != set(wanted):
            raise MotionError(f"{what}: joint_positions must have exactly the non-root joints with position "
                              f"channels {list(wanted)!r}, got {sorted(given)!r}")
        object.__setattr__(self, "joint_positions",
                           {k: _as_array(f"joint_positions[{k!r}]", given[k], (n, 3), what) for k in wanted})
        object.__setattr__(self, "_index", {d: i for i, d in enumerate(dofs)})

    @property
    def n_frames(self) -> int:
        """Number of frames.

        Examples
        --------
        >>> hip = Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"))
        >>> sk = Skeleton((hip,
        ...                Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
        ...                Joint("Foot", "Knee", (0, -1, 0), end_site=True)))
        >>> angles = [[0, 0, 0], [0.1, 0, 0.5], [0.2, 0, 1]]
        >>> m = Motion("demo", sk, ("Hip.z", "Hip.x", "Knee.z"), angles, [0, 0.1, 0.2], fps=10)
        >>> m.n_frames
        3
        """
        return int(self.times.size)

    @property
    def n_dofs(self) -> int:
        """Number of rotation DOFs.

        Examples
        --------
        >>> hip = Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"))
        >>> sk = Skeleton((hip,
        ...                Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
        ...                Joint("Foot", "Knee", (0, -1, 0), end_site=True)))
        >>> angles = [[0, 0, 0], [0.1, 0, 0.5], [0.2, 0, 1]]
        >>> m = Motion("demo", sk, ("Hip.z", "Hip.x", "Knee.z"), angles, [0, 0.1, 0.2], fps=10)
        >>> m.n_dofs
        3
        """
        return len(self.dof_names)

    @property
    def duration(self) -> float:
        """Time from the first to the last frame, in seconds.

        Examples
        --------
        >>> hip = Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"))
        >>> sk = Skeleton((hip,
        ...                Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
        ...                Joint("Foot", "Knee", (0, -1, 0), end_site=True)))
        >>> angles = [[0, 0, 0], [0.1, 0, 0.5], [0.2, 0, 1]]
        >>> m = Motion("demo", sk, ("Hip.z", "Hip.x", "Knee.z"), angles, [0, 0.1, 0.2], fps=10)
        >>> m.duration
        0.2
        """
        return float(self.times[-1] - self.times[0])

    def dof_index(self, name: str) -> int:
        """Column of DOF ``name`` in :attr:`angles`; raise :class:`UnknownDOFError` with close matches.

        Examples
        --------
        >>> hip = Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"))
        >>> sk = Skeleton((hip,
        ...                Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
        ...                Joint("Foot", "Knee", (0, -1, 0), end_site=True)))
        >>> angles = [[0, 0, 0], [0.1, 0, 0.5], [0.2, 0, 1]]
        >>> m = Motion("demo", sk, ("Hip.z", "Hip.x", "Knee.z"), angles, [0, 0.1, 0.2], fps=10)
        >>> m.dof_index("Knee.z")
        2
        >>> m.dof_index("Knee.y")
        Traceback (most recent call last):
        ...
        snnctl.errors.UnknownDOFError: motion 'demo' has no DOF 'Knee.y'; close matches: Knee.z (3 DOFs, named ...
        """
        try:
            return self._index[name]
        except (KeyError, TypeError):
            close = difflib.get_close_matches(str(name), self.dof_names, n=5, cutoff=0.5)
            hint = f"; close matches: {', '.join(close)}" if close else ""
            raise UnknownDOFError(f"motion {self.name!r} has no DOF {name!r}{hint} "
                                  f"({self.n_dofs} DOFs, named Joint.axis)") from None

    def dof(self, name: str) -> np.ndarray:
        """The angle track of DOF ``name`` (radians, read-only 1-D array).

        Examples
        --------
        >>> hip = Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"))
        >>> sk = Skeleton((hip,
        ...                Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
        ...                Joint("Foot", "Knee", (0, -1, 0), end_site=True)))
        >>> angles = [[0, 0, 0], [0.1, 0, 0.5], [0.2, 0, 1]]
        >>> m = Motion("demo", sk, ("Hip.z", "Hip.x", "Knee.z"), angles, [0, 0.1, 0.2], fps=10)
        >>> m.dof("Hip.z").tolist()
        [0.0, 0.1, 0.2]
        """
        return self.angles[:, self.dof_index(name)]

    def dof_range(self, name: str) -> tuple[float, float]:
        """``(min, max)`` of DOF ``name`` in radians.

        Examples
        --------
        >>> hip = Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"))
        >>> sk = Skeleton((hip,
        ...                Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
        ...                Joint("Foot", "Knee", (0, -1, 0), end_site=True)))
        >>> angles = [[0, 0, 0], [0.1, 0, 0.5], [0.2, 0, 1]]
        >>> m = Motion("demo", sk, ("Hip.z", "Hip.x", "Knee.z"), angles, [0, 0.1, 0.2], fps=10)
        >>> m.dof_range("Knee.z")
        (0.0, 1.0)
        """
        track = self.dof(name)
        return float(track.min()), float(track.max())

    def with_angles(self, angles: np.ndarray) -> Motion:
        """A new motion with the same skeleton, times and root path and new ``angles``.

        Examples
        --------
        >>> hip = Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"))
        >>> sk = Skeleton((hip,
        ...                Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
        ...                Joint("Foot", "Knee", (0, -1, 0), end_site=True)))
        >>> angles = [[0, 0, 0], [0.1, 0, 0.5], [0.2, 0, 1]]
        >>> m = Motion("demo", sk, ("Hip.z", "Hip.x", "Knee.z"), angles, [0, 0.1, 0.2], fps=10)
        >>> m2 = m.with_angles(m.angles * 2)
        >>> m2.dof("Knee.z").tolist(), np.array_equal(m2.times, m.times)
        ([0.0, 1.0, 2.0], True)
        """
        return replace(self, angles=angles)

    def take_frames(self, index: Any) -> Motion:
        """A new motion with only the frames ``index`` (a slice or indices), every per-frame array cut alike.

        Times keep their values (a clip cut at the start begins later); use :func:`numpy.s_` for slices.

        Examples
        --------
        >>> import numpy as np
        >>> from snnctl.motion import load_bundled
        >>> load_bundled("walk").take_frames(np.s_[1:]).n_frames
        38
        """
        times = self.times[index]
        assert self.root_positions is not None and self.joint_positions is not None  # set by __post_init__
        return replace(self, angles=self.angles[index], times=times, root_positions=self.root_positions[index],
                       joint_positions={k: v[index] for k, v in self.joint_positions.items()},
                       rotation_orders=None)

    def select(self, dofs: Iterable[str]) -> Motion:
        """A new motion with only the DOFs in ``dofs`` (skeleton channels reduced to match).

        Examples
        --------
        >>> hip = Joint("Hip", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"))
        >>> sk = Skeleton((hip,
        ...                Joint("Knee", "Hip", (0, -1, 0), ("Zrotation",)),
        ...                Joint("Foot", "Knee", (0, -1, 0), end_site=True)))
        >>> angles = [[0, 0, 0], [0.1, 0, 0.5], [0.2, 0, 1]]
        >>> m = Motion("demo", sk, ("Hip.z", "Hip.x", "Knee.z"), angles, [0, 0.1, 0.2], fps=10)
        >>> knee = m.select(["Knee.z"])
        >>> knee.dof_names, knee.angles.tolist()
        (('Knee.z',), [[0.0], [0.5], [1.0]])
        """
        cols = [self.dof_index(d) for d in dofs]
        sk = self.skeleton.select(dofs)
        order = {d: c for d, c in zip(dofs, cols)}
        return replace(self, skeleton=sk, dof_names=sk.dof_names,
                       angles=self.angles[:, [order[d] for d in sk.dof_names]], rotation_orders=None)
