"""One DOF's fitting problem as plain data: the time grid, the reference, the triggers, the target, the scale.

The controller runs on a fixed grid of the model's time step (``params.dt``: one ``dt`` for the model, the
search, the studio and resampling) from the clip's start. The reference angle is resampled onto it (linear
interpolation between frames), the trigger points of Algorithm 1 are found on the frames (``trigger_mode``:
exact, robust, or by default ``auto``, which picks the robust variant for a track whose measured noise would
otherwise put a trigger every few frames; see :func:`snnctl.motion.choose_trigger_mode`), and the target is
the controller's drive on the grid (``drive``, ``lead``, ``ease``; see :mod:`snnctl.motion.drive`): by default
the eased interpolant through the triggers read 30 ms ahead, its ease fitted on this reference (a family: on
all its members) unless given, or Algorithm 1's staircase as printed (``"staircase"``).

Every kind of task answers the same :class:`Task` interface, so the search never asks which kind it holds: a
:class:`DofTask` is a family of one (its ``members`` are itself), a :class:`FamilyTask` fits one DOF over several
motions, and screening windows (:class:`snnctl.search.screen.WindowedTask`) are a view of one clip, scored on its
``windows`` instead of the whole clip.

``scale`` is the DOF's range (max - min of the reference, radians): a controller fitted on this task works
in units of it (see ``docs/model.md``, "Range-normalised units"), and keeps it when it drives another motion.

Examples
--------
>>> from snnctl.motion import load_bundled
>>> task = make_task(load_bundled("walk"), "RightKnee.z")
>>> float(task.t[1] - task.t[0]), task.t.shape == task.reference.shape == task.target.shape
(0.001, True)
>>> round(task.scale, 3) == round(task.range, 3), task.trigger_mode, task.drive
(True, 'exact', 'ease')
>>> task.ease == fit_ease([(task.triggers, task.t, task.reference)])
True
>>> paper = with_drive(task, "staircase", 0.0)
>>> bool(paper.target[0] == task.triggers.values[1])
True
>>> task.members == (task,), task.windows, is_clip(task)
(True, (), True)
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np

from snnctl.errors import MotionError, ParameterError
from snnctl.motion import Motion, Triggers, resample
from snnctl.motion.clean import still_tolerance
from snnctl.motion.drive import DEFAULT_DRIVE, DEFAULT_LEAD, check_drive, check_ease, drive_signal, fit_ease
from snnctl.motion.error import FLAT_RANGE
from snnctl.motion.triggers import TRIGGER_MODES, choose_trigger_mode, detect_triggers
from snnctl.sim import DEFAULT_PARAMS, Params

__all__ = ["Task", "is_clip", "DofTask", "FamilyTask", "make_task", "make_family_task", "task_from_track", "with_drive",
           "EASE_POLICIES", "check_ease_policy", "shared_ease", "directional_ease", "coarticulated_ease",
           "with_ease_policy"]

#: How :func:`snnctl.search.fit_character` chooses the eased drive's tangents, besides given numbers.
EASE_POLICIES = ("own", "directional", "shared", "coarticulated")


class Task(Protocol):
    """What the search asks of a task of any kind: :class:`DofTask`, :class:`FamilyTask` or a screening view.

    ``members`` are the clips it fits at once (a family's members; one clip is a family of one, ``(self,)``),
    ``windows`` the parts of a clip it is scored on (``()``: the whole clip; a family's are its members' own),
    and ``with_members`` the same task made of other members (one clip: the one member given). The search
    reads the clip's attributes (``t``, ``reference``, ``triggers``, ``target``, ``dt``, the drive) from a task
    of any kind; a family's are its first member's.
    """

    @property
    def dof(self) -> str: ...

    @property
    def scale(self) -> float: ...

    @property
    def members(self) -> tuple[Any, ...]: ...

    @property
    def windows(self) -> tuple[Any, ...]: ...

    def with_members(self, members: tuple[Any, ...]) -> Any: ...


def is_clip(task: Task) -> bool:
    """Whether ``task`` is one clip (a family of one: its only member is itself) rather than a family.

    >>> from snnctl.motion import load_bundled
    >>> walk = load_bundled("walk")
    >>> is_clip(make_task(walk, "RightKnee.z")), is_clip(make_family_task([walk], "RightKnee.z"))
    (True, False)
    """
    members = task.members
    return len(members) == 1 and members[0] is task


@dataclass(frozen=True, eq=False)
class DofTask:
    """Everything the search needs for one DOF (picklable, so it travels to worker processes)."""

    dof: str
    t: np.ndarray
    reference: np.ndarray
    triggers: Triggers
    target: np.ndarray
    dt: float
    scale: float
    trigger_mode: str = "given"
    drive: str = DEFAULT_DRIVE
    lead: float = DEFAULT_LEAD
    ease: tuple[float, ...] | None = None  # the "ease" drive's tangents (None for the other drives)

    @property
    def range(self) -> float:
        """max - min of the reference (radians)."""
        return float(np.ptp(self.reference))

    @property
    def members(self) -> tuple[DofTask]:
        """A single clip is a family of one."""
        return (self,)

    @property
    def windows(self) -> tuple[()]:
        """Scored on the whole clip: no windows."""
        return ()

    def with_members(self, members: tuple[Any, ...]) -> Any:
        """The one member given (a family of one is that member)."""
        (member,) = members
        return member


def task_from_track(dof: str, times: Any, values: Any, *, params: Params = DEFAULT_PARAMS,
                    triggers: Triggers | None = None, trigger_mode: str = "auto", still: float = FLAT_RANGE,
                    scale: float | None = None, drive: str = DEFAULT_DRIVE, lead: float = DEFAULT_LEAD,
                    ease: Any = None) -> DofTask:
    """Build a :class:`DofTask` from one angle track (frame ``times`` and ``values`` in radians).

    ``still`` (radians): a track whose range is at or below it does not move and raises :class:`MotionError`.
    ``scale`` defaults to the track's range; pass a controller's own scale to drive it on another track.
    ``drive``, ``lead`` and ``ease``: the signal θd (:func:`snnctl.motion.drive_signal`); the ``"ease"``
    drive's ``ease`` defaults to the one fitted on this track (:func:`snnctl.motion.drive.fit_ease`): pass a
    controller's own to drive it on another track.
    """
    dt = params.dt
    drive, lead = check_drive(drive, lead)
    ease = None if drive == "ease" and ease is None else check_ease(drive, ease)
    if trigger_mode not in TRIGGER_MODES:
        raise ParameterError(f"trigger mode {trigger_mode!r} is unknown; allowed: {', '.join(TRIGGER_MODES)}")
    times = np.asarray(times, dtype=float)
    values = np.asarray(values, dtype=float)
    if np.ptp(values) <= max(still, FLAT_RANGE):
        raise MotionError(f"DOF {dof!r} does not move: it never moves more than "
                          f"{np.degrees(max(still, FLAT_RANGE)):.3g}° (range {np.degrees(np.ptp(values)):.3g}°); "
                          "there is nothing to fit")
    if triggers is None:
        if trigger_mode == "auto":
            trigger_mode = choose_trigger_mode(times, values)
        triggers = detect_triggers(times, values, mode=trigger_mode)
    else:
        trigger_mode = "given"
    t_grid, ref = resample(times, values, dt)
    t0 = times[0]
    shifted = Triggers(triggers.times - t0, triggers.values, triggers.indices)
    if drive == "ease" and ease is None:
        ease = fit_ease([(shifted, t_grid - t_grid[0], ref)])
    target = drive_signal(shifted, t_grid - t_grid[0], drive, lead, ease)
    scale = float(np.ptp(ref)) if scale is None else float(scale)
    if not (np.isfinite(scale) and scale > 0):
        raise MotionError(f"DOF {dof!r}: scale {scale!r} is not a positive number of radians")
    return DofTask(dof=dof, t=t_grid - t_grid[0], reference=ref, triggers=shifted, target=target, dt=dt,
                   scale=scale, trigger_mode=trigger_mode, drive=drive, lead=lead, ease=ease)


def _fit_ease_of(tasks: Any, *, directional: bool = False, coarticulated: bool = False) -> tuple[float, ...]:
    return fit_ease([(m.triggers, m.t, m.reference) for m in tasks], directional=directional,
                    coarticulated=coarticulated)


def check_ease_policy(ease: Any, drive: str) -> str | tuple[float, ...]:
    """``ease`` checked for a fit with ``drive``: ``"own"`` (also for ``None``), ``"directional"``, ``"shared"``,
    ``"coarticulated"`` or two, four or six numbers.

    >>> check_ease_policy(None, "ease"), check_ease_policy("shared", "ease"), check_ease_policy([0, 1], "ease")
    ('own', 'shared', (0.0, 1.0))
    """
    if ease is None or (isinstance(ease, str) and ease == "own"):
        return "own"
    if drive != "ease":
        raise ParameterError(f"ease {ease!r} belongs to the 'ease' drive only; this fit's drive is {drive!r}")
    if isinstance(ease, str):
        if ease not in EASE_POLICIES:
            raise ParameterError(f"ease {ease!r} is unknown; allowed: {', '.join(EASE_POLICIES)} or two, four or "
                                 "six numbers (snnctl.motion.drive.check_ease)")
        return ease
    pair = check_ease("ease", ease)
    assert pair is not None  # the 'ease' drive's check returns the numbers or raises
    return pair


def directional_ease(task: Any) -> tuple[float, ...]:
    """A task's ease with a pair of tangents per direction (rising segments, falling ones), fitted on its motion
    (a family's pooled over its members): :func:`snnctl.motion.drive.fit_ease` with ``directional=True``."""
    return _fit_ease_of(task.members, directional=True)


def coarticulated_ease(task: Any) -> tuple[float, ...]:
    """A task's ease with a pair per direction and the co-articulation gains, fitted on its motion (a family's
    pooled over its members): :func:`snnctl.motion.drive.fit_ease` with ``coarticulated=True``."""
    return _fit_ease_of(task.members, coarticulated=True)


def with_ease_policy(task: Any, policy: Any) -> Any:
    """``task`` with its eased drive's tangents chosen by ``policy`` (:func:`check_ease_policy`): ``"own"``
    (and ``"shared"`` for a task alone) keeps the pair fitted on it, ``"directional"`` and ``"coarticulated"``
    fit theirs on its motion (a family's pooled over its members), numbers are used as they are. A task whose
    drive is not ``"ease"`` is returned as it is."""
    policy = check_ease_policy(policy, "ease")
    if task.members[0].drive != "ease" or policy in ("own", "shared"):
        return task
    if policy == "directional":
        return with_drive(task, "ease", task.lead, directional_ease(task))
    if policy == "coarticulated":
        return with_drive(task, "ease", task.lead, coarticulated_ease(task))
    return with_drive(task, "ease", task.lead, policy)


def shared_ease(tasks: Any) -> tuple[float, ...]:
    """One ease for many DOFs: the least-squares fit pooled over every task (a family: every member).

    Each track counts in units of its own range, as the ERR does, so a small DOF weighs as much as a large
    one (in radians the hips and the root would decide for the fingers).

    >>> from snnctl.motion import load_bundled
    >>> walk = load_bundled("walk")
    >>> tasks = [make_task(walk, d) for d in ("RightKnee.z", "RightHip.z")]
    >>> ease = shared_ease(tasks)
    >>> len(ease), all(0 <= m <= 3 for m in ease)
    (2, True)
    """
    tracks = []
    for task in tasks:
        for m in task.members:
            r = float(np.ptp(m.reference)) or 1.0
            tracks.append((Triggers(m.triggers.times, np.asarray(m.triggers.values) / r, m.triggers.indices),
                           m.t, np.asarray(m.reference) / r))
    return fit_ease(tracks)


def with_drive(task: Any, drive: str, lead: float, ease: Any = None) -> Any:
    """``task`` (a :class:`DofTask` or :class:`FamilyTask`) with its target remade from the drive ``drive``.

    For the ``"ease"`` drive, ``ease`` defaults to the task's own when it has one, else to the one fitted on
    its reference (a family: pooled over its members, one ease for all).
    """
    drive, lead = check_drive(drive, lead)
    ease = None if drive == "ease" and ease is None else check_ease(drive, ease)
    if drive == "ease" and ease is None:  # keep the one ease all members share (only "ease" tasks have one)
        own = {m.ease for m in task.members}
        ease = own.pop() if len(own) == 1 and None not in own else _fit_ease_of(task.members)
    return task.with_members(tuple(_clip_with_drive(m, drive, lead, ease) for m in task.members))


def _clip_with_drive(task: DofTask, drive: str, lead: float, ease: Any) -> DofTask:
    if task.drive == drive and task.lead == lead and task.ease == ease:
        return task
    return replace(task, drive=drive, lead=lead, ease=ease,
                   target=drive_signal(task.triggers, task.t, drive, lead, ease))


def make_task(motion: Motion, dof: str, *, params: Params = DEFAULT_PARAMS, triggers: Triggers | None = None,
              trigger_mode: str = "auto", scale: float | None = None, drive: str = DEFAULT_DRIVE,
              lead: float = DEFAULT_LEAD, ease: Any = None) -> DofTask:
    """Build the :class:`DofTask` of DOF ``dof`` of ``motion``.

    Parameters
    ----------
    motion : snnctl.motion.Motion
    dof : str
        DOF name, e.g. ``"RightKnee.z"`` (an unknown name raises ``UnknownDOFError`` with close matches).
    params : Params
        The model parameters; their ``dt`` is the grid step.
    triggers : snnctl.motion.Triggers, optional
        Trigger points (times on the motion's clock); found with Algorithm 1 when omitted.
    trigger_mode : {"auto", "exact", "robust"}
        Trigger detector when ``triggers`` is omitted (``task.trigger_mode`` tells which one ``auto`` chose).
    scale : float, optional
        The controller's unit in radians (default: the DOF's range on this motion).
    drive : {"ease", "pchip", "linear", "staircase"}
        The signal θd the controller receives (:mod:`snnctl.motion.drive`).
    lead : float
        How far ahead (s) the drive is read.
    ease : two or four floats, optional
        The ``"ease"`` drive's tangents (default: fitted on this DOF of ``motion``); a controller's own when it
        drives another motion.

    Raises
    ------
    MotionError
        If the DOF does not move: its range is at most :func:`snnctl.motion.clean.still_tolerance` of the clip.
    """
    values = motion.dof(dof)
    return task_from_track(dof, motion.times, values, params=params, triggers=triggers, trigger_mode=trigger_mode,
                           still=still_tolerance(motion), scale=scale, drive=drive, lead=lead, ease=ease)


@dataclass(frozen=True, eq=False)
class FamilyTask:
    """One DOF over several motions at once: a controller that serves every member.

    Its error is the mean of the members' errors (each member's ERR is relative to its own range, so every
    member counts alike); ``scale`` is the median of the members' ranges; the ``"ease"`` drive's ease is fitted
    on all members at once (one ease for all). The attributes of a single task
    (``t``, ``reference``, ``triggers``, ``target``) are those of the first member, so a :class:`FitResult`'s
    ``theta`` is the first member's reconstruction.
    """

    dof: str
    members: tuple
    scale: float

    @property
    def t(self) -> np.ndarray:
        return self.members[0].t

    @property
    def reference(self) -> np.ndarray:
        return self.members[0].reference

    @property
    def triggers(self) -> Triggers:
        return self.members[0].triggers

    @property
    def target(self) -> np.ndarray:
        return self.members[0].target

    @property
    def dt(self) -> float:
        return self.members[0].dt

    @property
    def trigger_mode(self) -> str:
        return self.members[0].trigger_mode

    @property
    def drive(self) -> str:
        return self.members[0].drive

    @property
    def lead(self) -> float:
        return self.members[0].lead

    @property
    def ease(self) -> tuple[float, ...] | None:
        return self.members[0].ease

    @property
    def range(self) -> float:
        """The first member's range (radians)."""
        return self.members[0].range

    @property
    def windows(self) -> tuple[()]:
        """A family is scored on its members, each on its own windows (``member.windows``)."""
        return ()

    def with_members(self, members: tuple[Any, ...]) -> FamilyTask:
        """The family of the same DOF and scale made of ``members``."""
        return replace(self, members=tuple(members))


def make_family_task(motions: Any, dof: str, *, params: Params = DEFAULT_PARAMS,
                     trigger_mode: str = "auto", drive: str = DEFAULT_DRIVE, lead: float = DEFAULT_LEAD) -> FamilyTask:
    """The :class:`FamilyTask` of DOF ``dof`` over ``motions`` (members where the DOF does not move are left out).

    Raises :class:`MotionError` if it moves in none of them.

    >>> from snnctl.motion import load_bundled
    >>> ft = make_family_task([load_bundled("turn_left0"), load_bundled("turn_right0")], "RightKnee.z")
    >>> len(ft.members), ft.scale > 0
    (2, True)
    """
    members: list[DofTask] = []
    reasons: list[str] = []
    for m in motions:
        try:
            members.append(make_task(m, dof, params=params, trigger_mode=trigger_mode, drive=drive, lead=lead))
        except MotionError as exc:
            reasons.append(f"{m.name}: {exc}")
    if not members:
        raise MotionError(f"DOF {dof!r} does not move in any motion of the family ({'; '.join(reasons)})")
    scale = float(np.median([t.range for t in members]))
    family = FamilyTask(dof=dof, members=tuple(replace(t, scale=scale) for t in members), scale=scale)
    if family.drive == "ease":  # one ease for all: remade from the members pooled
        family = with_drive(family, "ease", family.lead, _fit_ease_of(family.members))
    return family
