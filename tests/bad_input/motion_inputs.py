"""Motion files the bad-input tests start from and change: a small BVH, CSV and DeepMimic clip, and the bundled
walk as GLB and glTF with helpers that change one field, key time or quaternion of it."""

import copy
import json
import struct

from snnctl.motion import load_bundled
from snnctl.motion.gltf import gltf_bytes

BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Knee
  {
    OFFSET 0 -1 0
    CHANNELS 2 Xrotation Zrotation
    End Site
    {
      OFFSET 0 -1 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.1
0 1 0 10 20 30 5 6
0 1 0 11 21 31 6 7
"""
CSV = "time,Wrist.x,Wrist.z\n0,1,2\n0.1,2,3\n0.2,3,4\n"
FRAME = ([0.0333, 0.0, 0.0, 0.0] + [1, 0, 0, 0] * 3 + [1, 0, 0, 0, 0.5] + [1, 0, 0, 0] * 2 + [0.3]
         + [1, 0, 0, 0, 0.5] + [1, 0, 0, 0] * 2 + [0.3])
DM = json.dumps({"Loop": "wrap", "Frames": [FRAME] * 3})
BIG = "9" * 5000  # over Python's 4,300-digit limit of int()


def glb_parts(data):
    size = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + size])
    blob_size = struct.unpack_from("<I", data, 20 + size)[0]
    return doc, bytes(data[28 + size:28 + size + blob_size])


def glb(doc, blob, *, length=None, raw=None):
    text = raw if raw is not None else json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    blob += b"\0" * (-len(blob) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(blob), 0x004E4942) + blob
    return b"glTF" + struct.pack("<II", 2, 12 + len(body) if length is None else length) + body


GLB = gltf_bytes(load_bundled("walk"))
DOC, BLOB = glb_parts(GLB)
GLTF = json.loads(gltf_bytes(load_bundled("walk"), binary=False))
TIMES = DOC["animations"][0]["samplers"][0]["input"]  # the key-time accessor of the root's rotation
VIEW = DOC["accessors"][TIMES]["bufferView"]


def doc_with(edit):
    """The walk's GLB with its JSON changed by ``edit(doc)``."""
    doc = copy.deepcopy(DOC)
    edit(doc)
    return glb(doc, BLOB)


def key_time(k, value):
    """The walk's GLB with key time ``k`` of the root's rotation set to ``value``."""
    acc = DOC["accessors"][TIMES]
    at = DOC["bufferViews"][acc["bufferView"]].get("byteOffset", 0) + acc.get("byteOffset", 0) + 4 * k
    blob = bytearray(BLOB)
    blob[at:at + 4] = struct.pack("<f", value)
    return glb(DOC, bytes(blob))


def quaternion(value):
    """The walk's GLB with the first key of the root's rotation set to the quaternion ``value`` (x, y, z, w)."""
    acc = DOC["accessors"][DOC["animations"][0]["samplers"][0]["output"]]
    at = DOC["bufferViews"][acc["bufferView"]].get("byteOffset", 0) + acc.get("byteOffset", 0)
    blob = bytearray(BLOB)
    blob[at:at + 16] = struct.pack("<4f", *value)
    return glb(DOC, bytes(blob))


def setter(*path, value):
    """An edit for :func:`doc_with` or :func:`gltf_with` that sets ``doc[path...] = value``."""
    def edit(doc):
        obj = doc
        for key in path[:-1]:
            obj = obj[key]
        obj[path[-1]] = value
    return edit


def gltf_with(edit):
    """The walk's ``.gltf`` (JSON, buffer embedded) changed by ``edit(doc)``."""
    doc = copy.deepcopy(GLTF)
    edit(doc)
    return json.dumps(doc)


def all_counts(n):
    """The walk's GLB with every animation accessor claiming ``n`` keys (its bytes unchanged)."""
    doc = copy.deepcopy(DOC)
    for s in doc["animations"][0]["samplers"]:
        doc["accessors"][s["input"]]["count"] = n
        doc["accessors"][s["output"]]["count"] = n
    return glb(doc, BLOB)


def key_times(times):
    """The walk's GLB with the key times (one accessor, shared by every channel) replaced."""
    acc = DOC["accessors"][TIMES]
    at = DOC["bufferViews"][acc["bufferView"]].get("byteOffset", 0) + acc.get("byteOffset", 0)
    blob = bytearray(BLOB)
    blob[at:at + 4 * len(times)] = struct.pack(f"<{len(times)}f", *times)
    return glb(DOC, bytes(blob))


