"""The figure a glTF file carries: the studio's shaded humanoid as a rigidly skinned mesh.

The studio draws a figure from the motion's own skeleton (``snnctl/studio/static/js/character.js``: a sphere
for the topmost bone, the head; ellipsoids for the vertical bones of the trunk; capsules for the limbs; small
spheres at the joints; every size a fraction of the rest pose's height H). :func:`figure_mesh` builds the same
shapes, at the same sizes and places, as one triangle mesh in the rest pose, each vertex bound with weight 1
to the joint whose bone it belongs to. A glTF viewer (three.js, Blender) then shows the figure the studio
shows, moving with the skeleton, at the skeleton's own size in metres: its height is the joints' span plus the
head above the topmost joint and the feet's thickness below the lowest ones, as a body has.

Examples
--------
>>> import numpy as np
>>> from snnctl.motion import load_bundled
>>> from snnctl.motion.units import to_metres
>>> m = to_metres(load_bundled("walk"))
>>> mesh = figure_mesh(m.skeleton)
>>> mesh.positions.shape[1], bool(mesh.triangles.max() < len(mesh.positions))
(3, True)
>>> round(float(np.ptp(mesh.positions[:, 1])), 2)  # metres: the joints span 1.49, the head and feet add the rest
1.56
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

__all__ = ["FigureMesh", "figure_mesh"]

_UP = np.array([0.0, 1.0, 0.0])


class FigureMesh(NamedTuple):
    """A triangle mesh in the rest pose: ``positions`` and unit ``normals`` (n, 3), ``triangles`` (m, 3) vertex
    indices, ``joints`` (n,) the joint index each vertex moves with."""

    positions: np.ndarray
    normals: np.ndarray
    triangles: np.ndarray
    joints: np.ndarray


def _sphere(rings: int, segments: int, half_height: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A unit UV sphere (``half_height`` 0) or a capsule of radius 1 whose hemispheres are ``half_height`` above
    and below its centre, along y: positions, normals, triangles."""
    lat = np.linspace(np.pi / 2, -np.pi / 2, rings + 1)
    if half_height > 0.0:  # the equator twice, once for each cap: the cylinder between them
        upper, lower = lat[lat >= 0], lat[lat <= 0]
        lat = np.concatenate([upper, lower])
        shift = np.concatenate([np.full(upper.size, half_height), np.full(lower.size, -half_height)])
    else:
        shift = np.zeros(lat.size)
    lon = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    cl, sl = np.cos(lat)[:, None], np.sin(lat)[:, None]
    normals = np.stack([cl * np.cos(lon), np.broadcast_to(sl, (lat.size, segments)), cl * np.sin(lon)], axis=-1)
    positions = normals.copy()
    positions[..., 1] += shift[:, None]
    tris = []
    for r in range(lat.size - 1):
        for s in range(segments):
            a, b = r * segments + s, r * segments + (s + 1) % segments
            c, d = a + segments, b + segments
            tris += [(a, b, d), (a, d, c)]
    return positions.reshape(-1, 3), normals.reshape(-1, 3), np.array(tris)


def _rotation_from_up(direction: np.ndarray) -> np.ndarray:
    """The rotation matrix that takes +y to the unit vector ``direction`` (as three.js's setFromUnitVectors)."""
    v = np.cross(_UP, direction)
    c = float(np.dot(_UP, direction))
    if c < -1.0 + 1e-9:
        return np.diag([1.0, -1.0, -1.0])
    k = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + k + k @ k / (1.0 + c)


def figure_mesh(skeleton: Any, *, rings: int = 8, segments: int = 12) -> FigureMesh:
    """The studio's figure of ``skeleton`` in its rest pose, in the skeleton's units (see the module docstring)."""
    rest = np.asarray(skeleton.rest_pose(), dtype=float)
    joints = skeleton.joints
    index = {j.name: i for i, j in enumerate(joints)}
    lo, hi = rest.min(axis=0), rest.max(axis=0)
    H = max(float(hi[1] - lo[1]), 1e-6)
    lateral = 0 if hi[0] - lo[0] >= hi[2] - lo[2] else 2
    mid = rest[0]
    parts: list[tuple[np.ndarray, np.ndarray, np.ndarray, int]] = []

    def add(pos, nrm, tri, centre, matrix, joint):
        normal_matrix = np.linalg.inv(matrix).T
        n = nrm @ normal_matrix.T
        parts.append((pos @ matrix.T + centre, n / np.linalg.norm(n, axis=1, keepdims=True), tri, joint))

    sphere = _sphere(rings, segments)
    for i, j in enumerate(joints):
        if not j.end_site:  # the ball at the joint
            add(*sphere, rest[i], np.eye(3) * 0.028 * H, i)
    top = max((i for i, j in enumerate(joints) if j.parent is not None), key=lambda i: rest[i, 1], default=None)
    for i, j in enumerate(joints):
        if j.parent is None:
            continue
        p = index[j.parent]
        off = rest[i] - rest[p]
        L = float(np.linalg.norm(off))
        if L < 0.02 * H:  # zero-length helper joints (CMU's LHipJoint, ...)
            continue
        a, b, direction = rest[p], rest[i], off / L
        vertical = abs(direction[1]) > 0.8
        central = (np.hypot(a[0] - mid[0], a[2] - mid[2]) < 0.06 * H
                   and np.hypot(b[0] - mid[0], b[2] - mid[2]) < 0.08 * H)
        low_y, high_y = lo[1] + 0.45 * H, lo[1] + 0.9 * H
        rot = _rotation_from_up(direction)
        if i == top:  # the head
            add(*sphere, a + 0.6 * off, np.eye(3) * 0.075 * H, p)
        elif vertical and central and L > 0.06 * H and min(a[1], b[1]) >= low_y - 0.02 * H \
                and max(a[1], b[1]) <= high_y:  # the trunk: an ellipsoid
            wide = (0.105 if max(a[1], b[1]) > lo[1] + 0.72 * H else 0.085) * H
            deep = 0.06 * H
            scale = np.diag([wide, 0.5 * L + 0.025 * H, deep] if lateral == 0 else [deep, 0.5 * L + 0.025 * H, wide])
            add(*sphere, a + 0.5 * off, rot @ scale, p)
        else:  # a limb: a capsule
            legs = max(a[1], b[1]) < low_y
            r = (0.034 if legs else 0.024) * H * (0.8 if min(a[1], b[1]) < lo[1] + 0.08 * H else 1.0)
            half = max(L - 2 * r, 1e-3) / 2 / r  # in units of r: the capsule is scaled by r as a whole
            add(*_sphere(rings, segments, half), a + 0.5 * off, rot * r, p)
    positions, normals, triangles, owners = [], [], [], []
    n = 0
    for pos, nrm, tri, joint in parts:
        positions.append(pos)
        normals.append(nrm)
        triangles.append(tri + n)
        owners.append(np.full(len(pos), joint))
        n += len(pos)
    return FigureMesh(np.vstack(positions), np.vstack(normals), np.vstack(triangles), np.concatenate(owners))
