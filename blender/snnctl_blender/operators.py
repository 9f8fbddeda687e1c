"""The add-on's operators: import a reconstruction with its keys, regenerate the in-betweens from the keys.

Both run Blender's own importer (BVH: ``import_anim.bvh``, glTF: ``import_scene.gltf``): on import for the
armature and its bake, on regeneration for the new bake, which snnctl writes to a temporary file of the same
format. The bones' curves then come from the same importer with the same options both times, so a regenerated
bone turns exactly as an imported one would. Both are undoable (``{'REGISTER', 'UNDO'}``): one step each.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import bpy
from bpy.props import BoolProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from . import engine
from .keys import UserError, add_keys, fcurves, read_key_file, read_keys

__all__ = ["SNNCTL_OT_import_reconstruction", "SNNCTL_OT_regenerate", "CLASSES", "import_reconstruction",
           "regenerate"]

FORMATS = {".bvh": "bvh", ".glb": "gltf", ".gltf": "gltf"}
#: The pose bone curves a regeneration replaces (those an importer writes).
_TRANSFORMS = ("location", "rotation_euler", "rotation_quaternion", "scale")
_DATA = ("objects", "meshes", "armatures", "actions", "materials")


def _format(path: Path) -> str:
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise UserError(f"{path}: not a motion snnctl writes; expected {', '.join(FORMATS)}")
    return fmt


def _run_importer(fmt: str, path: Path, *, set_scene: bool) -> None:
    if fmt == "bvh":
        # one Blender frame per BVH frame (no fps scaling), from frame 1; the scene's fps and frame range are
        # set from the file on import only
        bpy.ops.import_anim.bvh(filepath=str(path), frame_start=1, use_fps_scale=False,
                                update_scene_fps=set_scene, update_scene_duration=set_scene,
                                rotate_mode="NATIVE")
    else:
        bpy.ops.import_scene.gltf(filepath=str(path))


def _new_data(before: dict) -> dict:
    return {kind: [d for d in getattr(bpy.data, kind) if d not in before[kind]] for kind in _DATA}


def _snapshot() -> dict:
    return {kind: set(getattr(bpy.data, kind)) for kind in _DATA}


def _armature(new: dict, path: Path) -> bpy.types.Object:
    arms = [o for o in new["objects"] if o.type == "ARMATURE"]
    if len(arms) != 1:
        raise UserError(f"{path}: the importer made {len(arms)} armatures; expected one")
    arm = arms[0]
    if arm.animation_data is None or arm.animation_data.action is None:
        raise UserError(f"{path}: the importer made no action for {arm.name}")
    return arm


def import_reconstruction(context: bpy.types.Context, filepath: str) -> bpy.types.Object:
    """Import a motion snnctl wrote, with its key file's trigger points as keys; returns the armature."""
    path = Path(filepath).resolve()
    fmt = _format(path)
    data = read_key_file(path)
    scene = context.scene
    if fmt == "gltf":
        # glTF times become frames at the scene's rate: at the motion's own rate, each sample is on a frame
        scene.render.fps = max(1, round(data["fps"]))
        scene.render.fps_base = scene.render.fps / data["fps"]
    before = _snapshot()
    _run_importer(fmt, path, set_scene=True)
    arm = _armature(_new_data(before), path)
    start = float(arm.animation_data.action.frame_range[0])
    arm["snnctl_motion"] = str(path)
    arm["snnctl_controllers"] = data["controllers"]
    arm["snnctl_format"] = fmt
    arm["snnctl_frame_start"] = start
    # BVH: one frame per sample; glTF: the scene's rate (set to the motion's above)
    arm["snnctl_frame_rate"] = data["fps"] if fmt == "bvh" else scene.render.fps / scene.render.fps_base
    add_keys(arm, data["dofs"])
    context.view_layer.objects.active = arm
    return arm


def _replace_points(src: bpy.types.FCurve, dst: bpy.types.FCurve) -> None:
    n = len(src.keyframe_points)
    co = [0.0] * (2 * n)
    src.keyframe_points.foreach_get("co", co)
    dst.keyframe_points.clear()
    dst.keyframe_points.add(n)
    dst.keyframe_points.foreach_set("co", co)
    for a, b in zip(src.keyframe_points, dst.keyframe_points):
        b.interpolation = a.interpolation
    dst.update()


def regenerate(context: bpy.types.Context, obj: bpy.types.Object, controllers: str | None = None) -> dict:
    """Make the keyed bones' curves anew from the keys with snnctl (see the module docstring).

    Returns snnctl's per-DOF rows (``keyframe_error_deg``: mean |θ − key| at the keys, in degrees).
    """
    keys = read_keys(obj)
    motion = Path(obj["snnctl_motion"])
    ctl = controllers or obj["snnctl_controllers"]
    if ctl != engine.LIBRARY and not Path(ctl).is_file():
        raise UserError(f"{ctl}: the controller file is not there; give one in the operator's options")
    fmt = _format(motion)
    folder = Path(tempfile.mkdtemp(prefix="snnctl-blender-"))
    view_layer = context.view_layer
    active = view_layer.objects.active.name if view_layer.objects.active else None
    selected = {o.name for o in view_layer.objects if o.select_get()}
    try:
        out = folder / ("regenerated" + motion.suffix)
        rows = engine.regenerate(str(motion), str(ctl), keys, str(out))
        before = _snapshot()
        _run_importer(fmt, out, set_scene=False)
        new = _new_data(before)
        try:
            tmp = _armature(new, out)
            src, dst = fcurves(tmp), fcurves(obj)
            for bone in sorted({obj["snnctl_dofs"][d] for d in keys}):
                esc = bpy.utils.escape_identifier(bone)
                for prop in _TRANSFORMS:
                    path = f'pose.bones["{esc}"].{prop}'
                    for index in range(4):
                        s = src.fcurves.find(path, index=index)
                        if s is None:
                            continue
                        d = dst.fcurves.find(path, index=index) or dst.fcurves.new(path, index=index)
                        _replace_points(s, d)
        finally:
            for kind in _DATA:  # the temporary import leaves nothing behind
                for block in new[kind]:
                    getattr(bpy.data, kind).remove(block)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
        view_layer.update()  # the view layer forgets the removed objects only when updated
        for o in view_layer.objects:
            o.select_set(o.name in selected)
        view_layer.objects.active = bpy.data.objects.get(active) if active else None
    return rows


class SNNCTL_OT_import_reconstruction(bpy.types.Operator, ImportHelper):
    """Import a reconstruction snnctl wrote (BVH or glTF) with its trigger points as editable keys"""

    bl_idname = "snnctl.import_reconstruction"
    bl_label = "Import snnctl Reconstruction"
    bl_options = {"REGISTER", "UNDO"}

    filter_glob: StringProperty(default="*.bvh;*.glb;*.gltf", options={"HIDDEN"})  # type: ignore[valid-type]

    def execute(self, context: bpy.types.Context) -> set[str]:
        try:
            arm = import_reconstruction(context, self.filepath)
        except UserError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        n = sum(len(fc.keyframe_points) for fc in fcurves(arm).fcurves if fc.data_path.endswith('"]')
                and '"][' in fc.data_path)
        self.report({"INFO"}, f"{arm.name}: {len(arm['snnctl_dofs'])} DOFs with {n} snnctl keys")
        return {"FINISHED"}


class SNNCTL_OT_regenerate(bpy.types.Operator):
    """Regenerate the in-betweens of the active armature's action from its snnctl keys with snnctl's engine"""

    bl_idname = "snnctl.regenerate"
    bl_label = "Regenerate In-betweens"
    bl_options = {"REGISTER", "UNDO"}

    controllers: StringProperty(  # type: ignore[valid-type]
        name="Controller file", subtype="FILE_PATH",
        description="snnctl controller file (default: the one the reconstruction was made with)")
    use_library: BoolProperty(  # type: ignore[valid-type]
        name="Shipped library", default=False,
        description="Use snnctl's shipped controller library (a controller per kind of joint, by the "
                    "bone's name) instead of a controller file")

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        obj = context.active_object
        return obj is not None and obj.type == "ARMATURE" and "snnctl_dofs" in obj

    def execute(self, context: bpy.types.Context) -> set[str]:
        prefs = context.preferences.addons[__package__].preferences
        engine.add_search_path(bpy.path.abspath(prefs.snnctl_path))
        ctl = engine.LIBRARY if self.use_library else (bpy.path.abspath(self.controllers) or None)
        try:
            rows = regenerate(context, context.active_object, ctl)
        except (UserError, engine.SnnctlMissing, engine.EngineError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        worst = max(r["max_keyframe_error_deg"] for r in rows.values())
        self.report({"INFO"}, f"regenerated {len(rows)} DOFs; the SNN is within {worst:.2f}° of every key")
        return {"FINISHED"}


CLASSES = (SNNCTL_OT_import_reconstruction, SNNCTL_OT_regenerate)
