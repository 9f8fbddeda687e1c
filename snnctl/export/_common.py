"""What every export format needs from a controller file entry: its graph, its model, its own input."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["entry_graph", "entry_target", "script_drive", "safe_name"]


def entry_graph(entry: Any) -> Any:
    """The network graph of a :class:`~snnctl.search.ControllerEntry` (word, seed and continuous genes).

    >>> from snnctl.search import ControllerEntry
    >>> e = ControllerEntry("Knee.z", "net theta_d -> theta { bus + { ff eN => syn MN[1] } "
    ...                     "bus - { ff eN => syn MN[1] } }", None, None, (0.0, 1.0), (0.0, 0.5))
    >>> entry_graph(e).graph["genome"]
    [0, 0, 0, 0, 0, 1, 1]
    """
    from snnctl.lang import parse_word
    from snnctl.network import word_to_graph

    return word_to_graph(parse_word(entry.word, source=f"controller {entry.dof!r}"), seed=entry.seed,
                         gain=entry.gain, speed=entry.speed, scale=entry.scale)


def entry_target(entry: Any, dt: float, duration: float | None = None) -> tuple[np.ndarray, float]:
    """The controller's own input: its drive (staircase or interpolant) through its stored triggers, and θ0.

    The grid is ``n * dt`` from the first trigger up to the last (or ``duration``); θ0 is the first
    trigger's value.

    >>> from snnctl.search import ControllerEntry
    >>> e = ControllerEntry("Knee.z", "w", None, None, (0.0, 0.002, 0.004), (0.1, 0.2, 0.3))
    >>> target, theta0 = entry_target(e, 0.001)
    >>> target.tolist(), theta0
    ([0.2, 0.2, 0.3, 0.3, 0.3], 0.1)
    """
    from snnctl.motion import Triggers, drive_signal

    times = np.asarray(entry.trigger_times, dtype=float)
    values = np.asarray(entry.trigger_values, dtype=float)
    span = float(times[-1] - times[0]) if duration is None else float(duration)
    n = int(round(span / dt)) + 1
    t = np.arange(n) * dt
    tr = Triggers(times - times[0], values, np.full(len(times), -1))
    return (np.asarray(drive_signal(tr, t, entry.drive, entry.lead, getattr(entry, "ease", None)), dtype=float),
            float(values[0]))


def script_drive(entry: Any, dt: float) -> np.ndarray | None:
    """The drive a standalone script embeds: :func:`entry_target`'s samples, or ``None`` for Algorithm 1's
    staircase (lead 0), which the script computes from the triggers itself.

    >>> from snnctl.search import ControllerEntry
    >>> e = ControllerEntry("Knee.z", "w", None, None, (0.0, 0.002), (0.1, 0.2))
    >>> script_drive(e, 0.001) is None, script_drive(ControllerEntry("Knee.z", "w", None, None, (0.0, 0.002),
    ...                                                             (0.1, 0.2), drive="linear"), 0.001).tolist()
    (True, [0.1, 0.15000000000000002, 0.2])
    """
    if entry.drive == "staircase" and entry.lead == 0.0:
        return None
    return entry_target(entry, dt)[0]


def safe_name(dof: str) -> str:
    """A file name for a DOF: letters, digits, ``.``, ``-`` and ``_`` kept, anything else ``_``.

    >>> safe_name("RightKnee.z"), safe_name("a/b c")
    ('RightKnee.z', 'a_b_c')
    """
    out = "".join(ch if ch.isalnum() or ch in "._-" else "_" for ch in dof).strip(".")
    return out or "dof"
