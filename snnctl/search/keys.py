"""The key file ``snnctl reconstruct`` writes beside its motion: the trigger points as sparse keys.

A reconstruction is a dense bake, one sample per frame. What made it is sparse: each controlled DOF's trigger
points (the keys) and the controller file (the in-betweener). The key file keeps both next to the motion, so an
animation tool can show the keys as editable keyframes and regenerate the in-betweens after a key is moved (the
Blender add-on in ``blender/`` does, see docs/blender.md).

Format (JSON)::

    {
      "format": "snnctl-keys",
      "schema": 1,
      "motion": "walk_reconstructed.bvh",   # the motion file beside it (its name, same folder)
      "controllers": "../walk.json",        # the controller file, relative to this file's folder
      "fps": 30.0,                          # the motion's frame rate; key times are seconds from its first frame
      "units": "rad",
      "keyframes": [{"time": 0.0, "dof": "RightKnee.z", "value": -0.249}, ...]
    }

It is a keyframe table too (:func:`snnctl.search.synthesize.read_keyframes` reads its ``"keyframes"``), so
``snnctl synthesize walk.json walk_reconstructed.keys.json --units rad -o new.bvh`` makes a motion from its keys.

Examples
--------
>>> import numpy as np
>>> data = keys_data({"Knee.z": (np.array([0.0, 0.5]), np.array([0.1, 0.7]))}, motion="rec.bvh",
...                  controllers="walk.json", fps=30.0)
>>> data["keyframes"][1]
{'time': 0.5, 'dof': 'Knee.z', 'value': 0.7}
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from snnctl._io import atomic_write_text
from snnctl._types import StrPath

__all__ = ["KEYS_FORMAT", "KEYS_SCHEMA", "keys_path", "keys_data", "reconstruction_keys", "write_keys"]

#: The ``"format"`` of a key file.
KEYS_FORMAT = "snnctl-keys"
#: The schema a key file is written with.
KEYS_SCHEMA = 1


def keys_path(motion_path: StrPath) -> Path:
    """The key file of a motion file: beside it, its suffix replaced by ``.keys.json``.

    >>> keys_path("out/walk_reconstructed.bvh").as_posix()
    'out/walk_reconstructed.keys.json'
    """
    p = Path(motion_path)
    return p.with_name(p.stem + ".keys.json")


def reconstruction_keys(report: dict[str, Any]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each reconstructed DOF's trigger points from a :func:`~snnctl.search.reconstruct` report (its tracks, or
    without the report's work its ``"triggers"``).

    Returns DOF → ``(times, values)``: seconds from the motion's first frame, radians.
    """
    triggers = ({d: tr["triggers"] for d, tr in report["tracks"].items()} if "tracks" in report
                else report["triggers"])
    return {d: (np.asarray(tr.times, float), np.asarray(tr.values, float)) for d, tr in triggers.items()}


def keys_data(keys: dict[str, tuple[Any, Any]], *, motion: str, controllers: str, fps: float) -> dict[str, Any]:
    """The JSON document of a key file (see the module docstring), DOFs sorted, each DOF's keys by time."""
    rows = [{"time": float(t), "dof": d, "value": float(v)}
            for d in sorted(keys) for t, v in zip(*keys[d])]
    return {"format": KEYS_FORMAT, "schema": KEYS_SCHEMA, "motion": motion, "controllers": controllers,
            "fps": float(fps), "units": "rad", "keyframes": rows}


def write_keys(motion_path: StrPath, keys: dict[str, tuple[Any, Any]], *, controllers_path: StrPath,
               fps: float) -> Path:
    """Write the key file of ``motion_path`` (:func:`keys_path`) atomically; returns its path.

    The controller file is recorded relative to the key file's folder (absolute if there is no relative path,
    as between two Windows drives), so the folder can move as a whole.
    """
    out = keys_path(motion_path)
    folder = out.resolve().parent
    try:
        ctl = Path(os.path.relpath(Path(controllers_path).resolve(), folder)).as_posix()
    except ValueError:
        ctl = Path(controllers_path).resolve().as_posix()
    data = keys_data(keys, motion=Path(motion_path).name, controllers=ctl, fps=fps)
    atomic_write_text(out, json.dumps(data, indent=1) + "\n")
    return out
