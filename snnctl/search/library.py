"""The controller library: one controller per kind of joint, fitted on every clip the project bundles.

A user with a new character and a handful of keys gets in-betweens without fitting anything
(``snnctl synthesize --library KEYS``, ``snnctl reconstruct --library CLIP``): each DOF is driven by the
controller of its kind of joint (:func:`joint_kind`: knee, hip, elbow, spine, ...), found by its joint's name.

**How it is fitted** (:func:`build_library`, ``make library``). Every DOF that moves in the bundled clips
(:data:`TRAINING`: the five DeepMimic humanoid clips, the five walkers and the CMU 01_01 excerpt) is one
member of its kind's family (:class:`~snnctl.search.FamilyTask`), in units of its own keys' range: each
track is divided by the range of its trigger points' values, so a small DOF counts as much as a large one and
the controller works in the units it will meet (range-normalised units, docs/model.md). The default search
fits one controller per family (its genome, gains, lead and co-articulated ease, pooled over the members) and
one more for the fallback kind ``"any"`` on a sample of every DOF (:data:`FALLBACK_MEMBERS`).

**How it is used** (:func:`library_controllers`). A DOF takes its kind's controller, or the fallback's when
its name matches no kind or its kind has no controller; its ``scale`` (radians per controller unit) is the
range of its own keys, the same unit the library was fitted in. So a controller is the same response
whatever the joint's size; the drive through the new keys is the library controller's ease through them.

The library is shipped as ``snnctl/search/library.json`` (``format`` ``snnctl-library``, :data:`SCHEMA`);
``make library`` (:func:`rebuild`) fits it again, byte for byte, with the same seed and code.

Examples
--------
>>> joint_kind("LeftKnee.z"), joint_kind("RightUpLeg.x"), joint_kind("lhumerus.y"), joint_kind("Hips.z")
('knee', 'hip', 'shoulder', 'root')
>>> joint_kind("mixamorig:LeftForeArm.x"), joint_kind("Tail.x")
('elbow', 'any')
"""

from __future__ import annotations

import json
import os
import re
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from snnctl._io import atomic_write_text
from snnctl._types import StrPath
from snnctl._version import __version__
from snnctl.errors import ControllerFileError, MotionError, ParameterError
from snnctl.motion._text import read_text
from snnctl.spec import ControllerSpec

__all__ = ["FORMAT", "SCHEMA", "KINDS", "FALLBACK", "TRAINING", "FALLBACK_MEMBERS", "LIBRARY_PATH", "Library",
           "joint_kind", "joint_kinds", "build_library", "rebuild", "load_library", "save_library",
           "library_controllers", "library_to_data", "library_from_data", "main"]

FORMAT = "snnctl-library"
SCHEMA = 1
#: The library shipped with the package.
LIBRARY_PATH = Path(__file__).with_name("library.json")
#: The bundled clips the shipped library is fitted on.
TRAINING = ("walk", "run", "jump", "kick", "punch", "0walk_forward", "turn_left0", "turn_left1", "turn_right0",
            "turn_right1", "cmu_01_01")
#: The kind of a DOF whose joint's name matches no kind (or whose kind the library has no controller for).
FALLBACK = "any"
#: How many DOFs of all kinds the fallback controller is fitted on (evenly spaced in name order).
FALLBACK_MEMBERS = 48

#: ``(kind, pattern)`` in the order they are tried, on the joint's name in lower case with its side taken off
#: (``LeftKnee``, ``RightUpLeg``, ``lhumerus``, ``RThumb`` → ``knee``, ``upleg``, ``humerus``, ``thumb``). The
#: names cover the DeepMimic humanoid, the CMU BVH and ASF conventions, Mixamo and the usual rigs.
KINDS: tuple[tuple[str, str], ...] = (
    ("root", r"^(root|hips|pelvis|hip_?center|cog)$"),
    ("finger", r"finger|thumb|index|middle|ring|pinky|little"),
    ("toe", r"toe"),
    ("clavicle", r"collar|clavicle"),
    ("hip", r"^hip|upleg|upperleg|thigh|femur"),
    ("knee", r"knee|^leg$|lowerleg|shin|calf|tibia"),
    ("ankle", r"ankle|foot"),
    ("spine", r"spine|back|^ab|chest|torso|waist|thorax|abdomen|belly"),
    ("neck", r"neck"),
    ("head", r"head|skull"),
    ("elbow", r"elbow|forearm|lowerarm|radius"),
    ("shoulder", r"shoulder|^arm$|upperarm|humerus"),
    ("wrist", r"wrist|hand|carpal"),
)
_SIDE = re.compile(r"^(?i:left|right)[_ .-]?|^[LRlr](?=[A-Z_])|^[lr](?=(humerus|radius|wrist|hand|fingers|thumb|"
                   r"femur|tibia|foot|toes|clavicle|hipjoint)$)")


def _joint(dof: str) -> str:
    """The joint of a DOF name: everything before its channel and after a namespace (``LeftKnee.z`` →
    ``LeftKnee``, ``mixamorig:LeftLeg.x`` → ``LeftLeg``)."""
    joint = dof.rsplit(".", 1)[0] if "." in dof else dof
    return joint.rsplit(":", 1)[-1]


def joint_kind(dof: str, *, names: Iterable[str] = ()) -> str:
    """The kind of joint a DOF belongs to, by its joint's name (:data:`KINDS`), or :data:`FALLBACK`.

    ``names``: the other DOF names of the skeleton, when known. A joint named "shoulder" is then the collar
    bone (``clavicle``) if the same side also has an "arm" (the CMU BVH's ``LeftShoulder``, ``LeftArm``), and
    the ball joint of the upper arm otherwise (the DeepMimic humanoid's).

    >>> joint_kind("LeftShoulder.z"), joint_kind("LeftShoulder.z", names=["LeftShoulder.z", "LeftArm.z"])
    ('shoulder', 'clavicle')
    """
    joint = _joint(dof)
    side = _SIDE.match(joint)
    bare = (joint[side.end():] if side and side.end() < len(joint) else joint).lower()
    if bare == "shoulder" and side is not None:
        arm = side.group(0) + "Arm"
        if any(_joint(n).lower() == arm.lower() for n in names):
            return "clavicle"
    for kind, pattern in KINDS:
        if re.search(pattern, bare):
            return kind
    return FALLBACK


def joint_kinds(dof_names: Sequence[str]) -> dict[str, str]:
    """Every DOF's kind (:func:`joint_kind`), each told apart with the skeleton's other names.

    >>> joint_kinds(["LeftShoulder.z", "LeftArm.z", "LeftForeArm.z"])
    {'LeftShoulder.z': 'clavicle', 'LeftArm.z': 'shoulder', 'LeftForeArm.z': 'elbow'}
    """
    return {d: joint_kind(d, names=dof_names) for d in dof_names}


@dataclass(frozen=True)
class Library:
    """A controller per kind of joint, and what it was fitted on.

    ``kinds``: kind → :class:`~snnctl.spec.ControllerSpec` (its ``scale`` 1: one unit is a DOF's key range);
    ``errors``: kind → the family's mean per-sample ERR; ``members``: kind → the DOFs it was fitted on
    (``"clip:DOF"``); ``params``: the model parameters; ``search``: the search settings' record; ``pending``:
    the kinds an interrupted fit has not fitted yet (none in a complete library).
    """

    kinds: Mapping[str, ControllerSpec]
    errors: Mapping[str, float]
    members: Mapping[str, tuple[str, ...]]
    params: Mapping[str, Any]
    search: Mapping[str, Any]
    trained_on: tuple[str, ...] = TRAINING
    seed: int = 0
    snnctl_version: str = __version__
    skipped: Mapping[str, str] = field(default_factory=dict)
    pending: tuple[str, ...] = ()

    def spec_for(self, dof: str, *, names: Iterable[str] = ()) -> tuple[str, ControllerSpec]:
        """``(kind, spec)`` for a DOF: its kind's controller, else the fallback's."""
        kind = joint_kind(dof, names=names)
        if kind in self.kinds:
            return kind, self.kinds[kind]
        if FALLBACK not in self.kinds:
            raise ParameterError(f"DOF {dof!r} is of kind {kind!r}, which the library has no controller for, and "
                                 f"the library has no fallback ({FALLBACK!r}); kinds: {', '.join(self.kinds)}")
        return FALLBACK, self.kinds[FALLBACK]


def _unit_task(motion: Any, dof: str, trigger_mode: str) -> Any:
    """The DOF's task in units of its keys' range (its reference, keys and target divided by that range)."""
    from snnctl.motion.triggers import Triggers
    from snnctl.search.task import make_task, task_from_track

    task = make_task(motion, dof, trigger_mode=trigger_mode)
    r = float(np.ptp(task.triggers.values))
    if not r > 0.0:
        raise MotionError(f"DOF {dof!r}: its keys do not move")
    values = motion.angles[:, motion.dof_index(dof)] / r
    tr = task.triggers
    keys = Triggers(np.asarray(tr.times) + motion.times[0], np.asarray(tr.values) / r, np.asarray(tr.indices))
    return task_from_track(dof, motion.times, values, triggers=keys, scale=1.0, still=0.0)


def build_library(motions: Sequence[Any] | None = None, settings: Any = None, *, seed: int = 0,
                  trigger_mode: str = "auto", execution: Any = None, out: StrPath | None = None,
                  progress: Any = None) -> Library:
    """Fit the library on ``motions`` (default: the bundled :data:`TRAINING` clips) with ``settings`` (default:
    the default search): one family fit per kind of joint and one for the fallback (see the module docstring).

    ``execution`` (:class:`~snnctl.search.Execution`) says where the families are fitted: in this process (the
    default), on the local pool of worker processes or on Dask (:func:`snnctl.search.character.run_tasks`, as
    ``fit_character`` fits DOFs). With ``out``, the library is written there after each family (atomically;
    the ones still to fit listed as ``pending``), and a fit that finds ``out`` from an interrupted run of the
    same motions, settings and seed keeps the families it holds and fits the rest. ``progress(kind,
    n_members)`` is called as each family is done. The result depends only on the motions, the settings, the
    seed and the code: the same bytes whatever the workers, the scheduler or the interruptions
    (:func:`save_library`).
    """
    from snnctl.motion import load_bundled
    from snnctl.search.character import check_scheduler, run_tasks
    from snnctl.search.settings import SEARCH_PRESETS, Execution
    from snnctl.search.task import FamilyTask
    from snnctl.sim import DEFAULT_PARAMS

    settings = SEARCH_PRESETS["refine"] if settings is None else settings
    execution = Execution(workers=1, progress=False) if execution is None else execution
    if execution.scheduler is not None and execution.client is None:
        check_scheduler(execution.scheduler, execution.scheduler_timeout)  # before any clip is read
    motions = [load_bundled(n) for n in TRAINING] if motions is None else list(motions)
    by_kind: dict[str, list[tuple[str, Any]]] = {}
    skipped: dict[str, str] = {}
    for m in motions:
        for dof, kind in joint_kinds(m.dof_names).items():
            try:
                by_kind.setdefault(kind, []).append((f"{m.name}:{dof}", _unit_task(m, dof, trigger_mode)))
            except MotionError as exc:
                skipped[f"{m.name}:{dof}"] = str(exc)
    everything = sorted((name, t) for tasks in by_kind.values() for name, t in tasks)
    if not everything:
        raise MotionError("no DOF of the motions moves: there is nothing to fit a library on")
    step = max(1, len(everything) // FALLBACK_MEMBERS)
    families = {k: sorted(v, key=lambda nt: nt[0]) for k, v in sorted(by_kind.items()) if k != FALLBACK and v}
    families[FALLBACK] = everything[::step][:FALLBACK_MEMBERS]
    members = {k: tuple(name for name, _ in v) for k, v in families.items()}
    kinds: dict[str, ControllerSpec] = {}
    errors: dict[str, float] = {}
    record = settings.to_dict()
    trained_on = tuple(m.name for m in motions)

    def library() -> Library:
        order = [k for k in families if k in kinds]  # the families' own order, whatever finished first
        return Library(kinds={k: kinds[k] for k in order}, errors={k: errors[k] for k in order},
                       members={k: members[k] for k in order}, params=asdict(DEFAULT_PARAMS), search=record,
                       trained_on=trained_on, seed=seed, skipped=skipped,
                       pending=tuple(k for k in families if k not in kinds))

    if out is not None and Path(out).exists():  # an interrupted fit of the same library: keep what it holds
        before = load_library(out)
        if (before.search, before.seed, before.trained_on) != (record, seed, trained_on):
            raise ControllerFileError(f"{out} holds a library fitted with other settings, seed or clips; choose "
                                      "another output file or remove it")
        for k in before.kinds:
            if k in families and before.members[k] == members[k]:
                kinds[k], errors[k] = before.kinds[k], before.errors[k]
    tasks = [FamilyTask(dof=k, members=tuple(t for _, t in v), scale=1.0) for k, v in families.items()
             if k not in kinds]
    tasks.sort(key=lambda t: -sum(m.t.size for m in t.members))  # the largest first: the workers finish together

    def done(entry: Any) -> None:
        kinds[entry.dof], errors[entry.dof] = entry.spec, float(entry.error)
        if out is not None:
            save_library(out, library())
        if progress is not None:
            progress(entry.dof, len(members[entry.dof]))

    if tasks:
        options = dict(seed=seed, params=DEFAULT_PARAMS, error=None,
                       execution=Execution(backend=execution.backend, batched=execution.batched,
                                           prune=execution.prune, progress=False))
        run_tasks(tasks, settings, options, execution, done,
                  saved=lambda: f"{len(kinds)} of {len(families)} families are saved"
                  + (f" in {out}: run the same command again to resume" if out is not None else ""))
    return library()


def rebuild(path: StrPath = LIBRARY_PATH, *, workers: int = 1, scheduler: str | None = None) -> Library:
    """Fit the library on the bundled clips with the default search and write it to ``path`` (``make library``:
    the shipped file), printing each kind as it is done. The fit in progress is ``PATH.partial``: a killed fit
    run again resumes from it (:func:`build_library`); ``path`` is replaced only when the library is complete."""
    import time

    from snnctl.search.settings import Execution

    t0 = time.perf_counter()
    path = Path(path)
    partial = path.with_name(path.name + ".partial")  # the fit in progress: a killed one resumes from it
    lib = build_library(execution=Execution(workers=workers, scheduler=scheduler, progress=False), out=partial,
                        progress=lambda kind, n: print(f"{time.perf_counter() - t0:6.1f} s  {kind}: {n} DOFs",
                                                       flush=True))
    os.replace(partial, path)
    print(f"wrote {path}: {len(lib.kinds)} kinds in {time.perf_counter() - t0:.0f} s")
    return lib


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m snnctl.search.library [-o FILE] [--workers N] [--scheduler ADDRESS]``: :func:`rebuild`."""
    import argparse

    from snnctl.errors import SnnctlError

    ap = argparse.ArgumentParser(prog="python -m snnctl.search.library", description=rebuild.__doc__)
    ap.add_argument("-o", "--output", default=str(LIBRARY_PATH), help="the library file (default: the shipped one)")
    ap.add_argument("--workers", type=int, default=1, help="worker processes on this machine (default 1)")
    ap.add_argument("--scheduler", help="a Dask scheduler's address: fit the families there")
    args = ap.parse_args(argv)
    try:
        rebuild(args.output, workers=args.workers, scheduler=args.scheduler)
    except SnnctlError as exc:
        print(f"snnctl library: error: {exc}", file=sys.stderr)
        return 2
    return 0


def library_to_data(lib: Library) -> dict[str, Any]:
    """The JSON-ready record of a library (:func:`library_from_data` reads it back).

    >>> lib = load_library()
    >>> data = library_to_data(lib)
    >>> data["format"], library_from_data(data).kinds == lib.kinds
    ('snnctl-library', True)
    """
    return {"format": FORMAT, "schema": SCHEMA, "snnctl_version": lib.snnctl_version,
            "trained_on": list(lib.trained_on), "seed": lib.seed, "params": dict(lib.params),
            "search": dict(lib.search), "rules": [list(k) for k in KINDS], "fallback": FALLBACK,
            "kinds": {k: {"spec": s.to_dict(), "error": lib.errors[k], "members": list(lib.members[k])}
                      for k, s in lib.kinds.items()},
            "skipped": dict(sorted(lib.skipped.items())), "pending": list(lib.pending)}


def library_from_data(data: Any, *, source: str = "library") -> Library:
    """The library of a record :func:`library_to_data` wrote; :class:`ControllerFileError` naming the field
    if it is not one."""
    from snnctl.sim import Params

    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ControllerFileError(f"{source}: not a controller library (expected an object with format {FORMAT!r})")
    if data.get("schema") != SCHEMA:
        raise ControllerFileError(f"{source}: schema {data.get('schema')!r}; this snnctl ({__version__}) reads "
                                  f"library schema {SCHEMA}")
    for key in ("kinds", "params", "search", "trained_on", "seed"):
        if key not in data:
            raise ControllerFileError(f"{source}: missing field {key!r}")
    if not isinstance(data["kinds"], dict) or not data["kinds"]:
        raise ControllerFileError(f"{source}: kinds is {data['kinds']!r}; expected an object of kind -> controller")
    try:
        Params.from_dict(data["params"], where=f"{source}: params")
    except ParameterError as exc:
        raise ControllerFileError(str(exc)) from None
    kinds, errors, members = {}, {}, {}
    for kind, entry in data["kinds"].items():
        where = f"{source}: kinds[{kind!r}]"
        if not isinstance(entry, dict) or not {"spec", "error", "members"} <= set(entry):
            raise ControllerFileError(f"{where}: expected an object with spec, error and members")
        kinds[kind] = ControllerSpec.from_dict(entry["spec"], source=f"{where}.spec")
        errors[kind] = float(entry["error"])
        members[kind] = tuple(entry["members"])
    return Library(kinds=kinds, errors=errors, members=members, params=data["params"], search=data["search"],
                   trained_on=tuple(data["trained_on"]), seed=int(data["seed"]),
                   snnctl_version=str(data.get("snnctl_version", "")), skipped=data.get("skipped", {}),
                   pending=tuple(data.get("pending", ())))


def save_library(path: StrPath, lib: Library) -> None:
    """Write ``lib`` to ``path`` (atomically: a reader never sees half a file)."""
    atomic_write_text(Path(path), json.dumps(library_to_data(lib), indent=1) + "\n")


def load_library(path: StrPath | None = None) -> Library:
    """A library file, or the one shipped with the package (:data:`LIBRARY_PATH`).

    >>> lib = load_library()
    >>> lib.spec_for("RightKnee.z")[0], len(lib.kinds[lib.spec_for("RightKnee.z")[0]].ease)
    ('knee', 6)
    """
    p = LIBRARY_PATH if path is None else Path(path)
    text = read_text(p, "controller library")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ControllerFileError(f"{p}: not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})") from None
    return library_from_data(data, source=str(p))


def library_controllers(tracks: Any, library: Library | None = None, *, trigger_mode: str = "auto",
                        dofs: Sequence[str] | None = None) -> Any:
    """A :class:`~snnctl.search.ControllerSet` that drives ``tracks`` with the library's controllers.

    ``tracks``: a :class:`~snnctl.motion.Motion` (each DOF's keys are its trigger points, detected with
    ``trigger_mode``) or a mapping DOF → ``(key times, key values)`` (keyframes, radians). Each DOF gets its
    kind's controller with ``scale`` = the range of its own keys; DOFs whose keys do not move get none (a
    reconstruction skips them, a synthesis holds them at their key). Which kind drove which DOF:
    :func:`joint_kinds` of the names (and :meth:`Library.spec_for`).

    >>> import numpy as np
    >>> keys = {"RightKnee.z": (np.array([0.0, 0.4, 0.9]), np.array([-0.1, -1.2, -0.2]))}
    >>> e = library_controllers(keys).entries["RightKnee.z"]
    >>> round(e.scale, 6), e.ease == load_library().kinds["knee"].ease
    (1.1, True)
    """
    from snnctl.search.controllers import ControllerEntry, ControllerSet
    from snnctl.search.task import make_task

    lib = load_library() if library is None else library
    if lib.pending:
        raise ControllerFileError(f"the library is not complete: {', '.join(lib.pending)} still to fit (an "
                                  "interrupted fit; run it again to finish)")
    entries, skipped = {}, {}
    if isinstance(tracks, Mapping):
        names = list(tracks)
        keyed = {d: (np.asarray(tracks[d][0], dtype=float), np.asarray(tracks[d][1], dtype=float)) for d in names}
        duration = max((float(t[-1]) for t, _ in keyed.values() if len(t)), default=0.0)
        motion_name = "keyframes"
    else:
        names = list(tracks.dof_names)
        keyed = {}
        for d in names if dofs is None else dofs:
            try:
                task = make_task(tracks, d, trigger_mode=trigger_mode)
            except MotionError as exc:
                skipped[d] = str(exc)
                continue
            keyed[d] = (np.asarray(task.triggers.times), np.asarray(task.triggers.values))
        duration, motion_name = float(tracks.duration), str(tracks.name)
    for d in (names if dofs is None else dofs):
        if d not in keyed or d in skipped:
            continue
        times, values = keyed[d]
        r = float(np.ptp(values)) if len(values) else 0.0
        if not r > 0.0:
            skipped[d] = "its keys do not move"
            continue
        _, spec = lib.spec_for(d, names=names)
        entries[d] = ControllerEntry(d, spec=spec.replace(scale=r), error=None, trigger_times=tuple(times),
                                     trigger_values=tuple(values), n_evaluated=0)
    if not entries:
        raise MotionError("the library drives no DOF here: none has keys that move"
                          + (f" ({'; '.join(f'{d}: {w}' for d, w in skipped.items())})" if skipped else ""))
    return ControllerSet(entries, motion=f"library for {motion_name}", duration=duration, params=dict(lib.params),
                         search=dict(lib.search), skipped=skipped)


if __name__ == "__main__":
    raise SystemExit(main())
