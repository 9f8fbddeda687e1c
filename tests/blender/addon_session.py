"""Run inside Blender's Python (bpy): install and enable the add-on zip, import a reconstruction, move one key,
regenerate, undo. Prints one line ``RESULT {json}`` with what it read back from Blender.

Arguments: ZIP MOTION DOF KEY_INDEX FRAME_SHIFT VALUE_SHIFT SNNCTL_PATH (empty: regenerating must say what to
install) [library: regenerate with the shipped controller library]
"""

import json
import sys

import bpy
from bpy_extras.io_utils import axis_conversion

zip_path, motion, dof, key_index, frame_shift, value_shift, snnctl_path = sys.argv[1:8]
use_library = sys.argv[8:9] == ["library"]
key_index, frame_shift, value_shift = int(key_index), float(frame_shift), float(value_shift)
out = {}

bpy.ops.wm.read_factory_settings(use_empty=True)
out["install"] = sorted(bpy.ops.extensions.package_install_files(
    filepath=zip_path, repo="user_default", enable_on_install=True))
module = "bl_ext.user_default.snnctl_blender"
out["enabled"] = module in bpy.context.preferences.addons
prefs = bpy.context.preferences.addons[module].preferences
prefs.snnctl_path = snnctl_path

out["import"] = sorted(bpy.ops.snnctl.import_reconstruction(filepath=motion))
arm = bpy.context.active_object
bag = next(iter(arm.animation_data.action.layers[0].strips[0].channelbags))
scene = bpy.context.scene
bone_name, axis = dof.rsplit(".", 1)
frames = list(range(int(arm.animation_data.action.frame_range[0]), int(arm.animation_data.action.frame_range[1]) + 1))


def key_curve(d):
    bone = d.rsplit(".", 1)[0]
    return bag.fcurves.find(f'pose.bones["{bone}"]["{d}"]', index=0)


# the BVH importer's axes: the file's y-up frame turned to Blender's z-up one (its defaults, -Z forward, Y up)
TO_BLENDER = axis_conversion(from_forward="-Z", from_up="Y").to_3x3()


def dof_values(d):
    """The DOF's angle at every frame, read back from the evaluated pose: the bone's rotation P in its rest frame
    B, turned into the file's axes (R = C⁻¹ B P B⁻¹ C) and split into the BVH's Euler angles."""
    bone, ax = d.rsplit(".", 1)
    pb, b = arm.pose.bones[bone], arm.data.bones[bone]
    rest = b.matrix_local.to_3x3()
    values = []
    for f in frames:
        scene.frame_set(f)
        r = TO_BLENDER.inverted() @ rest @ pb.matrix_basis.to_3x3() @ rest.inverted() @ TO_BLENDER
        values.append(r.to_euler(pb.rotation_mode[::-1])["xyz".index(ax.lower())])
    return values


out["frame_start"] = arm["snnctl_frame_start"]
out["frame_rate"] = arm["snnctl_frame_rate"]
out["frames"] = frames
out["keys"] = {d: [list(k.co) for k in key_curve(d).keyframe_points] for d in arm["snnctl_dofs"].keys()}
out["before"] = dof_values(dof)

fc = key_curve(dof)
k = fc.keyframe_points[key_index]
k.co = (k.co[0] + frame_shift, k.co[1] + value_shift)
k.handle_left = k.co
k.handle_right = k.co
fc.update()
out["moved_key"] = list(k.co)
out["keys_moved"] = [list(p.co) for p in fc.keyframe_points]

if not snnctl_path:
    try:
        bpy.ops.snnctl.regenerate()
    except RuntimeError as exc:
        out["regenerate_error"] = str(exc)
    print("RESULT" + json.dumps(out))
    sys.exit(0)
out["regenerate"] = sorted(bpy.ops.snnctl.regenerate(use_library=use_library))
arm = bpy.data.objects[arm.name]
bag = next(iter(arm.animation_data.action.layers[0].strips[0].channelbags))
out["after"] = dof_values(dof)
out["action_is_normal"] = {"name": arm.animation_data.action.name, "users": arm.animation_data.action.users,
                           "objects_left": sorted(o.name for o in bpy.data.objects),
                           "actions_left": sorted(a.name for a in bpy.data.actions)}

# Blender's undo stack lives with the window manager's windows; bpy as a module has none, so ed.undo's poll fails
# headless (the test checks the operator's bl_options and that it changes nothing outside bpy.data instead)
out["windows"] = len(bpy.context.window_manager.windows)
out["undo_poll"] = bpy.ops.ed.undo.poll()
out["bl_options"] = sorted(bpy.types.SNNCTL_OT_regenerate.bl_options)
print("RESULT" + json.dumps(out))
