"""What every export format needs from a controller file entry: its graph, its model, its own input, its file name."""

from __future__ import annotations

import hashlib
import unicodedata
from collections.abc import Iterable
from typing import Any

import numpy as np

from snnctl.errors import ExportError

__all__ = ["entry_graph", "entry_target", "script_drive", "safe_name", "export_file_names", "INDEX"]

#: The index an export writes next to its files: which file holds which DOF's controller.
INDEX = "snnctl-export.json"


def entry_graph(entry: Any) -> Any:
    """The network graph of a :class:`~snnctl.search.ControllerEntry` (word, seed and continuous genes).

    Examples
    --------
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

    Examples
    --------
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

    Examples
    --------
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
    """A file name for a DOF: letters, digits, ``.``, ``-`` and ``_`` kept, anything else ``_``; no leading dot or
    dash (a hidden file, an option to a shell command).

    Examples
    --------
    >>> safe_name("RightKnee.z"), safe_name("a/b c"), safe_name("..")
    ('RightKnee.z', 'a_b_c', 'dof')
    """
    out = "".join(ch if (ch.isalnum() and ch.isprintable()) or ch in "._-" else "_" for ch in dof).lstrip(".-")
    return out.rstrip(".") or "dof"


#: Names Windows gives to devices, whatever the extension (``NUL.z.py`` is the null device there).
_DEVICES = {"CON", "PRN", "AUX", "NUL", *(f"COM{i}" for i in range(10)), *(f"LPT{i}" for i in range(10))}
_MAX_BYTES = 200  # of a name before its suffix; file systems allow 255


def _digest(dof: str) -> str:
    return hashlib.sha256(dof.encode("utf-8", "surrogatepass")).hexdigest()[:8]


def _key(name: str) -> str:
    """What a case-insensitive, normalising file system (macOS, Windows) compares."""
    return unicodedata.normalize("NFC", name).casefold()


def export_file_names(dofs: Iterable[str], suffix: str) -> dict[str, str]:
    """The file name of each DOF's export (``suffix`` included), stable and distinct.

    A DOF whose name is already a plain file name keeps it (``RightKnee.z.nir``). Any other (``Hips:x``, a name
    with a slash, a quote, a space or a newline, one that is too long, a Windows device name, or the name of
    the export's index) becomes :func:`safe_name` of it plus ``-`` and eight hex digits of the SHA-256 of the
    whole name. Names that collide after sanitising (``A#``, ``A$`` and ``A_``) are made unique this way rather
    than refused: every DOF of a controller file can be exported in one go, and a DOF's file name depends on
    that DOF alone, not on which other DOFs are exported with it, so it stays the same from one export to the
    next. The index (:data:`INDEX`) the export writes maps each file back to its DOF, as do the files' own
    metadata. Two names that would still be one file on a case-insensitive file system (``Knee.z``, ``knee.z``)
    are refused with :class:`ExportError`.

    Examples
    --------
    >>> names = export_file_names(["RightKnee.z", "A#", "A$", "A_"], ".py")
    >>> names["RightKnee.z"], names["A_"], names["A#"] != names["A$"], names["A#"].startswith("A_-")
    ('RightKnee.z.py', 'A_.py', True, True)
    """
    out: dict[str, str] = {}
    seen: dict[str, str] = {}
    for dof in dofs:
        stem = safe_name(dof)
        plain = (stem == dof and stem.split(".")[0].upper() not in _DEVICES and len(stem.encode()) <= _MAX_BYTES
                 and _key(stem + suffix) != _key(INDEX))
        if not plain:
            while len(stem.encode("utf-8", "surrogatepass")) > _MAX_BYTES:
                stem = stem[:-1]
            stem = f"{stem}-{_digest(dof)}"
        name = stem + suffix
        other = seen.get(_key(name))
        if other is not None:
            raise ExportError(f"DOFs {other!r} and {dof!r} would be written to one file {name!r} (file names that "
                              "differ only in case are one file on macOS and Windows); export them into separate "
                              "folders with --dof")
        seen[_key(name)] = dof
        out[dof] = name
    return out
