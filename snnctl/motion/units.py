"""Length units: how many metres one file unit is, and a motion converted to metres (for glTF, which is metres).

A motion's lengths (joint offsets, root and joint positions) are in its file's unit. DeepMimic and glTF fix it
(metres, :attr:`Motion.length_unit_m` is 1.0); BVH and CSV do not say. For those, :func:`length_unit` takes the
known unit among :data:`LENGTH_UNITS` that brings the skeleton's size nearest to a human's 1.7 m, by ratio:

========  ===================  ===============================================================================
name      metres per unit      a skeleton (its rest pose's largest extent) is taken to be in it when it spans
========  ===================  ===============================================================================
``m``     1                    under 7.2 units
``cmu``   0.0254 / 0.45        7.2 – 45 units: CMU's ASF/AMC unit, which the CMU BVH conversions keep (CMU's
                               FAQ: multiply by (1 / 0.45) × 2.54 / 100 to get metres); ``cmu_01_01`` spans 26
``inch``  0.0254               45 – 107 units
``cm``    0.01                 107 – 538 units (Mixamo, MotionBuilder)
``mm``    0.001                over 538 units
========  ===================  ===============================================================================

The boundaries are the geometric means of the neighbours' heights, so the choice is the nearest unit by ratio.
Where a file's unit is known, it is used; an explicit unit (a name above, or a positive number of metres per
file unit) overrides both, for a skeleton that is not human-sized or a glTF file written in centimetres.
BVH output keeps the input's units: only glTF output is converted (:func:`~snnctl.motion.gltf.write_gltf`).

Examples
--------
>>> from snnctl.motion import load_bundled
>>> u = length_unit(load_bundled("cmu_01_01"))
>>> u.name, round(u.metres, 6)
('cmu', 0.056444)
>>> length_unit(load_bundled("walk")).name
'm'
>>> round(parse_length_unit("2.5"), 3), parse_length_unit("cm")
(2.5, 0.01)
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from snnctl.errors import ParameterError

if TYPE_CHECKING:
    from snnctl.motion.model import Motion, Skeleton

__all__ = ["LENGTH_UNITS", "LengthUnit", "HUMAN_HEIGHT_M", "parse_length_unit", "guess_length_unit", "length_unit",
           "to_metres", "skeleton_size"]

#: Known length units, metres per unit (``cmu``: CMU motion capture's ASF unit, 1 / 0.45 inch).
LENGTH_UNITS: dict[str, float] = {"m": 1.0, "cm": 0.01, "mm": 0.001, "inch": 0.0254, "cmu": 0.0254 / 0.45}

#: The height the guess aims at (metres): a skeleton is taken to be in the unit that makes it nearest this tall.
HUMAN_HEIGHT_M = 1.7

_ALLOWED = "m, cm, mm, inch, cmu (CMU's ASF unit, 1/0.45 inch) or a positive number of metres per file unit"


class LengthUnit(NamedTuple):
    """A file's length unit: ``metres`` per unit, its ``name`` (``"custom"`` for a number) and why it was chosen.

    Examples
    --------
    >>> from snnctl.motion.datasets import load_bundled
    >>> unit = length_unit(load_bundled("walk"))
    >>> unit.metres, unit.name
    (1.0, 'm')
    >>> length_unit(load_bundled("walk"), "cm")
    LengthUnit(metres=0.01, name='cm', reason='given as cm')
    """

    metres: float
    name: str
    reason: str


def parse_length_unit(value: str | float) -> float:
    """Metres per file unit from a name of :data:`LENGTH_UNITS` or a positive number (of metres per unit).

    Examples
    --------
    >>> parse_length_unit("inch")
    0.0254
    >>> parse_length_unit("furlong")
    Traceback (most recent call last):
    ...
    snnctl.errors.ParameterError: length unit 'furlong' is unknown: give m, cm, mm, inch, cmu (CMU's ASF unit, \
1/0.45 inch) or a positive number of metres per file unit
    """
    if isinstance(value, str):
        text = value.strip()
        if text.lower() in LENGTH_UNITS:
            return LENGTH_UNITS[text.lower()]
        try:
            number = float(text) if len(text) <= 40 else math.nan
        except ValueError:
            raise ParameterError(f"length unit {value[:40]!r} is unknown: give {_ALLOWED}") from None
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        number = float(value)
    else:
        raise ParameterError(f"length unit {value!r} is unknown: give {_ALLOWED}")
    if not (math.isfinite(number) and 1e-9 <= number <= 1e9):
        raise ParameterError(f"length unit {value!r}: metres per file unit must be a finite number in "
                             f"[1e-9, 1e9]; give {_ALLOWED}")
    return number


def skeleton_size(skeleton: Skeleton) -> float:
    """The rest pose's largest extent along x, y or z, in file units (a standing figure's height, or a T-pose's
    arm span, which is about the same for a human; the axis need not be y).

    Examples
    --------
    >>> from snnctl.motion import load_bundled
    >>> round(skeleton_size(load_bundled("walk").skeleton), 3)
    1.489
    """
    rest = skeleton.rest_pose()
    return float(np.ptp(rest, axis=0).max()) if rest.size else 0.0


def guess_length_unit(skeleton: Skeleton) -> LengthUnit:
    """The unit of :data:`LENGTH_UNITS` that makes ``skeleton`` nearest :data:`HUMAN_HEIGHT_M` tall, by ratio.

    Examples
    --------
    >>> from snnctl.motion import load_bundled
    >>> guess_length_unit(load_bundled("cmu_01_01").skeleton).reason
    "the skeleton spans 26.1 file units; CMU's ASF unit (0.0564 m) makes it 1.47 m, nearest a human's 1.7 m"
    """
    size = skeleton_size(skeleton)
    if not size > 0:
        return LengthUnit(1.0, "m", "the skeleton has no extent; its lengths are kept as metres")
    name = min(LENGTH_UNITS, key=lambda k: abs(math.log(size * LENGTH_UNITS[k] / HUMAN_HEIGHT_M)))
    metres = LENGTH_UNITS[name]
    label = {"m": "metres", "cm": "centimetres", "mm": "millimetres", "inch": "inches",
             "cmu": f"CMU's ASF unit ({metres:.3g} m)"}[name]
    return LengthUnit(metres, name, f"the skeleton spans {size:.3g} file units; {label} make{'s' * (name == 'cmu')} "
                      f"it {size * metres:.3g} m, nearest a human's {HUMAN_HEIGHT_M} m")


def length_unit(motion: Motion, override: str | float | None = None) -> LengthUnit:
    """The length unit of ``motion``: ``override`` if given, else the file format's, else :func:`guess_length_unit`.

    Examples
    --------
    >>> from snnctl.motion import load_bundled
    >>> length_unit(load_bundled("cmu_01_01"), "cm")
    LengthUnit(metres=0.01, name='cm', reason='given as cm')
    """
    if override is not None:
        metres = parse_length_unit(override)
        name = next((k for k, v in LENGTH_UNITS.items() if v == metres and isinstance(override, str)
                     and override.strip().lower() == k), "custom")
        return LengthUnit(metres, name, f"given as {override}")
    if motion.length_unit_m is not None:
        metres = float(motion.length_unit_m)
        name = next((k for k, v in LENGTH_UNITS.items() if v == metres), "custom")
        return LengthUnit(metres, name, "the file format's unit")
    return guess_length_unit(motion.skeleton)


def to_metres(motion: Motion, override: str | float | None = None) -> Motion:
    """``motion`` with its offsets and positions in metres (``length_unit_m`` 1.0), by :func:`length_unit`.

    Angles and times are unchanged; a motion already in metres is returned as it is.

    Examples
    --------
    >>> from snnctl.motion import load_bundled
    >>> m = to_metres(load_bundled("cmu_01_01"))
    >>> m.length_unit_m, round(skeleton_size(m.skeleton), 2)
    (1.0, 1.47)
    """
    metres = length_unit(motion, override).metres
    if metres == 1.0:
        return motion if motion.length_unit_m == 1.0 else dataclasses.replace(motion, length_unit_m=1.0)
    from snnctl.motion.model import Skeleton

    def scaled(offset: tuple[float, float, float]) -> tuple[float, float, float]:
        x, y, z = (float(v) * metres for v in offset)
        return x, y, z

    skeleton = Skeleton(tuple(dataclasses.replace(j, offset=scaled(j.offset)) for j in motion.skeleton.joints))
    assert motion.root_positions is not None and motion.joint_positions is not None  # set by Motion.__post_init__
    return dataclasses.replace(motion, skeleton=skeleton, root_positions=motion.root_positions * metres,
                               joint_positions={k: v * metres for k, v in motion.joint_positions.items()},
                               length_unit_m=1.0)
