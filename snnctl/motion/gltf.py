"""Read and write glTF 2.0 (``.glb`` binary, ``.gltf`` JSON with embedded buffer): a skinned skeleton and one
animation (written through :mod:`pygltflib`).

**Units.** glTF is metres: the writer converts the skeleton's offsets and positions from the file's unit by
:func:`snnctl.motion.units.length_unit` (the format's unit where it has one, DeepMimic's metres; for BVH and CSV,
which do not say, the known unit that makes the skeleton nearest a human's height, CMU's ASF unit of 1/0.45 inch
for the CMU clips); ``length_unit=`` overrides it. So Blender and three.js show a figure of human size. The
reader gives metres (``length_unit_m`` 1.0).

**Writing.** Every joint (end sites included) is a node with its offset as translation; the skin lists them
all, with inverse bind matrices of the rest pose; the studio's figure (:mod:`snnctl.motion.figure`: head, trunk
and limbs as one mesh, each vertex bound to its bone's joint) carries the skin, so that viewers (three.js's
``GLTFLoader``, Blender) build a ``SkinnedMesh`` and show the body, at its size in metres. The
animation has one ``rotation`` channel (unit quaternions) per joint with rotation DOFs, and a ``translation``
channel for the root and for every joint with position channels, all sampled at the motion's frame times
(``LINEAR``). glTF stores float32, so a round trip keeps rotations to about 1e-5°. Each joint node's
``extras`` hold its BVH channels (``{"snnctl_channels": [...]}``), so that reading our own file back gives the
same DOFs; other writers' files get three DOFs per animated joint.

**Reading.** The first skin's joints are the skeleton (their node hierarchy, node names as joint names with
white space replaced by ``_``) and the first animation its motion. A leaf joint without a rotation channel is
an end site. Each joint's Euler order is chosen for the clip (:func:`~snnctl.motion.deepmimic.choose_euler_order`)
unless the node's extras name its channels. Channels with other key times than the longest one are
interpolated onto its times (spherical for rotations). Frame times must be strictly increasing.

**Checking.** The reader takes the file apart itself: pygltflib's loader trusts a GLB's length fields and keeps
whatever the JSON holds, so a lying header, an index out of range or a node cycle (which made a traversal run
forever) would reach the code after it. The GLB header and chunk lengths must match the file's bytes; the JSON
is parsed within :func:`snnctl.limits.load_json`'s limits; the node hierarchy must be a tree; every index must
be in range, every accessor a float of its channel's type with its bytes inside its bufferView and buffer, the
key-time and value counts must fit the interpolation; and the limits of :mod:`snnctl.limits` are checked from
the accessors' counts before any value is read. Each defect is a :class:`~snnctl.errors.MotionFormatError`
naming the file and the index.

Examples
--------
>>> import tempfile, os
>>> from snnctl.motion import load_bundled
>>> from snnctl.motion.kinematics import rotation_error_deg
>>> m = load_bundled("walk")
>>> path = os.path.join(tempfile.mkdtemp(), "walk.glb")
>>> write_gltf(m, path)
>>> back = read_gltf(path)
>>> back.dof_names == m.dof_names, max(rotation_error_deg(m, back).values()) < 1e-3
(True, True)
"""

from __future__ import annotations

import base64
import binascii
import math
import reprlib
import struct
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from snnctl._io import atomic_write_bytes
from snnctl._types import StrPath
from snnctl.errors import MotionError, MotionFormatError
from snnctl.limits import (
    MAX_DEPTH,
    MAX_FRAMES,
    MAX_JOINTS,
    MAX_MOTION_BYTES,
    MAX_VALUES,
    check_frame_time,
    check_limit,
    check_motion_size,
    load_json,
    read_bytes,
)
from snnctl.motion.deepmimic import choose_euler_order
from snnctl.motion.figure import figure_mesh
from snnctl.motion.kinematics import local_rotations
from snnctl.motion.model import POSITION_CHANNELS, ROTATION_CHANNELS, Joint, Motion, Skeleton, unwrap_columns
from snnctl.motion.units import to_metres

__all__ = ["read_gltf", "write_gltf", "gltf_bytes"]

_FLOAT, _USHORT, _UINT = 5126, 5123, 5125


def gltf_bytes(motion: Motion, *, binary: bool = True, length_unit: str | float | None = None) -> bytes:
    """The ``.glb`` (``binary=True``) or ``.gltf`` (JSON, buffer embedded as a data URI) bytes of ``motion``, in
    metres.

    Parameters
    ----------
    motion : Motion
        The clip; one root joint.
    binary : bool
        ``.glb`` bytes (True) or ``.gltf`` JSON (False).
    length_unit : str or float, optional
        The file unit of ``motion``'s lengths: a name of :data:`snnctl.motion.units.LENGTH_UNITS` or metres per
        unit; by default the format's unit or the one :func:`snnctl.motion.units.length_unit` chooses.

    Examples
    --------
    >>> from snnctl.motion import load_bundled
    >>> gltf_bytes(load_bundled("run"))[:4]
    b'glTF'
    """
    import pygltflib as g

    motion = to_metres(motion, length_unit)
    sk = motion.skeleton
    if len(sk.roots) != 1:
        raise MotionError(f"motion {motion.name!r}: glTF output needs one root joint, the skeleton has "
                          f"{len(sk.roots)}")
    float32 = float(np.finfo(np.float32).max)
    assert motion.root_positions is not None and motion.joint_positions is not None  # set by Motion.__post_init__
    for what, values in [("joint offsets (the rest pose)", sk.rest_pose()), ("root positions", motion.root_positions),
                         *((f"positions of {k!r}", v) for k, v in motion.joint_positions.items())]:
        if values.size and not float(np.abs(values).max()) < float32:
            raise MotionError(f"motion {motion.name!r}: its {what} reach {float(np.abs(values).max()):.3g}, more "
                              f"than glTF's float32 holds ({float32:.3g})")
    index = {j.name: i for i, j in enumerate(sk.joints)}
    blob = bytearray()
    views, accessors = [], []

    def add(array, ctype, type_, *, minmax=False, target=None):
        array = np.ascontiguousarray(array)
        while len(blob) % 4:
            blob.append(0)
        offset = len(blob)
        blob.extend(array.tobytes())
        views.append(g.BufferView(buffer=0, byteOffset=offset, byteLength=array.nbytes, target=target))
        acc = g.Accessor(bufferView=len(views) - 1, componentType=ctype, count=int(array.shape[0]), type=type_)
        if minmax:
            flat = array.reshape(array.shape[0], -1)
            acc.min = [float(v) for v in flat.min(axis=0)]
            acc.max = [float(v) for v in flat.max(axis=0)]
        accessors.append(acc)
        return len(accessors) - 1

    nodes = []
    for j in sk.joints:
        node = g.Node(name=j.name, translation=[float(v) for v in j.offset],
                      children=[index[c] for c in sk.children(j.name)])
        if not j.end_site:
            node.extras = {"snnctl_channels": list(j.channels)}
        nodes.append(node)
    # skin: inverse bind matrices of the rest pose (identity rotations, so pure translations)
    rest = sk.rest_pose()
    ibm = np.tile(np.eye(4, dtype=np.float32), (len(sk.joints), 1, 1))
    ibm[:, 3, :3] = -rest  # column-major storage: the translation is the last column
    ibm_acc = add(ibm.reshape(len(sk.joints), 16).astype(np.float32), _FLOAT, g.MAT4)
    # the studio's figure, each vertex bound to its bone's joint: it carries the skin, so that viewers build a
    # SkinnedMesh, and shows the body (snnctl.motion.figure)
    fig = figure_mesh(sk)
    pos_acc = add(fig.positions.astype(np.float32), _FLOAT, g.VEC3, minmax=True, target=g.ARRAY_BUFFER)
    normal_acc = add(fig.normals.astype(np.float32), _FLOAT, g.VEC3, target=g.ARRAY_BUFFER)
    joints_acc = add(np.column_stack([fig.joints, np.zeros((fig.joints.size, 3))]).astype(np.uint16), _USHORT,
                     g.VEC4, target=g.ARRAY_BUFFER)
    weights = np.zeros((fig.joints.size, 4), np.float32)
    weights[:, 0] = 1.0
    weights_acc = add(weights, _FLOAT, g.VEC4, target=g.ARRAY_BUFFER)
    index_acc = add(fig.triangles.reshape(-1).astype(np.uint32), _UINT, g.SCALAR, target=g.ELEMENT_ARRAY_BUFFER)
    material = g.Material(name="figure", doubleSided=True, pbrMetallicRoughness=g.PbrMetallicRoughness(
        baseColorFactor=[0.56, 0.72, 1.0, 1.0], metallicFactor=0.05, roughnessFactor=0.55))
    mesh = g.Mesh(name=f"{motion.name}_figure", primitives=[g.Primitive(
        attributes=g.Attributes(POSITION=pos_acc, NORMAL=normal_acc, JOINTS_0=joints_acc, WEIGHTS_0=weights_acc),
        indices=index_acc, material=0, mode=g.TRIANGLES)])
    nodes.append(g.Node(name=f"{motion.name}_skin", mesh=0, skin=0))
    skin = g.Skin(name=motion.name, joints=list(range(len(sk.joints))), skeleton=0, inverseBindMatrices=ibm_acc)

    times = (motion.times - motion.times[0]).astype(np.float32)
    time_acc = add(times, _FLOAT, g.SCALAR, minmax=True)
    samplers, channels = [], []
    rots = local_rotations(motion)
    for j in sk.joints:
        if j.end_site:
            continue
        if j.rotation_order:
            q = rots[j.name].as_quat().astype(np.float32)  # x, y, z, w as glTF
            samplers.append(g.AnimationSampler(input=time_acc, output=add(q, _FLOAT, g.VEC4)))
            channels.append(g.AnimationChannel(sampler=len(samplers) - 1,
                                               target=g.AnimationChannelTarget(node=index[j.name], path="rotation")))
        if any(c in POSITION_CHANNELS for c in j.channels):
            assert motion.root_positions is not None and motion.joint_positions is not None
            p = motion.root_positions if j.parent is None else motion.joint_positions[j.name]
            samplers.append(g.AnimationSampler(input=time_acc, output=add(p.astype(np.float32), _FLOAT, g.VEC3)))
            channels.append(g.AnimationChannel(sampler=len(samplers) - 1, target=g.AnimationChannelTarget(
                node=index[j.name], path="translation")))
    if np.any(motion.root_positions != 0) and not any(c in POSITION_CHANNELS for c in sk.joints[0].channels):
        samplers.append(g.AnimationSampler(input=time_acc, output=add(motion.root_positions.astype(np.float32),
                                                                      _FLOAT, g.VEC3)))
        channels.append(g.AnimationChannel(sampler=len(samplers) - 1,
                                           target=g.AnimationChannelTarget(node=0, path="translation")))
    doc = g.GLTF2(asset=g.Asset(generator="snnctl", version="2.0"), scene=0,
                  scenes=[g.Scene(nodes=[0, len(nodes) - 1])], nodes=nodes, meshes=[mesh], skins=[skin],
                  materials=[material],
                  animations=[g.Animation(name=motion.name, samplers=samplers, channels=channels)] if channels
                  else [], accessors=accessors, bufferViews=views, buffers=[g.Buffer(byteLength=len(blob))])
    doc.set_binary_blob(bytes(blob))
    if binary:
        return b"".join(doc.save_to_bytes())
    doc.convert_buffers(g.BufferFormat.DATAURI)
    return doc.gltf_to_json().encode("utf-8")


def write_gltf(motion: Motion, path: StrPath, *, length_unit: str | float | None = None) -> None:
    """Write ``motion`` as ``.glb`` or ``.gltf`` (by the extension), in metres, atomically.

    ``length_unit`` is the file unit of ``motion``'s lengths, as for :func:`gltf_bytes`.

    Examples
    --------
    >>> import tempfile, os
    >>> import numpy as np
    >>> from snnctl.motion import load_bundled
    >>> path = os.path.join(tempfile.mkdtemp(), "cmu.glb")
    >>> write_gltf(load_bundled("cmu_01_01"), path)  # CMU's ASF unit, converted to metres
    >>> round(float(np.ptp(read_gltf(path).skeleton.rest_pose()[:, 1])), 2)
    1.45
    """
    suffix = Path(path).suffix.lower()
    if suffix not in (".glb", ".gltf"):
        raise MotionFormatError(f"{path}: a glTF file must be named .glb or .gltf")
    atomic_write_bytes(path, gltf_bytes(motion, binary=suffix == ".glb", length_unit=length_unit))


def _err(source, msg):
    return MotionFormatError(f"{source}: {msg}")


def _vector(value: object, n: int, default: tuple[float, ...], source: str, what: str) -> tuple[float, ...]:
    """A node's ``translation`` (``n`` = 3), ``rotation`` (4) or ``matrix`` (16) as finite floats; ``default``
    where it is absent.

    >>> _vector([1, 2.5, 0], 3, (0.0, 0.0, 0.0), "a.gltf", "node 0's translation")
    (1.0, 2.5, 0.0)
    >>> _vector(None, 3, (0.0, 0.0, 0.0), "a.gltf", "node 0's translation")
    (0.0, 0.0, 0.0)
    >>> _vector([1, "x"], 3, (0.0, 0.0, 0.0), "a.gltf", "node 0's translation")
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionFormatError: a.gltf: node 0's translation: expected 3 finite numbers, got [1, 'x']
    """
    if value is None:
        return default
    if (not isinstance(value, (list, tuple)) or len(value) != n
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in value)):
        raise _err(source, f"{what}: expected {n} finite numbers, got {reprlib.repr(value)}")
    return tuple(float(x) for x in value)


def _index(value: object, size: int, source: str, what: str, of: str) -> int:
    """``value`` as an index into a list of ``size`` ``of`` (``"nodes"``); :class:`MotionFormatError` otherwise.

    >>> _index(7, 3, "a.glb", "skin 0, joint 2", "nodes")
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionFormatError: a.glb: skin 0, joint 2: node index 7 is out of range (the file has 3 nodes)
    """
    if isinstance(value, bool) or not isinstance(value, int):
        raise _err(source, f"{what}: expected an index into the {of}, found {reprlib.repr(value)}")
    if not 0 <= value < size:
        raise _err(source, f"{what}: {of[:-1]} index {value} is out of range (the file has {size} {of})")
    return value


def _whole(value: object, source: str, what: str, *, minimum: int = 0, default: int | None = None) -> int:
    """A whole number >= ``minimum`` (``default`` where absent)."""
    if value is None and default is not None:
        return default
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise _err(source, f"{what}: expected a whole number >= {minimum}, found {reprlib.repr(value)}")
    return value


def _objects(doc: dict, key: str, source: str) -> list:
    """``doc[key]``: a list of JSON objects (empty where absent)."""
    items = doc.get(key, [])
    if not isinstance(items, list) or not all(isinstance(x, dict) for x in items):
        raise _err(source, f'"{key}" must be a list of objects, found {reprlib.repr(items)}')
    return items


_GLB_MAGIC, _GLB_JSON, _GLB_BIN = b"glTF", 0x4E4F534A, 0x004E4942


def _container(path: StrPath, source: str) -> tuple[dict, memoryview | None]:
    """The JSON document of a ``.glb`` or ``.gltf`` file (told apart by the GLB magic) and the GLB's BIN chunk.

    Every length in a GLB header is checked against the bytes the file really has.
    """
    data = read_bytes(path, MAX_MOTION_BYTES, what="glTF file", hint="cut the motion into shorter takes")
    if data[:4] != _GLB_MAGIC:
        return _document(load_json(data, source=source, what="a glTF 2.0 file (JSON, or binary .glb)",
                                   hint=" (a .gltf must hold JSON; a .glb starts with 'glTF')"), source), None
    if len(data) < 20:
        raise _err(source, f"the GLB file has {len(data)} bytes; its header alone needs 20 (file truncated?)")
    version, length = struct.unpack_from("<II", data, 4)
    if version != 2:
        raise _err(source, f"GLB version {version}; glTF 2.0 files are version 2")
    if length != len(data):
        raise _err(source, f"the GLB header says the file has {length:,} bytes, but it has {len(data):,} (file "
                   "truncated, padded or not written by a glTF exporter)")
    view = memoryview(data)
    doc: dict | None = None
    blob = None
    pos, k = 12, 0
    while pos < length:
        if length - pos < 8:
            raise _err(source, f"GLB chunk {k}: its header at byte {pos:,} is cut off (file truncated?)")
        size, kind = struct.unpack_from("<II", data, pos)
        start = pos + 8
        if size > length - start:
            raise _err(source, f"GLB chunk {k} says it has {size:,} bytes, but only {length - start:,} follow (file "
                       "truncated, or a wrong chunk length)")
        if k == 0 and kind != _GLB_JSON:
            raise _err(source, f"GLB chunk 0 has type {kind:#010x}; the first chunk must be JSON ({_GLB_JSON:#010x})")
        if kind == _GLB_JSON:
            if doc is not None:
                raise _err(source, f"GLB chunk {k} is a second JSON chunk; a GLB file has one")
            raw = bytes(view[start:start + size]).rstrip(b" \x00")  # exporters pad with spaces (or zeros)
            doc = _document(load_json(raw, source=source, what="the JSON chunk of a GLB file"), source)
        elif kind == _GLB_BIN:
            if blob is not None:
                raise _err(source, f"GLB chunk {k} is a second BIN chunk; a GLB file has at most one")
            blob = view[start:start + size]
        pos, k = start + size, k + 1
    if doc is None:
        raise _err(source, "the GLB file has no JSON chunk")
    return doc, blob


def _document(doc: object, source: str) -> dict:
    if not isinstance(doc, dict):
        raise _err(source, f"expected a glTF JSON object, found {type(doc).__name__}")
    return doc


class _Buffers:
    """The bytes of each buffer (a GLB's BIN chunk or an embedded base64 data URI), decoded when first used."""

    def __init__(self, doc: dict, blob: memoryview | None, source: str) -> None:
        self.items = _objects(doc, "buffers", source)
        self.blob = blob
        self.source = source
        self._data: dict[int, bytes | memoryview] = {}

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, i: int) -> bytes | memoryview:
        if i in self._data:
            return self._data[i]
        buf, source = self.items[i], self.source
        declared = _whole(buf.get("byteLength"), source, f"buffer {i}'s byteLength", minimum=1)
        uri = buf.get("uri")
        data: bytes | memoryview
        if uri is None:
            if i != 0 or self.blob is None:
                raise _err(source, f"buffer {i} has no uri and is not the BIN chunk of a .glb file")
            data = self.blob
        elif not isinstance(uri, str):
            raise _err(source, f"buffer {i}'s uri must be text, found {reprlib.repr(uri)}")
        elif uri.startswith("data:"):
            head, comma, payload = uri.partition(",")
            if not comma or not head.endswith(";base64"):
                raise _err(source, f"buffer {i}: a data URI must be base64 ('data:...;base64,...')")
            try:
                data = base64.b64decode(payload, validate=True)
            except (binascii.Error, ValueError) as exc:
                raise _err(source, f"buffer {i}: its data URI is not valid base64 ({exc})") from None
        else:
            raise _err(source, f"buffer {i}: external buffer {uri[:60]!r} is not supported; use a .glb or an "
                       "embedded buffer")
        if len(data) < declared:
            raise _err(source, f"buffer {i} declares {declared:,} bytes but holds {len(data):,} (file truncated?)")
        self._data[i] = data
        return data


_TYPES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


def _accessor_count(accessors: list, k: int, type_: str, source: str, what: str) -> int:
    """The ``count`` of accessor ``k``, after checking its component type (float) and type (``type_``)."""
    acc = accessors[k]
    where = f"{what}: accessor {k}"
    if acc.get("componentType") != _FLOAT:
        raise _err(source, f"{where} has component type {reprlib.repr(acc.get('componentType'))}; expected float "
                   f"({_FLOAT})")
    if acc.get("type") != type_:
        raise _err(source, f"{where} has type {reprlib.repr(acc.get('type'))}; expected {type_}")
    if acc.get("sparse") is not None:
        raise _err(source, f"{where} is sparse; sparse accessors are not supported")
    return _whole(acc.get("count"), source, f"{where}'s count", minimum=1)


def _accessor(accessors: list, views: list, buffers: _Buffers, k: int, source: str, what: str) -> np.ndarray:
    """The values of accessor ``k`` (checked by :func:`_accessor_count`) as ``(count, width)`` float64, after
    every offset, stride and length has been checked against the bytes its buffer really has."""
    acc = accessors[k]
    where = f"{what}: accessor {k}"
    width, count = _TYPES[acc["type"]], acc["count"]
    if acc.get("bufferView") is None:
        raise _err(source, f"{where} has no bufferView (all zeros); expected key times or values")
    v = _index(acc.get("bufferView"), len(views), source, f"{where}'s bufferView", "bufferViews")
    view = views[v]
    b = _index(view.get("buffer"), len(buffers), source, f"bufferView {v}'s buffer", "buffers")
    view_offset = _whole(view.get("byteOffset"), source, f"bufferView {v}'s byteOffset", default=0)
    view_length = _whole(view.get("byteLength"), source, f"bufferView {v}'s byteLength", minimum=1)
    element = 4 * width
    stride = _whole(view.get("byteStride"), source, f"bufferView {v}'s byteStride", minimum=4, default=element)
    if stride < element or stride % 4 or stride > 252:
        raise _err(source, f"bufferView {v}'s byteStride {stride} must be a multiple of 4 from {element} "
                   "(the element's size) to 252")
    offset = _whole(acc.get("byteOffset"), source, f"{where}'s byteOffset", default=0)
    need = offset + stride * (count - 1) + element
    if need > view_length:
        raise _err(source, f"{where}: {count:,} elements of {element} bytes from byte {offset:,} need {need:,} bytes "
                   f"of bufferView {v}, which has {view_length:,}")
    data = buffers[b]
    if view_offset + view_length > len(data):
        raise _err(source, f"bufferView {v} (bytes {view_offset:,} to {view_offset + view_length:,}) runs past the "
                   f"end of buffer {b} ({len(data):,} bytes)")
    out = np.ndarray((count, width), dtype="<f4", buffer=data, offset=view_offset + offset, strides=(stride, 4))
    return np.array(out, dtype=float)


def _skin_tree(doc: dict, source: str) -> tuple[list[int], dict[int, int], dict[int, list[int]]]:
    """The first skin's joints in depth-first order, each joint's parent and children among them.

    The node hierarchy must be a forest: a node that is its own child, a node with two parents or a cycle is
    refused, as is a skin that names a missing node or one node twice.
    """
    nodes = _objects(doc, "nodes", source)
    skins = _objects(doc, "skins", source)
    if not skins:
        raise _err(source, "no skin (skeleton) in the file; expected a skinned glTF with an animation")
    joints = skins[0].get("joints")
    if not isinstance(joints, list) or not joints:
        raise _err(source, f"skin 0's joints must be a non-empty list of node indices, found {reprlib.repr(joints)}")
    check_limit("joints of the skin", len(joints), MAX_JOINTS, "keep fewer joints (docs/limits.md)", source=source)
    in_skin: set[int] = set()
    for i, j in enumerate(joints):
        k = _index(j, len(nodes), source, f"skin 0, joint {i}", "nodes")
        if k in in_skin:
            raise _err(source, f"skin 0, joint {i}: node {k} is already a joint of the skin")
        in_skin.add(k)
    parent: dict[int, int] = {}
    for k, node in enumerate(nodes):
        children = node.get("children", [])
        if not isinstance(children, list):
            raise _err(source, f"node {k}'s children must be a list of node indices, found {reprlib.repr(children)}")
        for i, c in enumerate(children):
            c = _index(c, len(nodes), source, f"node {k}, child {i}", "nodes")
            if c == k:
                raise _err(source, f"node {k} is its own child; the node hierarchy must be a tree")
            if c in parent:
                raise _err(source, f"node {c} has two parents (nodes {parent[c]} and {k}); the node hierarchy must "
                           "be a tree")
            parent[c] = k
    state = bytearray(len(nodes))  # 0 unvisited, 1 on the current path, 2 reaches a root
    for first in range(len(nodes)):
        path = []
        at: int | None = first
        while at is not None and state[at] == 0:
            state[at] = 1
            path.append(at)
            at = parent.get(at)
        if at is not None and state[at] == 1:
            raise _err(source, f"the node hierarchy has a cycle through node {at} (each node's parent leads back "
                       "to it); it must be a tree")
        for p in path:
            state[p] = 2
    skin_parent = {k: parent[k] for k in in_skin if parent.get(k) in in_skin}
    roots = [k for k in joints if k not in skin_parent]
    if len(roots) != 1:
        raise _err(source, f"the skin's joints form {len(roots)} trees; expected one root")
    kids: dict[int, list[int]] = {k: [] for k in in_skin}
    for k in in_skin:
        for c in nodes[k].get("children", []):
            if c in in_skin:
                kids[k].append(c)
    order: list[int] = []
    stack = [(roots[0], 0)]
    while stack:  # depth first, children in node order
        k, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise _err(source, f"the skin's joints are nested more than {MAX_DEPTH} levels deep")
        order.append(k)
        stack.extend((c, depth + 1) for c in reversed(kids[k]))
    return order, skin_parent, kids


def _joint_names(doc: dict, order: list[int], source: str) -> dict[int, str]:
    """Joint names from node names (white space as ``_``); a name already taken gets ``_``, then ``_2``, ``_3``...

    Each name's next suffix is remembered, so 30,000 nodes of one name are named in linear time.
    """
    nodes = _objects(doc, "nodes", source)
    names: dict[int, str] = {}
    taken: set[str] = set()
    next_suffix: dict[str, int] = {}
    for k in order:
        raw = nodes[k].get("name", f"joint{k}")
        if not isinstance(raw, str):
            raise _err(source, f"node {k}'s name must be text, found {reprlib.repr(raw)}")
        base = "".join("_" if ch.isspace() else ch for ch in raw[:200]) or f"joint{k}"
        nm, i = base, next_suffix.get(base, 1)
        while nm in taken:
            nm = f"{base}_" if i == 1 else f"{base}_{i}"
            i += 1
        next_suffix[base] = i
        names[k] = nm
        taken.add(nm)
    return names


def _rest(node: dict, source: str, what: str) -> tuple[tuple[float, float, float], tuple[float, ...]]:
    """A node's rest translation and rotation (x, y, z, w), from its TRS properties or its matrix."""
    if node.get("matrix") is not None:
        m = np.array(_vector(node.get("matrix"), 16, (), source, f"{what} matrix")).reshape(4, 4).T  # column-major
        if np.linalg.det(m[:3, :3]) <= 0:
            raise _err(source, f"{what} matrix: its rotation part is singular or a reflection")
        quat = tuple(float(q) for q in Rotation.from_matrix(m[:3, :3] / np.cbrt(np.linalg.det(m[:3, :3]))).as_quat())
        return (float(m[0, 3]), float(m[1, 3]), float(m[2, 3])), quat
    tx, ty, tz = _vector(node.get("translation"), 3, (0.0, 0.0, 0.0), source, f"{what} translation")
    quat = _vector(node.get("rotation"), 4, (0.0, 0.0, 0.0, 1.0), source, f"{what} rotation")
    if math.fsum(q * q for q in quat) == 0:
        raise _err(source, f"{what} rotation: a zero quaternion is not a rotation")
    return (tx, ty, tz), quat


def read_gltf(path: StrPath, *, name: str | None = None) -> Motion:
    """Read the first skin and animation of a ``.glb`` or ``.gltf`` file into a :class:`Motion` (radians).

    Raises
    ------
    MotionFormatError
        Naming the file and what is missing or malformed: no skin or animation, a node hierarchy that is not a
        tree, an index out of range, an accessor of the wrong type or count or outside its buffer, key times that
        are not finite and increasing, a GLB whose lengths do not match its bytes.
    ResourceLimitError
        A motion over the limits of :mod:`snnctl.limits`, found from the accessors' counts before any is read.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from snnctl.motion.model import Joint, Motion, Skeleton
    >>> hip, knee = Joint("Hip", None, (0, 0, 0), ("Zrotation",)), Joint("Knee", "Hip", (0, -0.5, 0), ("Zrotation",))
    >>> sk = Skeleton((hip, knee))
    >>> m = Motion("leg", sk, ("Hip.z", "Knee.z"), [[0.0, 0.0], [0.2, 0.4]], [0.0, 0.1], fps=10, length_unit_m=1.0)
    >>> d = tempfile.TemporaryDirectory()
    >>> p = pathlib.Path(d.name) / "leg.glb"
    >>> write_gltf(m, p)
    >>> back = read_gltf(p)
    >>> back.skeleton.names, back.times.round(6).tolist(), np.allclose(back.dof("Knee.z"), [0.0, 0.4])
    (('Hip', 'Knee'), [0.0, 0.1], True)
    >>> d.cleanup()
    """
    source = str(path)
    doc, blob = _container(path, source)
    buffers = _Buffers(doc, blob, source)
    order, parent, kids = _skin_tree(doc, source)
    names = _joint_names(doc, order, source)
    nodes = _objects(doc, "nodes", source)
    in_skin = set(order)

    animations = _objects(doc, "animations", source)
    if not animations:
        raise _err(source, "no animation in the file; expected a skinned glTF with an animation")
    samplers = _objects(animations[0], "samplers", source)
    accessors = _objects(doc, "accessors", source)  # each list is checked once, not once a channel
    views = _objects(doc, "bufferViews", source)
    channels: dict[tuple[int, str], tuple[int, int, str]] = {}  # (node, path) -> (input, output, interpolation)
    for i, c in enumerate(_objects(animations[0], "channels", source)):
        where = f"animation 0, channel {i}"
        target = c.get("target")
        if not isinstance(target, dict):
            raise _err(source, f"{where}: expected a target object, found {reprlib.repr(target)}")
        if target.get("node") is None:
            continue
        node = _index(target.get("node"), len(nodes), source, f"{where}'s target", "nodes")
        path_ = target.get("path")
        if not isinstance(path_, str):
            raise _err(source, f"{where}: the target path must be text, found {reprlib.repr(path_)}")
        s = _index(c.get("sampler"), len(samplers), source, f"{where}'s sampler", "samplers")
        if node not in in_skin or path_ not in ("rotation", "translation"):
            continue
        if (node, path_) in channels:
            raise _err(source, f"{where}: a second channel animates the {path_} of node {node} ({names[node]!r})")
        smp = samplers[s]
        inp = _index(smp.get("input"), len(accessors), source, f"animation 0, sampler {s}'s input", "accessors")
        out = _index(smp.get("output"), len(accessors), source, f"animation 0, sampler {s}'s output", "accessors")
        interpolation = smp.get("interpolation", "LINEAR")
        if interpolation not in ("LINEAR", "STEP", "CUBICSPLINE"):
            raise _err(source, f"animation 0, sampler {s}: interpolation {reprlib.repr(interpolation)}; expected "
                       "LINEAR, STEP or CUBICSPLINE")
        channels[(node, path_)] = (inp, out, interpolation)
    if not channels:
        raise _err(source, "the animation has no rotation or translation channel on the skin's joints")

    # the sizes, from the accessors' counts, before any value is read
    counts = {}
    total = 0
    for (node, path_), (inp, out, interpolation) in channels.items():
        what = f"animation channel of {names[node]!r} ({path_})"
        width = 4 if path_ == "rotation" else 3
        n_keys = _accessor_count(accessors, inp, "SCALAR", source, f"{what} key times")
        n_values = _accessor_count(accessors, out, "VEC4" if width == 4 else "VEC3", source, f"{what} values")
        per_key = 3 if interpolation == "CUBICSPLINE" else 1
        if n_values != per_key * n_keys:
            raise _err(source, f"{what}: {n_keys:,} key times but {n_values:,} values; {interpolation} needs "
                       f"{'three values (in-tangent, value, out-tangent)' if per_key == 3 else 'one value'} a key")
        counts[(node, path_)] = n_keys
        total += n_keys + n_values * width
    n = max(counts.values())
    widths = sum(4 if p == "rotation" else 3 for _, p in channels)
    check_limit("frames of the motion (key times of its longest channel)", n, MAX_FRAMES,
                "resample it to fewer keys or cut it into shorter takes (docs/limits.md)", source=source)
    check_limit("values of the motion's animation channels", max(total, n * widths), MAX_VALUES,
                "resample it to fewer keys, keep fewer joints or cut it into shorter takes (docs/limits.md)",
                source=source)

    tracks = {}
    for (node, path_), (inp, out, interpolation) in channels.items():
        what = f"animation channel of {names[node]!r} ({path_})"
        t = _accessor(accessors, views, buffers, inp, source, f"{what} key times")[:, 0]
        v = _accessor(accessors, views, buffers, out, source, f"{what} values")
        if interpolation == "CUBICSPLINE":
            v = v[1::3]
        if not np.all(np.isfinite(t)):
            k = int(np.argmax(~np.isfinite(t)))
            raise _err(source, f"{what}: key time {k} is {float(t[k])!r}; key times must be finite")
        if np.any(np.diff(t) <= 0):
            k = int(np.argmax(np.diff(t) <= 0)) + 1
            raise _err(source, f"{what}: key time {k} ({float(t[k])!r} s) is not after key time {k - 1} "
                       f"({float(t[k - 1])!r} s); key times must be strictly increasing")
        if not np.all(np.isfinite(v)):
            k = int(np.argwhere(~np.isfinite(v))[0][0])
            raise _err(source, f"{what}: the value of key {k} is not finite")
        if path_ == "rotation":
            norms = np.linalg.norm(v, axis=1)
            if np.any(norms < 1e-6):
                k = int(np.argmax(norms < 1e-6))
                raise _err(source, f"{what}: key {k} is a zero quaternion, which is no rotation")
        tracks[(node, path_)] = (t, v)
    times = max((t for t, _ in tracks.values()), key=len)
    animated = [k for k in order if kids[k] or (k, "rotation") in tracks or (k, "translation") in tracks
                or k not in parent]
    check_motion_size(source, frames=n, duration=float(times[-1] - times[0]), dofs=3 * len(animated),
                      values=max(total, n * widths))
    if n > 1:
        check_frame_time(float(np.median(np.diff(times))), source=source,
                         what="frame time (the median step of the longest channel's key times)")

    def sampled(key):
        t, v = tracks[key]
        if len(t) == n and np.allclose(t, times):
            return v
        if key[1] == "rotation":
            if len(t) == 1:
                return np.repeat(v, n, axis=0)
            return Slerp(t, Rotation.from_quat(v))(np.clip(times, t[0], t[-1])).as_quat()
        return np.column_stack([np.interp(times, t, v[:, a]) for a in range(3)])

    joints, cols, positions, root_pos = [], {}, {}, np.zeros((n, 3))
    for k in order:
        node = nodes[k]
        nm = names[k]
        par = names[parent[k]] if k in parent else None
        has_rot = (k, "rotation") in tracks
        has_pos = (k, "translation") in tracks
        offset, quat = _rest(node, source, f"node {k} ({nm!r})")
        if not kids[k] and not has_rot and not has_pos and par is not None:
            joints.append(Joint(nm, par, offset, (), end_site=True))
            continue
        rest = Rotation.from_quat(quat)
        rot = Rotation.from_quat(sampled((k, "rotation"))) if has_rot else Rotation.from_quat(
            np.tile(rest.as_quat(), (n, 1)))
        extras = node.get("extras")
        own = extras.get("snnctl_channels") if isinstance(extras, dict) else None
        if own is not None and (not isinstance(own, list) or len(own) > 6
                                or not all(isinstance(c, str) and c in ROTATION_CHANNELS + POSITION_CHANNELS
                                           for c in own)):
            own = None
        if own is not None:
            rch = [c for c in own if c in ROTATION_CHANNELS]
            full = "".join(c[0] for c in rch) + "".join(a for a in "ZXY" if a not in {c[0] for c in rch})
            if len(full) != 3:
                raise _err(source, f"node {k} ({nm!r}): extras snnctl_channels {own!r} repeat a rotation axis")
            channels_ = tuple(own)
        else:
            full = choose_euler_order(rot)
            rch = [f"{a}rotation" for a in full]
            channels_ = ((POSITION_CHANNELS if has_pos else ()) + tuple(rch))
        euler = rot.as_euler(full)
        for c in rch:
            cols[f"{nm}.{c[0].lower()}"] = euler[:, full.index(c[0])]
        if any(c in POSITION_CHANNELS for c in channels_):
            tr = sampled((k, "translation")) if has_pos else np.tile(offset, (n, 1))
            if par is None:
                root_pos = tr
            else:
                positions[nm] = tr
        try:
            joints.append(Joint(nm, par, offset, channels_))
        except MotionError as exc:
            raise _err(source, str(exc)) from None
    try:
        sk = Skeleton(tuple(joints))
        angles = np.column_stack([cols[d] for d in sk.dof_names]) if sk.dof_names else np.zeros((n, 0))
        unwrap_columns(angles)
        fps = 1.0 / float(np.median(np.diff(times))) if n > 1 else 30.0
        return Motion(name or Path(path).stem, sk, sk.dof_names, angles, times - times[0], fps, root_pos,
                      joint_positions=positions, length_unit_m=1.0)
    except MotionError as exc:
        raise _err(source, str(exc)) from None
