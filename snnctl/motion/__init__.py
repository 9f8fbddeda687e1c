"""Motion data: model, readers and writers (BVH, DeepMimic, CSV, glTF), bundled clips, trigger points,
rotations and forward kinematics, ERR and baselines.

See ``docs/motion.md`` for the user guide.

Examples
--------
>>> import snnctl.motion as sm
>>> m = sm.load_bundled("walk")
>>> tr = sm.find_triggers(m.times, m.dof("RightKnee.z"))
>>> len(tr) >= 4
True
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from snnctl._lazy import lazy_exports

# eager: the function has the name of its module, which importing the module would bind here instead
from snnctl.motion.resample import resample, to_frame_times

__all__ = [
    "Joint", "Skeleton", "Motion",
    "read_bvh", "parse_bvh", "write_bvh", "format_bvh",
    "read_deepmimic", "parse_deepmimic", "humanoid3d_skeleton", "EULER_ORDER",
    "read_table", "parse_table", "load_motion", "save_motion", "read_gltf", "write_gltf",
    "local_rotations", "forward_kinematics", "rotation_error_deg", "position_error",
    "list_bundled", "load_bundled", "bundled_path",
    "resample", "to_frame_times",
    "Triggers", "find_triggers", "find_triggers_robust", "target_staircase",
    "detect_triggers", "choose_trigger_mode", "TRIGGER_MODES", "AUTO_ROBUST_RATIO",
    "add_trigger", "move_trigger", "remove_trigger",
    "err_sum", "err_mean", "SEARCH_ERROR", "SEARCH_THRESHOLD",
    "cubic", "pchip", "linear", "BASELINES",
    "drive_signal", "DRIVES", "DEFAULT_DRIVE", "DEFAULT_LEAD",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "snnctl.motion.baselines": ("BASELINES", "cubic", "linear", "pchip"),
    "snnctl.motion.bvh": ("format_bvh", "parse_bvh", "read_bvh", "write_bvh"),
    "snnctl.motion.datasets": ("bundled_path", "list_bundled", "load_bundled"),
    "snnctl.motion.deepmimic": ("EULER_ORDER", "humanoid3d_skeleton", "parse_deepmimic", "read_deepmimic"),
    "snnctl.motion.drive": ("DEFAULT_DRIVE", "DEFAULT_LEAD", "DRIVES", "drive_signal"),
    "snnctl.motion.error": ("SEARCH_ERROR", "SEARCH_THRESHOLD", "err_mean", "err_sum"),
    "snnctl.motion.gltf": ("read_gltf", "write_gltf"),
    "snnctl.motion.kinematics": ("forward_kinematics", "local_rotations", "position_error", "rotation_error_deg"),
    "snnctl.motion.load": ("load_motion", "save_motion"),
    "snnctl.motion.model": ("Joint", "Motion", "Skeleton"),
    "snnctl.motion.table": ("parse_table", "read_table"),
    "snnctl.motion.triggers": ("AUTO_ROBUST_RATIO", "TRIGGER_MODES", "Triggers", "add_trigger", "choose_trigger_mode",
                               "detect_triggers", "find_triggers", "find_triggers_robust", "move_trigger",
                               "remove_trigger", "target_staircase"),
})

if TYPE_CHECKING:
    from snnctl.motion.baselines import BASELINES, cubic, linear, pchip
    from snnctl.motion.bvh import format_bvh, parse_bvh, read_bvh, write_bvh
    from snnctl.motion.datasets import bundled_path, list_bundled, load_bundled
    from snnctl.motion.deepmimic import EULER_ORDER, humanoid3d_skeleton, parse_deepmimic, read_deepmimic
    from snnctl.motion.drive import DEFAULT_DRIVE, DEFAULT_LEAD, DRIVES, drive_signal
    from snnctl.motion.error import SEARCH_ERROR, SEARCH_THRESHOLD, err_mean, err_sum
    from snnctl.motion.gltf import read_gltf, write_gltf
    from snnctl.motion.kinematics import forward_kinematics, local_rotations, position_error, rotation_error_deg
    from snnctl.motion.load import load_motion, save_motion
    from snnctl.motion.model import Joint, Motion, Skeleton
    from snnctl.motion.table import parse_table, read_table
    from snnctl.motion.triggers import (
        AUTO_ROBUST_RATIO,
        TRIGGER_MODES,
        Triggers,
        add_trigger,
        choose_trigger_mode,
        detect_triggers,
        find_triggers,
        find_triggers_robust,
        move_trigger,
        remove_trigger,
        target_staircase,
    )
