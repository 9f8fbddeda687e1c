"""Read and write glTF 2.0 (``.glb`` binary, ``.gltf`` JSON with embedded buffer): a skinned skeleton and one
animation, through :mod:`pygltflib`.

**Writing.** Every joint (end sites included) is a node with its offset as translation; the skin lists them
all, with inverse bind matrices of the rest pose; a marker mesh (one small triangle per joint, bound to it)
carries the skin so that viewers (three.js's ``GLTFLoader``, Blender) build a ``SkinnedMesh``. The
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

import math
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from snnctl._io import atomic_write_bytes
from snnctl._types import StrPath
from snnctl.errors import InputFileNotFoundError, MotionError, MotionFormatError
from snnctl.motion.bvh import MAX_FILE_BYTES, MAX_FRAMES, MAX_JOINTS
from snnctl.motion.deepmimic import choose_euler_order
from snnctl.motion.kinematics import local_rotations
from snnctl.motion.model import POSITION_CHANNELS, ROTATION_CHANNELS, Joint, Motion, Skeleton

__all__ = ["read_gltf", "write_gltf", "gltf_bytes"]

_FLOAT, _USHORT = 5126, 5123


def gltf_bytes(motion: Motion, *, binary: bool = True) -> bytes:
    """The ``.glb`` (``binary=True``) or ``.gltf`` (JSON, buffer embedded as a data URI) bytes of ``motion``."""
    import pygltflib as g

    sk = motion.skeleton
    if len(sk.roots) != 1:
        raise MotionError(f"motion {motion.name!r}: glTF output needs one root joint, the skeleton has "
                          f"{len(sk.roots)}")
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
    # a marker mesh, one small triangle at each joint bound to it, to carry the skin
    size = 0.02 * max(float(np.ptp(rest, axis=0).max()), 1e-6)
    tri = np.array([[0.0, 0.0, 0.0], [size, 0.0, 0.0], [0.0, size, 0.0]])
    verts = (rest[:, None, :] + tri[None]).reshape(-1, 3)
    owner = np.repeat(np.arange(len(sk.joints)), 3)
    pos_acc = add(verts.astype(np.float32), _FLOAT, g.VEC3, minmax=True, target=g.ARRAY_BUFFER)
    joints_acc = add(np.column_stack([owner, np.zeros((owner.size, 3))]).astype(np.uint16), _USHORT, g.VEC4,
                     target=g.ARRAY_BUFFER)
    weights = np.zeros((owner.size, 4), np.float32)
    weights[:, 0] = 1.0
    weights_acc = add(weights, _FLOAT, g.VEC4, target=g.ARRAY_BUFFER)
    mesh = g.Mesh(name=f"{motion.name}_joints", primitives=[g.Primitive(
        attributes=g.Attributes(POSITION=pos_acc, JOINTS_0=joints_acc, WEIGHTS_0=weights_acc), mode=g.TRIANGLES)])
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
    assert motion.root_positions is not None  # set by Motion.__post_init__
    if np.any(motion.root_positions != 0) and not any(c in POSITION_CHANNELS for c in sk.joints[0].channels):
        samplers.append(g.AnimationSampler(input=time_acc, output=add(motion.root_positions.astype(np.float32),
                                                                      _FLOAT, g.VEC3)))
        channels.append(g.AnimationChannel(sampler=len(samplers) - 1,
                                           target=g.AnimationChannelTarget(node=0, path="translation")))
    doc = g.GLTF2(asset=g.Asset(generator="snnctl", version="2.0"), scene=0,
                  scenes=[g.Scene(nodes=[0, len(nodes) - 1])], nodes=nodes, meshes=[mesh], skins=[skin],
                  animations=[g.Animation(name=motion.name, samplers=samplers, channels=channels)] if channels
                  else [], accessors=accessors, bufferViews=views, buffers=[g.Buffer(byteLength=len(blob))])
    doc.set_binary_blob(bytes(blob))
    if binary:
        return b"".join(doc.save_to_bytes())
    doc.convert_buffers(g.BufferFormat.DATAURI)
    return doc.gltf_to_json().encode("utf-8")


def write_gltf(motion: Motion, path: StrPath) -> None:
    """Write ``motion`` as ``.glb`` or ``.gltf`` (by the extension), atomically."""
    suffix = Path(path).suffix.lower()
    if suffix not in (".glb", ".gltf"):
        raise MotionFormatError(f"{path}: a glTF file must be named .glb or .gltf")
    atomic_write_bytes(path, gltf_bytes(motion, binary=suffix == ".glb"))


def _err(source, msg):
    return MotionFormatError(f"{source}: {msg}")


def _vector(value: object, n: int, default: tuple[float, ...], source: str, what: str) -> tuple[float, ...]:
    """A node's ``translation`` (``n`` = 3) or ``rotation`` (4) as finite floats; ``default`` where it is absent.

    pygltflib keeps whatever the JSON held, so a list of the wrong length, text or NaN is refused here.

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
        shown = repr(value) if len(repr(value)) <= 80 else repr(value)[:77] + "..."
        raise _err(source, f"{what}: expected {n} finite numbers, got {shown}")
    return tuple(float(x) for x in value)


def _accessor(doc, k, source, what):
    import pygltflib as g

    try:
        acc = doc.accessors[k]
        view = doc.bufferViews[acc.bufferView]
        data = doc.binary_blob() if doc.buffers[view.buffer].uri in (None, "") else None
        if data is None:
            uri = doc.buffers[view.buffer].uri
            if not uri.startswith("data:"):
                raise _err(source, f"{what}: external buffer {uri!r} is not supported; use a .glb or an embedded "
                           "buffer")
            import base64

            data = base64.b64decode(uri.split(",", 1)[1])
        if acc.componentType != _FLOAT:
            raise _err(source, f"{what}: accessor {k} has component type {acc.componentType}; expected float "
                       f"({_FLOAT})")
        width = {g.SCALAR: 1, g.VEC3: 3, g.VEC4: 4}[acc.type]
        start = (view.byteOffset or 0) + (acc.byteOffset or 0)
        stride = view.byteStride or 4 * width
        raw = np.frombuffer(data, dtype=np.uint8, count=stride * (acc.count - 1) + 4 * width, offset=start)
        out = np.lib.stride_tricks.as_strided(raw.view(np.float32) if stride % 4 == 0 else raw,
                                              shape=(acc.count, width), strides=(stride, 4))
        return np.array(out, dtype=float)
    except MotionFormatError:
        raise
    except (IndexError, KeyError, TypeError, ValueError, AttributeError) as exc:
        raise _err(source, f"{what}: accessor {k} cannot be read ({exc})") from None


def read_gltf(path: StrPath, *, name: str | None = None) -> Motion:
    """Read the first skin and animation of a ``.glb`` or ``.gltf`` file into a :class:`Motion` (radians).

    Raises
    ------
    MotionFormatError
        Naming the file and what is missing or malformed (no skin, no animation, bad accessor...).
    """
    import pygltflib as g

    p = Path(path)
    source = str(path)
    if not p.is_file():
        raise InputFileNotFoundError(f"{path}: no such file")
    if p.stat().st_size > MAX_FILE_BYTES:
        raise _err(source, f"the file has more than {MAX_FILE_BYTES} bytes")
    try:
        doc = g.GLTF2().load(str(p))
    except Exception as exc:  # pygltflib raises many kinds on malformed input
        raise _err(source, f"not a readable glTF 2.0 file ({type(exc).__name__}: {str(exc)[:120]})") from None
    if doc is None or not doc.skins:
        raise _err(source, "no skin (skeleton) in the file; expected a skinned glTF with an animation")
    skin = doc.skins[0]
    joint_nodes = list(skin.joints)
    if not joint_nodes or len(joint_nodes) > MAX_JOINTS:
        raise _err(source, f"the skin has {len(joint_nodes)} joints; expected 1 to {MAX_JOINTS}")
    in_skin = set(joint_nodes)
    parent = {}
    for k, node in enumerate(doc.nodes):
        for c in node.children or []:
            if c in in_skin and k in in_skin:
                parent[c] = k
    roots = [k for k in joint_nodes if k not in parent]
    if len(roots) != 1:
        raise _err(source, f"the skin's joints form {len(roots)} trees; expected one root")
    order = []
    stack = [roots[0]]
    while stack:  # depth first, children in node order
        k = stack.pop()
        order.append(k)
        stack.extend(reversed([c for c in doc.nodes[k].children or [] if c in in_skin]))
    names: dict[int, str] = {}
    for k in order:
        nm = "".join("_" if ch.isspace() else ch for ch in (doc.nodes[k].name or f"joint{k}"))
        while nm in names.values():
            nm += "_"
        names[k] = nm

    anim = doc.animations[0] if doc.animations else None
    if anim is None:
        raise _err(source, "no animation in the file; expected a skinned glTF with an animation")
    tracks = {}
    for c in anim.channels:
        if c.target.node in in_skin and c.target.path in ("rotation", "translation"):
            smp = anim.samplers[c.sampler]
            t = _accessor(doc, smp.input, source, f"animation channel of {names[c.target.node]!r}")[:, 0]
            v = _accessor(doc, smp.output, source, f"animation channel of {names[c.target.node]!r}")
            if (smp.interpolation or "LINEAR") == "CUBICSPLINE":
                v = v[1::3]
            if len(t) != len(v) or len(t) == 0:
                raise _err(source, f"animation channel of {names[c.target.node]!r}: {len(t)} key times, "
                           f"{len(v)} values")
            if np.any(np.diff(t) <= 0) or not np.all(np.isfinite(v)):
                raise _err(source, f"animation channel of {names[c.target.node]!r}: key times must be strictly "
                           "increasing and values finite")
            tracks[(c.target.node, c.target.path)] = (t, v)
    if not tracks:
        raise _err(source, "the animation has no rotation or translation channel on the skin's joints")
    times = max((t for t, _ in tracks.values()), key=len)
    n = len(times)
    if n > MAX_FRAMES:
        raise _err(source, f"{n} frames; at most {MAX_FRAMES} are read")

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
    kids = {k: [c for c in doc.nodes[k].children or [] if c in in_skin] for k in order}
    for k in order:
        node = doc.nodes[k]
        nm = names[k]
        k_parent = parent.get(k)
        par = None if k_parent is None else names.get(k_parent)
        tx, ty, tz = _vector(node.translation, 3, (0.0, 0.0, 0.0), source, f"node {k} ({nm!r}) translation")
        offset = (tx, ty, tz)
        has_rot = (k, "rotation") in tracks
        has_pos = (k, "translation") in tracks
        if not kids[k] and not has_rot and not has_pos and par is not None:
            joints.append(Joint(nm, par, offset, (), end_site=True))
            continue
        quat = _vector(node.rotation, 4, (0.0, 0.0, 0.0, 1.0), source, f"node {k} ({nm!r}) rotation")
        if math.fsum(q * q for q in quat) == 0:
            raise _err(source, f"node {k} ({nm!r}) rotation: a zero quaternion is not a rotation")
        rest = Rotation.from_quat(quat)
        rot = Rotation.from_quat(sampled((k, "rotation"))) if has_rot else Rotation.from_quat(
            np.tile(rest.as_quat(), (n, 1)))
        own = (node.extras or {}).get("snnctl_channels") if isinstance(node.extras, dict) else None
        if own is not None and (not isinstance(own, list) or not all(c in ROTATION_CHANNELS + POSITION_CHANNELS
                                                                       for c in own)):
            own = None
        if own is not None:
            rch = [c for c in own if c in ROTATION_CHANNELS]
            full = "".join(c[0] for c in rch) + "".join(a for a in "ZXY" if a not in {c[0] for c in rch})
            channels = tuple(own)
        else:
            full = choose_euler_order(rot)
            rch = [f"{a}rotation" for a in full]
            channels = ((POSITION_CHANNELS if has_pos else ()) + tuple(rch))
        euler = rot.as_euler(full)
        for c in rch:
            cols[f"{nm}.{c[0].lower()}"] = euler[:, full.index(c[0])]
        if any(c in POSITION_CHANNELS for c in channels):
            tr = sampled((k, "translation")) if has_pos else np.tile(offset, (n, 1))
            if par is None:
                root_pos = tr
            else:
                positions[nm] = tr
        try:
            joints.append(Joint(nm, par, offset, channels))
        except MotionError as exc:
            raise _err(source, str(exc)) from None
    try:
        sk = Skeleton(tuple(joints))
        angles = np.column_stack([cols[d] for d in sk.dof_names]) if sk.dof_names else np.zeros((n, 0))
        angles = np.unwrap(angles, axis=0) if n > 1 else angles
        fps = 1.0 / float(np.median(np.diff(times))) if n > 1 else 30.0
        return Motion(name or p.stem, sk, sk.dof_names, angles, times - times[0], fps, root_pos,
                      joint_positions=positions, length_unit_m=1.0)
    except MotionError as exc:
        raise _err(source, str(exc)) from None
