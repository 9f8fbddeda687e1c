"""Motion clips bundled with snnctl, listed and loaded by name.

========================  =====================================================
name                      clip
========================  =====================================================
``walk``, ``run``         DeepMimic humanoid3d walk (1.27 s) and run (0.8 s)
``0walk_forward``         DeepMimic walker: straight walk (1.23 s)
``turn_left0/1``          DeepMimic walker: walking while turning left
``turn_right0/1``         DeepMimic walker: walking while turning right
``cmu_01_01``             CMU mocap 01_01, 4 s at 120 fps, all 31 joints incl.
                          fingers and thumbs (frames 360-839 of the original)
``jump``, ``kick``,       DeepMimic humanoid3d jump (1.77 s, 60 fps), kick (1.53 s)
``punch``                 and punch (2.13 s); used, with walk and run, to calibrate
                          the model (docs/model.md)
========================  =====================================================

Sources and licences: ``snnctl/motion/data/ATTRIBUTION.md``.

Examples
--------
>>> list_bundled()[:3]
['0walk_forward', 'cmu_01_01', 'jump']
>>> load_bundled("run").n_frames
25
"""

from __future__ import annotations

import difflib
from importlib import resources
from typing import TYPE_CHECKING

from snnctl.errors import MotionError

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable

    from snnctl.motion.model import Motion

__all__ = ["list_bundled", "load_bundled", "bundled_path", "BUNDLED"]

BUNDLED = {
    "walk": "humanoid3d_walk.txt",
    "run": "humanoid3d_run.txt",
    "0walk_forward": "walker_0walk_forward.txt",
    "turn_left0": "walker_turn_left0.txt",
    "turn_left1": "walker_turn_left1.txt",
    "turn_right0": "walker_turn_right0.txt",
    "turn_right1": "walker_turn_right1.txt",
    "cmu_01_01": "cmu_01_01.bvh",
    "jump": "humanoid3d_jump.txt",
    "kick": "humanoid3d_kick.txt",
    "punch": "humanoid3d_punch.txt",
}


def list_bundled() -> list[str]:
    """Names of the bundled clips, sorted.

    Examples
    --------
    >>> list_bundled()[:4], "walk" in list_bundled()
    (['0walk_forward', 'cmu_01_01', 'jump', 'kick'], True)
    """
    return sorted(BUNDLED)


def bundled_path(name: str) -> Traversable:
    """Path of the bundled clip ``name`` inside the installed package.

    Examples
    --------
    >>> bundled_path("cmu_01_01").name
    'cmu_01_01.bvh'
    >>> bundled_path("wlak")
    Traceback (most recent call last):
    ...
    snnctl.errors.MotionError: no bundled clip 'wlak'; did you mean walk? (bundled: 0walk_forward, cmu_01_01, ...
    """
    try:
        fname = BUNDLED[name]
    except (KeyError, TypeError):
        close = difflib.get_close_matches(str(name), list(BUNDLED), n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise MotionError(f"no bundled clip {name!r}{hint} (bundled: {', '.join(list_bundled())})") from None
    return resources.files("snnctl.motion.data") / fname


def load_bundled(name: str) -> Motion:
    """Load the bundled clip ``name`` as a :class:`~snnctl.motion.model.Motion` named ``name``.

    Examples
    --------
    >>> m = load_bundled("walk")
    >>> m.name, m.n_frames, m.n_dofs, round(m.fps)
    ('walk', 39, 31, 30)
    """
    from snnctl.motion.load import load_motion

    with resources.as_file(bundled_path(name)) as path:
        return load_motion(path, name=name)
