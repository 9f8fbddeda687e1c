"""The in-betweens, by snnctl's own engine: the add-on's only use of snnctl, and so of anything outside Blender.

:func:`regenerate` loads the imported motion and the controller file with snnctl, makes each keyed DOF anew from
its keys with :func:`snnctl.search.synthesize.synthesize` (the controller follows its drive through the keys, as
``snnctl synthesize`` does) and writes the motion with those DOFs replaced; every other DOF, the root and the
frame times stay the motion's. The add-on imports that file with Blender's own importer, so a regenerated
bone turns exactly as an imported one would.

snnctl runs inside Blender's Python. Blender bundles its own Python (3.11 for Blender 4.2 to 4.5), which has no
snnctl: :func:`snnctl_or_error` says what to install, or which folder to name in the add-on's preferences.
"""

from __future__ import annotations

import importlib
import site
import sys
from pathlib import Path

__all__ = ["SnnctlMissing", "EngineError", "LIBRARY", "add_search_path", "snnctl_or_error", "regenerate"]

#: ``controllers=LIBRARY``: snnctl's shipped controller library (a controller per kind of joint, chosen by each
#: DOF's joint name, in units of its own keys' range: :mod:`snnctl.search.library`) instead of a controller file.
LIBRARY = "library"


class SnnctlMissing(RuntimeError):
    """snnctl cannot be imported in Blender's Python; the message says what to install."""


class EngineError(RuntimeError):
    """snnctl refused an input (a controller file, a motion, a key): its own message, for the operator to show."""


def add_search_path(folder: str) -> None:
    """Add a folder holding snnctl (a venv's ``site-packages`` or a source checkout) to ``sys.path``.

    ``site.addsitedir`` also runs the folder's ``.pth`` files, so an editable install (``pip install -e``) of
    snnctl in that venv is found too.
    """
    if folder and folder not in sys.path:
        site.addsitedir(folder)
        importlib.invalidate_caches()


def snnctl_or_error() -> object:
    """The snnctl package, or :class:`SnnctlMissing` naming the command that installs it into this Python."""
    try:
        return importlib.import_module("snnctl")
    except ImportError as exc:
        raise SnnctlMissing(
            f"snnctl is not importable in Blender's Python ({sys.executable}, Python "
            f"{sys.version_info[0]}.{sys.version_info[1]}): {exc}. Install it there with "
            f'"{sys.executable}" -m pip install snnctl, or install snnctl into a venv of the same Python '
            "version and give its site-packages folder in the add-on's preferences (snnctl path)") from None


def regenerate(motion_path: str, controllers: str, keys: dict, out_path: str) -> dict:
    """Write ``motion_path``'s motion to ``out_path`` with each DOF of ``keys`` made anew from its keys.

    Parameters
    ----------
    motion_path : str
        The motion file the armature was imported from (a reconstruction: BVH or glTF).
    controllers : str
        The controller file, or :data:`LIBRARY` for snnctl's shipped controller library.
    keys : dict
        DOF → ``(times, values)``: seconds from the motion's first frame, radians (file units for a position).
    out_path : str
        Where to write the regenerated motion (same format as ``motion_path``).

    Returns
    -------
    dict
        The synthesis report's per-DOF rows (``keyframe_error_deg``: mean |θ − key| at the keys).

    Raises
    ------
    SnnctlMissing
        snnctl is not importable.
    EngineError
        A controller file, motion or key that snnctl refuses, with snnctl's message.
    """
    snnctl_or_error()
    from snnctl.errors import SnnctlError

    try:
        return _regenerate(motion_path, controllers, keys, out_path)
    except SnnctlError as exc:
        raise EngineError(str(exc)) from None


def _regenerate(motion_path: str, controllers: str, keys: dict, out_path: str) -> dict:
    import numpy as np

    from snnctl.errors import SearchError
    from snnctl.motion.load import load_motion, save_motion
    from snnctl.search import load_controllers
    from snnctl.search.synthesize import synthesize

    cs = None if controllers == LIBRARY else load_controllers(controllers)
    motion = load_motion(motion_path)
    # a key on the first or last frame comes back from the F-curve a rounding error outside the motion (glTF
    # stores float32 times); within half a frame it is on that frame
    half = 0.5 / motion.fps
    keyed = {}
    for d, (t, v) in keys.items():
        t = np.asarray(t, float)
        t = np.where((t < 0) & (t > -half), 0.0, np.where((t > motion.duration) & (t < motion.duration + half),
                                                          motion.duration, t))
        keyed[d] = (t, np.asarray(v, float))
    if cs is None:  # the library: each keyed DOF's kind of joint, in units of its keys' range
        from snnctl.search.library import library_controllers

        cs = library_controllers(keyed)
    new, report = synthesize(cs, keyed, motion, duration=motion.duration, fps=motion.fps,
                             name=Path(motion_path).stem)
    if new.n_frames != motion.n_frames:  # synthesize samples [0, duration] at fps: the motion's own frames
        raise SearchError(f"{motion_path}: the regenerated motion has {new.n_frames} frames, the file "
                          f"{motion.n_frames}; its frames are not evenly spaced at {motion.fps:g} fps")
    angles = motion.angles.copy()
    for d in keyed:
        i = motion.dof_index(d)
        angles[:, i] = new.angles[:, i]
    save_motion(motion.with_angles(angles), out_path)
    return report["dofs"]
