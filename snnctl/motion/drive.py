"""The drive: the desired-angle signal θd a controller receives, made from the trigger points alone.

The paper's Algorithm 1 gives the controller a **staircase**: from trigger k to trigger k + 1 the target is the
angle at trigger k + 1 (:func:`snnctl.motion.target_staircase`). The staircase keeps only *where* the joint
goes next and drops *when* it must be there: the time of the next trigger, which every interpolator through the
same points uses. A controller driven by it cannot know how long a segment is, so it moves every segment of the
same amplitude with the same time course. We measured what that costs (``docs/model.md``, "The drive"): the
best possible such response — a free per-DOF shape h(τ) of the time since the trigger, fitted by least squares
on the very clip it is scored on, each segment starting exactly at its trigger — beats PCHIP on only 29 % of the
257 held-out DOFs and linear on 22 %; with a free shape per amplitude quartile, 55 % and 45 %. The same free
shape of the *fraction* of the segment, h(τ / T), beats them on 90 % and 97 %.

So snnctl's default drive gives the network the same information as the interpolators: θd is the **PCHIP**
interpolant through the trigger points (``"pchip"``; ``"linear"`` is the piecewise-linear one), read
``lead`` seconds ahead, so that the controller's own delay (a few tens of milliseconds of spikes and pool
integration) lands it on the trigger at the trigger's time. The SNN still makes the motion: θ is the integral
of motor-neuron spikes, driven by the error θd − θ through facilitating, range-adapting synapses, so its
velocity is smooth where the interpolant's has corners (linear at every trigger, PCHIP at the knots) and it
deviates from the interpolant exactly as the fitted dynamics make it. ``"staircase"`` with lead 0 is
Algorithm 1 as printed; the paper's search (``--search paper``) uses it.

The lead of 0.03 s was chosen on the calibration clips (walk and jump: 0, 0.015, 0.03 and 0.05 s measured;
``docs/model.md``).

Examples
--------
>>> import numpy as np
>>> from snnctl.motion import Triggers
>>> tr = Triggers(np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 0.0]), np.array([0, 10, 20]))
>>> t = np.array([0.0, 0.5, 1.0, 1.5])
>>> drive_signal(tr, t, "staircase").tolist()
[1.0, 1.0, 0.0, 0.0]
>>> drive_signal(tr, t, "linear").tolist()
[0.0, 0.5, 1.0, 0.5]
>>> drive_signal(tr, t, "linear", lead=0.5).tolist()
[0.5, 1.0, 0.5, 0.0]
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from snnctl.errors import ParameterError

if TYPE_CHECKING:
    from snnctl.motion.triggers import Triggers

__all__ = ["DRIVES", "DEFAULT_DRIVE", "DEFAULT_LEAD", "MAX_LEAD", "drive_signal", "check_drive"]

#: The drive signals, by name: Algorithm 1's staircase, or an interpolant through the same trigger points.
DRIVES = ("staircase", "pchip", "linear")
#: The default drive (the ``refine`` search's).
DEFAULT_DRIVE = "pchip"
#: The default lead (s): how far ahead the interpolant is read.
DEFAULT_LEAD = 0.03
#: The largest lead allowed (s).
MAX_LEAD = 0.5


def check_drive(drive: Any, lead: Any) -> tuple[str, float]:
    """``(drive, lead)`` checked: a name in :data:`DRIVES` and a lead from 0 to :data:`MAX_LEAD` seconds.

    >>> check_drive("pchip", 0.03)
    ('pchip', 0.03)
    """
    if drive not in DRIVES:
        raise ParameterError(f"drive {drive!r} is unknown; allowed: {', '.join(DRIVES)}")
    if isinstance(lead, bool) or not isinstance(lead, (int, float)) or not math.isfinite(lead) \
            or not 0.0 <= lead <= MAX_LEAD:
        raise ParameterError(f"lead {lead!r} is out of range; allowed: 0 to {MAX_LEAD} seconds")
    return str(drive), float(lead)


def drive_signal(triggers: Triggers, t: ArrayLike, drive: str = "staircase", lead: float = 0.0) -> np.ndarray:
    """The desired angle θd at times ``t`` (same clock as ``triggers``), read ``lead`` seconds ahead.

    ``"staircase"``: the angle at the next trigger (Algorithm 1); ``"pchip"`` / ``"linear"``: the
    interpolant through the triggers. Before the first trigger and after the last, the end values hold.
    """
    from snnctl.motion.baselines import linear, pchip
    from snnctl.motion.triggers import target_staircase

    drive, lead = check_drive(drive, lead)
    t = np.asarray(t, dtype=float) + lead
    if drive == "staircase":
        return target_staircase(triggers, t)
    return pchip(triggers, t) if drive == "pchip" else linear(triggers, t)
