"""Motion data: model, readers and writer, bundled clips, trigger points, ERR and baselines.

See ``docs/motion.md`` for the user guide.

Examples
--------
>>> import snnctl.motion as sm
>>> m = sm.load_bundled("walk")
>>> tr = sm.find_triggers(m.times, m.dof("RightKnee.z"))
>>> len(tr) >= 4
True
"""

from snnctl.motion.baselines import BASELINES, cubic, linear, pchip
from snnctl.motion.bvh import format_bvh, parse_bvh, read_bvh, write_bvh
from snnctl.motion.datasets import bundled_path, list_bundled, load_bundled
from snnctl.motion.deepmimic import EULER_ORDER, humanoid3d_skeleton, parse_deepmimic, read_deepmimic
from snnctl.motion.error import SEARCH_ERROR, SEARCH_THRESHOLD, err_mean, err_sum
from snnctl.motion.load import load_motion
from snnctl.motion.model import Joint, Motion, Skeleton
from snnctl.motion.resample import resample, to_frame_times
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

__all__ = [
    "Joint", "Skeleton", "Motion",
    "read_bvh", "parse_bvh", "write_bvh", "format_bvh",
    "read_deepmimic", "parse_deepmimic", "humanoid3d_skeleton", "EULER_ORDER",
    "read_table", "parse_table", "load_motion",
    "list_bundled", "load_bundled", "bundled_path",
    "resample", "to_frame_times",
    "Triggers", "find_triggers", "find_triggers_robust", "target_staircase",
    "detect_triggers", "choose_trigger_mode", "TRIGGER_MODES", "AUTO_ROBUST_RATIO",
    "add_trigger", "move_trigger", "remove_trigger",
    "err_sum", "err_mean", "SEARCH_ERROR", "SEARCH_THRESHOLD",
    "cubic", "pchip", "linear", "BASELINES",
]
