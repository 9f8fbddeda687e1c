"""The armature's snnctl data: the sparse keys as F-curves, the bake as the bone curves Blender's importer made.

An imported reconstruction keeps the action Blender's BVH or glTF importer made: every bone's rotation keyed on
every frame, the SNN's bake, as a normal action. Next to it, in the same action and the same bone group, each
controlled DOF ``Joint.axis`` gets an F-curve on the pose bone's custom property of that name,
``pose.bones["Joint"]["Joint.axis"]``, holding one keyframe per trigger point: the DOF's angle (radians, shown in
degrees) at its trigger time. Those are the keys an animator moves. A DOF is one BVH channel, a joint's Euler
angle about one axis in the file's frame; a bone's own rotation curves are in the bone's rest frame and mix a
joint's three DOFs, so the keys cannot live on them without losing what a trigger point is.

The object records where its motion came from (custom properties ``snnctl_motion``, ``snnctl_controllers``,
``snnctl_frame_start``, ``snnctl_frame_rate``, ``snnctl_dofs``), so regenerating needs no file dialog.
"""

from __future__ import annotations

import json
from pathlib import Path

import bpy
from bpy_extras import anim_utils

__all__ = ["UserError", "KEY_FORMAT", "read_key_file", "key_path", "dof_path", "fcurves", "find_fcurve",
           "add_keys", "read_keys", "frame_of", "seconds_of"]

#: The ``"format"`` of the key file ``snnctl reconstruct`` writes beside its motion.
KEY_FORMAT = "snnctl-keys"


class UserError(ValueError):
    """Something the user can fix (a missing key file, an object that was not imported by the add-on)."""


def key_path(motion: Path) -> Path:
    """The key file beside a motion file: ``walk.bvh`` → ``walk.keys.json``."""
    return motion.with_name(motion.stem + ".keys.json")


def read_key_file(motion: Path) -> dict:
    """The key file of ``motion``, checked: DOF → ``(times, values)`` under ``"dofs"``, plus its fields."""
    path = key_path(motion)
    if not path.is_file():
        raise UserError(f"{path}: no key file beside {motion.name}; 'snnctl reconstruct CONTROLLERS MOTION -o "
                        f"{motion.name}' writes it (the trigger points and the controller file's path)")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UserError(f"{path}: not a readable key file ({exc})") from None
    if not isinstance(data, dict) or data.get("format") != KEY_FORMAT or data.get("schema") != 1:
        raise UserError(f"{path}: not an snnctl key file of schema 1 (format {KEY_FORMAT!r})")
    dofs: dict[str, tuple[list, list]] = {}
    i = 0
    try:
        for i, row in enumerate(data["keyframes"]):
            t, v = float(row["time"]), float(row["value"])
            times, values = dofs.setdefault(str(row["dof"]), ([], []))
            times.append(t)
            values.append(v)
        fps = float(data["fps"])
        controllers = (path.parent / str(data["controllers"])).resolve()
    except (KeyError, TypeError, ValueError) as exc:
        raise UserError(f"{path}: keyframes[{i}] or a field is malformed ({exc})") from None
    if data.get("units") != "rad":
        raise UserError(f"{path}: units {data.get('units')!r}; the key file's values are radians ('rad')")
    return {"dofs": dofs, "fps": fps, "controllers": str(controllers), "path": str(path)}


def dof_path(dof: str) -> tuple[str, str]:
    """The bone of a DOF and the F-curve data path of its keys: ``RightKnee.z`` → ``RightKnee``,
    ``pose.bones["RightKnee"]["RightKnee.z"]``."""
    bone = dof.rsplit(".", 1)[0]
    return bone, f'pose.bones["{bpy.utils.escape_identifier(bone)}"]["{bpy.utils.escape_identifier(dof)}"]'


def fcurves(obj: bpy.types.Object) -> bpy.types.bpy_prop_collection:
    """The F-curves of the object's action for its slot (Blender 4.4+ slotted actions)."""
    ad = obj.animation_data
    if ad is None or ad.action is None:
        raise UserError(f"{obj.name}: has no action; import a reconstruction with File > Import > snnctl")
    bag = anim_utils.action_get_channelbag_for_slot(ad.action, ad.action_slot)
    if bag is None:
        raise UserError(f"{obj.name}: its action {ad.action.name!r} has no curves for this object")
    return bag


def find_fcurve(bag: bpy.types.bpy_struct, data_path: str, index: int = 0) -> bpy.types.FCurve | None:
    """The F-curve of ``data_path`` and ``index`` in a channelbag, or None."""
    return bag.fcurves.find(data_path, index=index)


def frame_of(obj: bpy.types.Object, t: float) -> float:
    """The frame of time ``t`` (s from the motion's first frame); whole when within 1/1000 of a frame."""
    f = float(obj["snnctl_frame_start"]) + t * float(obj["snnctl_frame_rate"])
    return float(round(f)) if abs(f - round(f)) < 1e-3 else f


def seconds_of(obj: bpy.types.Object, frame: float) -> float:
    """The time (s from the motion's first frame) of a frame."""
    return (frame - float(obj["snnctl_frame_start"])) / float(obj["snnctl_frame_rate"])


def add_keys(obj: bpy.types.Object, dofs: dict) -> None:
    """Key each DOF's trigger points on its pose bone's custom property (see the module docstring)."""
    bag = fcurves(obj)
    missing = sorted({dof.rsplit(".", 1)[0] for dof in dofs} - set(obj.pose.bones.keys()))
    if missing:
        raise UserError(f"{obj.name}: no bone {', '.join(map(repr, missing))} for the key file's DOFs")
    for dof, (times, values) in sorted(dofs.items()):
        bone, path = dof_path(dof)
        pb = obj.pose.bones[bone]
        pb[dof] = float(values[0])
        angle = not dof.rsplit(".", 1)[-1].lower().endswith("position")
        pb.id_properties_ui(dof).update(subtype="ANGLE" if angle else "NONE",
                                        description=f"snnctl key of {dof}: move its keyframes, then "
                                                    "Regenerate In-betweens")
        old = find_fcurve(bag, path)
        if old is not None:
            bag.fcurves.remove(old)
        fc = bag.fcurves.new(path, index=0)
        group = bag.groups.get(bone) if hasattr(bag.groups, "get") else None
        group = group or next((g for g in bag.groups if g.name == bone), None) or bag.groups.new(bone)
        fc.group = group
        fc.keyframe_points.add(len(times))
        for k, t, v in zip(fc.keyframe_points, times, values):
            k.co = (frame_of(obj, float(t)), float(v))
            k.interpolation = "LINEAR"
        fc.update()
    obj["snnctl_dofs"] = {dof: dof.rsplit(".", 1)[0] for dof in sorted(dofs)}


def read_keys(obj: bpy.types.Object) -> dict:
    """Each DOF's keys as the F-curves hold them now: DOF → ``(times, values)`` (s, radians), by time.

    A DOF whose key curve was deleted keeps its bake (it is left out).
    """
    if "snnctl_dofs" not in obj:
        raise UserError(f"{obj.name}: was not imported by snnctl's add-on (no snnctl keys); use File > Import > "
                        "snnctl reconstruction")
    bag = fcurves(obj)
    out = {}
    for dof in obj["snnctl_dofs"].keys():
        fc = find_fcurve(bag, dof_path(dof)[1])
        if fc is None or len(fc.keyframe_points) == 0:
            continue
        pts = sorted((k.co[0], k.co[1]) for k in fc.keyframe_points)
        out[dof] = ([seconds_of(obj, f) for f, _ in pts], [v for _, v in pts])
    if not out:
        raise UserError(f"{obj.name}: has no snnctl keys left to regenerate from")
    return out
