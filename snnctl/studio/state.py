"""The studio's state: one motion, its DOFs' triggers and controllers, the work slots, save and load.

State lives on the server, shared by every browser tab: per DOF the trigger
points, the controller word and its reconstruction. Every edit of a DOF bumps
that DOF's *generation*; a retrain remembers the generation it started from,
polls ``should_stop`` (the generation moved on, or the server is closing)
between generations of the search, and its result is applied only if the
generation is still the same — otherwise :class:`StudioConflict` (HTTP 409)
and the result is discarded. Retrains run in a thread pool off the event loop;
at most ``max_retrains`` run at once and one more is refused with
:class:`StudioBusy` (HTTP 429). Word edits, session uploads and key moves of fitted DOFs take a
*simulation slot* each, so uploads are bounded like edits. A key move never refits: the DOF's controller is
simulated through its new keys (:meth:`StudioState.move_keys`; several DOFs as one edit and one batched run).

Saving never writes over an input of the session (the motion file, a keyframes file, a controller file it
started from but does not save to; :class:`StudioConflict`, use Save as), never over another motion's
controllers, and only what the controller-file reader loads.

The routes (:mod:`snnctl.studio.routes`) are thin: each calls one method here.
"""

from __future__ import annotations

import asyncio
import re
import sys
import threading
import time
import unicodedata
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from snnctl._io import same_file
from snnctl.errors import (
    ControllerFileError,
    MotionError,
    ParameterError,
    SnnctlError,
    UnknownDOFError,
    WordSyntaxError,
)
from snnctl.search.settings import SEARCH_PRESETS, SearchSettings
from snnctl.sim import DEFAULT_PARAMS, Params
from snnctl.spec import SPEC_FIELDS, ControllerSpec
from snnctl.studio import _motion
from snnctl.studio.models import (
    MAX_ANGLE,
    MAX_FF_PATHS,
    MAX_NEURONS,
    MAX_SYNAPSES,
    MAX_TRIGGERS,
    SAVE_AS_NAME,
    DofDetail,
    DofSummary,
    FitAllModel,
    RetrainRequest,
    SessionResult,
    StateModel,
    UndoResult,
    check_save_as_name,
)

__all__ = ["StudioState", "DofState", "StudioConflict", "StudioBusy", "Superseded", "TimeBudget",
           "network_size", "check_word_text", "UNDO_DEPTH", "SAVE_AS_NAME"]

UNDO_DEPTH = 200
_TIME_TOL = 1e-6


class StudioConflict(SnnctlError):
    """A request that conflicts with the studio's state (HTTP 409): superseded, nothing to undo, Save as needed."""


class StudioBusy(SnnctlError):
    """Every slot for this kind of work is taken (HTTP 429): try again in a moment."""


class Superseded(Exception):
    """A retrain or simulation whose DOF was edited while it ran."""


@dataclass(frozen=True)
class DofState:
    """One DOF in the studio; replaced (never mutated) on every edit, so old values serve as undo snapshots."""

    trigger_times: tuple
    trigger_values: tuple
    spec: ControllerSpec | None = None    # its controller (None: none yet)
    error: float | None = None
    theta: np.ndarray | None = None       # frame times
    plot_t: np.ndarray | None = None
    plot_theta: np.ndarray | None = None
    n_evaluated: int = 0
    stale: bool = False                   # keys edited since the controller was fitted (theta follows them)
    seconds: float | None = None
    stopped: str = ""
    measures: dict | None = None          # ERR and realism of the SNN and the baselines (the DOF panel)

    @property
    def word(self) -> str | None:
        """Its controller's word (``None``: no controller yet)."""
        return None if self.spec is None else self.spec.word

    def with_outcome(self, out: Any) -> "DofState":
        return replace(self, spec=out.spec, error=out.error, theta=np.asarray(out.theta),
                       plot_t=np.asarray(out.plot_t), plot_theta=np.asarray(out.plot_theta),
                       n_evaluated=out.n_evaluated, stale=False, seconds=out.seconds, stopped=out.stopped,
                       measures=out.measures)


def _loaded_drive(loaded: Any) -> str | None:
    d = getattr(loaded, "drive", None)
    return None if d is None else str(d)


class TimeBudget:
    """A retrain's time budget, checked before each generation of the search.

    It stops *before* a generation that would likely overrun: the longest
    generation so far is taken as the estimate of the next one.

    >>> b = TimeBudget(60.0)
    >>> b.spent(), b.hit
    (False, False)
    """

    def __init__(self, seconds: float):
        self.seconds = float(seconds)
        self.start = self.last = time.monotonic()
        self.longest = 0.0
        self.hit = False

    def spent(self) -> bool:
        now = time.monotonic()
        self.longest = max(self.longest, now - self.last)
        self.last = now
        if now - self.start + self.longest > self.seconds:
            self.hit = True
        return self.hit


def network_size(word: Any) -> tuple[int, int]:
    """``(neurons, motor synapses)`` of the network a word compiles to, counted without building it.

    >>> from snnctl.lang import genome_to_word
    >>> network_size(genome_to_word((1, 1, 1, 1, 1, 50, 50)))  # the largest genome: 2 x (50 MN, eN, PSI, dN)
    (106, 100)
    """
    neurons = synapses = 0
    for bus in word.buses:
        paths = len(bus.ff)
        neurons += bus.pool + paths + sum(1 for p in bus.ff if p.syn.adapt) + (bus.fb is not None)
        synapses += paths * bus.pool
    return neurons, synapses


def check_network(word: Any, where: str) -> None:
    """Refuse a word whose network is larger than the studio simulates.

    The limits are :data:`~snnctl.studio.models.MAX_FF_PATHS`, :data:`~snnctl.studio.models.MAX_NEURONS` and
    :data:`~snnctl.studio.models.MAX_SYNAPSES`.
    """
    for bus in word.buses:
        if len(bus.ff) > MAX_FF_PATHS:
            raise ParameterError(f"{where}: bus {bus.sign} has {len(bus.ff)} feed-forward paths; the studio "
                                 f"simulates at most {MAX_FF_PATHS} per bus")
    neurons, synapses = network_size(word)
    if neurons > MAX_NEURONS or synapses > MAX_SYNAPSES:
        raise ParameterError(f"{where}: the network has {neurons} neurons and {synapses} motor synapses; the studio "
                             f"simulates at most {MAX_NEURONS} neurons and {MAX_SYNAPSES} synapses")


_LONG_NUMBER = re.compile(r"\d{5,}")


def check_word_text(text: str, source: str) -> None:
    """Refuse numbers of 5 digits or more before parsing (no pool or weight of the grammar is that long)."""
    m = _LONG_NUMBER.search(text)
    if m:
        line = text.count("\n", 0, m.start()) + 1
        col = m.start() - (text.rfind("\n", 0, m.start()) + 1) + 1
        line_text = text.splitlines()[line - 1]
        shown = line_text if len(line_text) <= 200 else line_text[max(0, col - 40):col + 40]
        caret = col - 1 if len(line_text) <= 200 else min(col - 1, 39)
        ctx = shown + "\n" + " " * caret + "^"
        label = f"a number of {len(m.group())} digits is too large (pool sizes are 1 to 1000)"
        raise WordSyntaxError(f"{source}:{line}:{col}: {label}\n{ctx}", line=line, column=col, context=ctx,
                              expected=["1..1000"], label=label, source=source)


def _floats(a: Any) -> list:
    return [float(x) for x in np.asarray(a, dtype=float).ravel()]


def _upload_label(name: str | None) -> str:
    """How messages name an upload: its file name as the user chose it (unprintable characters shown as ?)."""
    if not name:
        return "the uploaded controller file"
    shown = "".join(c if c == " " or unicodedata.category(c)[0] not in "CZ" else "?" for c in name)
    return f"{shown} (upload)"


class StudioState:
    """The shared, lock-protected state of one studio over one motion, and everything that changes it.

    Parameters
    ----------
    motion : Motion
    engine : object
        The search adapter (:mod:`snnctl.studio.engine` or a stand-in with its functions).
    controllers : Path, optional
        A controller file to start from.
    save_path : Path, optional
        Where :meth:`save` writes.
    max_retrains : int
        Retrains allowed to run at once.
    retrain_seconds : float
        Default time budget of a retrain.
    triggers : dict, optional
        DOF → ``(times, values)`` to start from instead of the detected trigger points.
    inputs : mapping, optional
        What each other input file of the session is (``"motion file"``, ``"keyframes file"``, …) → its path.
        No Save writes over one of them, nor over ``controllers`` when ``save_path`` is another file.
    """

    def __init__(self, motion: Any, engine: Any, *, controllers: Path | None = None, save_path: Path | None = None,
                 max_retrains: int = 2, retrain_seconds: float = 0.9, triggers: dict | None = None,
                 inputs: Mapping[str, str | Path] | None = None):
        self.motion = motion
        self.engine = engine
        self.params: Params = DEFAULT_PARAMS
        self.search = "refine"  # the search of the session's controllers (its units and parameters)
        self.drive: str | None = None  # their drive (None: the search's own); each DOF has its own lead
        self.lock = threading.RLock()
        self.dofs: dict[str, DofState] = {}
        given = dict(triggers or {})  # e.g. keyframes: DOF -> (times on the clip clock, values)
        for d in motion.dof_names:
            t, v = given[d] if d in given else _motion.find_triggers(motion, d)
            self.dofs[d] = DofState(tuple(map(float, t)), tuple(map(float, v)))
        self.generation = {d: 0 for d in motion.dof_names}
        self.revision = 0
        self.undo_stack: list = []
        self.closing = False
        self.save_path = save_path if save_path is not None else controllers
        self.inputs: dict[str, Path] = {what: Path(p) for what, p in (inputs or {}).items()}
        if controllers is not None and self.save_path is not None and not same_file(controllers, self.save_path):
            self.inputs.setdefault("controller file", Path(controllers))
        self.max_retrains = int(max_retrains)
        self.retrain_seconds = float(retrain_seconds)
        self.slots = threading.BoundedSemaphore(self.max_retrains)
        self.max_sims = self.max_retrains + 2
        self.sim_slots = threading.BoundedSemaphore(self.max_sims)
        self._pool: ThreadPoolExecutor | None = None
        self.warm = threading.Event()  # cleared while a warm-up runs (see the app's lifespan)
        self.warm.set()
        self.warm_note = "no warm-up ran"
        self.warm_state = "ready"  # "warming" while the start-up warm-up runs, "failed" if it raised
        self.fit_all_job = FitAllModel(running=False, done=0, total=0, current=None, fitted=[], skipped={},
                                       stopped="")
        self._fit_all_cancel = threading.Event()
        self.started_from: Path | None = None
        # how the session's controllers chose their ease ("coarticulated", "directional", "shared", numbers; None:
        # each DOF's pair). A session that starts without controllers fits as the search does by default.
        preset = SEARCH_PRESETS[self.search].ease
        self.ease_choice: Any = None if preset == "own" else preset
        if controllers is not None:
            loaded = self.engine.load_session(Path(controllers), motion)
            self.params = loaded.params
            self.search = getattr(loaded, "search", "refine")
            self.drive = _loaded_drive(loaded)
            self.ease_choice = getattr(loaded, "ease_choice", None)
            self.apply_entries(loaded.entries, undoable=False)
            self.started_from = Path(controllers)

    # --- basics ------------------------------------------------------------------------------------
    def drive_signal(self) -> str:
        """The session's drive: its controllers', or the search's own."""
        return self.drive if self.drive is not None else SEARCH_PRESETS[self.search].drive

    def lead_of(self, st: DofState) -> float:
        """A DOF's lead (s): its controller's, or the search's own."""
        return SEARCH_PRESETS[self.search].lead if st.spec is None else st.spec.lead

    def settings(self, **overrides: Any) -> SearchSettings:
        """The session's search settings (its search, its drive), with ``overrides`` (``None`` keeps the search's).

        A fit chooses the ease as the session's controllers were fitted (``snnctl fit --ease``): ``"shared"`` is
        the one pair they share.
        """
        ease: Any = "own"
        c = self.ease_choice
        if self.drive_signal() == "ease" and c is not None and c != "own":
            if c == "shared":
                with self.lock:
                    pair = next((s.spec.ease for s in self.dofs.values() if s.spec is not None
                                 and s.spec.ease is not None), None)
                ease = "own" if pair is None else tuple(pair)
            else:
                ease = c if isinstance(c, str) else tuple(c)
        return SearchSettings.preset(self.search, drive=self.drive_signal(), ease=ease, **overrides)

    def _save_kw(self) -> dict:
        return {"search_name": self.search, "drive": self.drive_signal(), "lead": None,
                **({} if self.ease_choice is None else {"ease_choice": self.ease_choice})}

    def check_dof(self, dof: str) -> str:
        """``dof`` if the motion has it, else :class:`~snnctl.errors.UnknownDOFError` with close matches."""
        self.motion.dof_index(dof)
        return dof

    def bump(self, dof: str) -> int:
        """Start an edit of ``dof``: every running job on it becomes superseded. Return the new generation."""
        with self.lock:
            self.generation[dof] += 1
            return self.generation[dof]

    def commit(self, dof: str, new: DofState, *, generation: int | None = None, undoable: bool = True) -> None:
        """Apply ``new`` to ``dof`` unless a newer edit started since ``generation``."""
        self.commit_many({dof: new}, generations=None if generation is None else {dof: generation},
                         undoable=undoable)

    def commit_many(self, new: Mapping[str, DofState], *, generations: Mapping[str, int] | None = None,
                    undoable: bool = True) -> None:
        """Apply ``new`` (DOF → state) as one edit, one undo step, unless a newer edit of one of them started
        since its entry of ``generations`` (:class:`Superseded`, nothing applied)."""
        with self.lock:
            if generations is not None and any(self.generation[d] != g for d, g in generations.items()):
                raise Superseded(", ".join(new))
            if generations is None:
                for dof in new:
                    self.generation[dof] += 1
            if undoable:
                self.undo_stack.append(tuple((dof, self.dofs[dof]) for dof in new))
                del self.undo_stack[:-UNDO_DEPTH]
            self.dofs.update(new)
            self.revision += 1

    def pool(self) -> ThreadPoolExecutor:
        """The retrain thread pool, made on first use and again after a shutdown."""
        with self.lock:
            if self._pool is None:
                self._pool = ThreadPoolExecutor(max_workers=self.max_retrains + 1,
                                                thread_name_prefix="snnctl-studio-retrain")
            return self._pool

    def shutdown(self) -> None:
        """Stop running searches at their next poll and drop the thread pool."""
        self.closing = True
        self._fit_all_cancel.set()
        with self.lock:
            pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=False, cancel_futures=True)

    def warm_up(self) -> None:
        """Compile the simulator and run a first short search (the first retrain then meets its budget)."""
        try:
            started = time.perf_counter()
            n = self.engine.warm_up(self.motion, self.params, self.settings())
            self.warm_note = f"warmed up in {time.perf_counter() - started:.1f} s ({n} controllers)"
            self.warm_state = "ready"
        except Exception as exc:  # the retrain will raise the same error; say it loudly now too
            self.warm_note = f"warm-up failed: {type(exc).__name__}: {exc}"
            self.warm_state = "failed"
            print(f"snnctl studio: {self.warm_note}", file=sys.stderr, flush=True)
            raise
        finally:
            self.warm.set()

    # --- views -------------------------------------------------------------------------------------
    def detail(self, dof: str) -> DofDetail:
        m = self.motion
        with self.lock:
            s = self.dofs[dof]
            gen = self.generation[dof]
            rev = self.revision
            can_undo = bool(self.undo_stack)
        t = _motion.clip_time(m)
        ease = None
        spec = s.spec
        if self.drive_signal() == "ease":  # the controller's own, or (no controller yet) the one a fit would give
            ease = spec.ease if spec is not None and spec.ease is not None else \
                _motion.fitted_ease(s.trigger_times, s.trigger_values, t, m.dof(dof), self.settings().ease)
        return DofDetail(
            dof=dof, revision=rev, generation=gen, times=_floats(t), reference=_floats(m.dof(dof)),
            trigger_times=list(s.trigger_times), trigger_values=list(s.trigger_values),
            target=_floats(_motion.drive_target(s.trigger_times, s.trigger_values, t, self.drive_signal(),
                                                self.lead_of(s), ease)),
            has_controller=spec is not None, stale=s.stale, word=s.word,
            genome=None if spec is None or spec.genome is None else list(spec.genome), error=s.error,
            n_evaluated=s.n_evaluated,
            theta=None if s.theta is None else _floats(s.theta),
            plot_t=None if s.plot_t is None else _floats(s.plot_t),
            plot_theta=None if s.plot_theta is None else _floats(s.plot_theta), seconds=s.seconds,
            stopped=s.stopped, can_undo=can_undo, gain=1.0 if spec is None else spec.gain,
            speed=1.0 if spec is None else spec.speed, scale=None if spec is None else spec.scale,
            seed=None if spec is None else spec.seed, drive=self.drive_signal(), lead=self.lead_of(s),
            ease=None if ease is None else list(ease),
            measures=None if s.stale else s.measures)

    def reconstruction(self) -> tuple[np.ndarray, list[str]]:
        """The reconstructed clip: fitted DOFs from their controllers, the others from the reference."""
        m = self.motion
        angles = np.array(m.angles, dtype=float)
        fitted = []
        with self.lock:
            for i, d in enumerate(m.dof_names):
                th = self.dofs[d].theta
                if th is not None:
                    angles[:, i] = th
                    fitted.append(d)
        return angles, fitted

    def summary(self) -> StateModel:
        angles, fitted = self.reconstruction()
        with self.lock:
            dofs = [DofSummary(dof=d, has_controller=s.word is not None, error=s.error,
                               n_triggers=len(s.trigger_times), trigger_times=list(s.trigger_times),
                               trigger_values=list(s.trigger_values), generation=self.generation[d], stale=s.stale)
                    for d, s in self.dofs.items()]
            return StateModel(revision=self.revision, dofs=dofs, fitted=fitted, angles=angles.tolist(),
                              can_undo=bool(self.undo_stack),
                              controllers_path=None if self.save_path is None else str(self.save_path),
                              started_from=None if self.started_from is None else str(self.started_from),
                              dt=float(self.params.dt))

    # --- edits -------------------------------------------------------------------------------------
    def check_triggers(self, times: Any, values: Any, dof: str) -> tuple[tuple, tuple]:
        """Sort, deduplicate and check trigger times and values; return ``(times, values)`` tuples.

        Times must lie within the clip, the first at 0 s and the last at its end; values (radians; default:
        the reference at the times) must be finite and within :data:`~snnctl.studio.models.MAX_ANGLE`; at most
        :data:`~snnctl.studio.models.MAX_TRIGGERS` points. Requests and uploaded controllers both come here.
        """
        motion = self.motion
        duration = float(motion.times[-1] - motion.times[0])
        t = np.asarray(times, dtype=float)
        if t.ndim != 1 or not 1 <= t.size <= MAX_TRIGGERS:
            raise MotionError(f"{dof}: give 1 to {MAX_TRIGGERS} trigger times, got {t.size}")
        if not np.all(np.isfinite(t)):
            raise MotionError(f"{dof}: trigger times must be finite numbers (seconds)")
        bad = t[(t < -_TIME_TOL) | (t > duration + _TIME_TOL)]
        if bad.size:
            raise MotionError(f"{dof}: trigger time {bad[0]:g} s is outside the clip [0, {duration:g}] s")
        v = _motion.reference_at(motion, dof, t) if values is None else np.asarray(values, dtype=float)
        if v.shape != t.shape:
            raise MotionError(f"{dof}: {v.size} trigger values for {t.size} times; give one value per time")
        if not np.all(np.isfinite(v)):
            raise MotionError(f"{dof}: trigger values must be finite numbers (radians)")
        if np.any(np.abs(v) > MAX_ANGLE):
            raise MotionError(f"{dof}: trigger value {v[np.argmax(np.abs(v))]:g} rad is out of range; values are "
                              f"angles from {-MAX_ANGLE:g} to {MAX_ANGLE:g} rad")
        order = np.argsort(t, kind="stable")
        t, v = np.clip(t[order], 0.0, duration), v[order]
        keep = np.r_[True, np.diff(t) > _TIME_TOL]
        t, v = t[keep], v[keep]
        if t[0] > _TIME_TOL or t[-1] < duration - _TIME_TOL:
            raise MotionError(f"{dof}: the first trigger must be at 0 s and the last at the clip's end "
                              f"({duration:g} s), as in Algorithm 1; got {t[0]:g} s … {t[-1]:g} s")
        return tuple(map(float, t)), tuple(map(float, v))

    def set_triggers(self, dof: str, times: list, values: list | None) -> DofDetail:
        """New keys (trigger points) for ``dof``; a fitted DOF's in-betweens are regenerated at once."""
        self.check_dof(dof)
        self.move_keys({dof: self.check_triggers(times, values, dof)})
        return self.detail(dof)

    def set_keys(self, edits: Mapping[str, tuple[Any, Any]]) -> StateModel:
        """New keys for several DOFs at once (e.g. a pose key moved for the whole character): one undo step,
        every fitted DOF's in-betweens regenerated in one batched simulation. Checked whole before any applies."""
        for dof in edits:
            self.check_dof(dof)
        self.move_keys({dof: self.check_triggers(t, v, dof) for dof, (t, v) in edits.items()})
        return self.summary()

    def move_keys(self, edits: Mapping[str, tuple[tuple, tuple]]) -> None:
        """Apply checked keys: DOF → ``(times, values)``.

        Moving a key does not refit: each fitted DOF's controller is driven through its new keys
        (``engine.simulate_keys``, one batched run for all of them) and its reconstruction replaced; the DOF
        is then *stale* (keys edited since the fit: Retrain refits it on them). A DOF without a controller
        just takes the keys. Running retrains of these DOFs are superseded; an edit that lands while the
        simulation runs supersedes this one (:class:`StudioConflict`, nothing applied).
        """
        with self.lock:
            gens = {dof: self.bump(dof) for dof in edits}
            olds = {dof: self.dofs[dof] for dof in edits}
        fitted = {dof: (olds[dof].spec, times, values) for dof, (times, values) in edits.items()
                  if olds[dof].spec is not None}
        outs: dict = {}
        if fitted:
            self._sim_slot()
            try:
                outs = self.engine.simulate_keys(self.motion, fitted, self.settings(), params=self.params)
            finally:
                self.sim_slots.release()
        new = {}
        for dof, (times, values) in edits.items():
            st = replace(olds[dof], trigger_times=times, trigger_values=values)
            if dof in outs:
                o = outs[dof]
                st = replace(st, error=o.error, theta=np.asarray(o.theta), plot_t=np.asarray(o.plot_t),
                             plot_theta=np.asarray(o.plot_theta), seconds=o.seconds, measures=None, stale=True)
            new[dof] = st
        try:
            self.commit_many(new, generations=gens)
        except Superseded:
            raise StudioConflict(f"the key edit of {', '.join(edits)} was superseded by a newer edit; "
                                 "result discarded") from None

    def _parse(self, text: str, source: str) -> Any:
        from snnctl.lang import parse_word

        check_word_text(text, source)
        word = parse_word(text, source=source)
        check_network(word, source)
        return word

    def _sim_slot(self) -> None:
        if not self.sim_slots.acquire(blocking=False):
            raise StudioBusy(f"too many simulations running (at most {self.max_sims} at once); try again in a moment")

    def set_word(self, dof: str, text: str) -> DofDetail:
        self.check_dof(dof)
        word = self._parse(text, f"<word of {dof}>")
        self._sim_slot()
        try:
            gen = self.bump(dof)
            with self.lock:
                st = self.dofs[dof]
            out = self.engine.simulate(self.motion, dof, word, st.trigger_times, st.trigger_values,
                                       self.settings(), params=self.params, spec=st.spec)
        finally:
            self.sim_slots.release()
        try:
            self.commit(dof, st.with_outcome(out), generation=gen)
        except Superseded:
            raise StudioConflict(f"the word edit of {dof} was superseded by a newer edit; result discarded") from None
        return self.detail(dof)

    async def retrain(self, dof: str, req: RetrainRequest) -> DofDetail:
        self.check_dof(dof)
        if not self.slots.acquire(blocking=False):
            raise StudioBusy(f"too many retrains running (at most {self.max_retrains} at once); "
                             "wait for one to finish and try again")
        budget_box: list[TimeBudget] = []
        try:
            gen = self.bump(dof)
            with self.lock:
                st = self.dofs[dof]
            seconds = req.seconds if req.seconds is not None else self.retrain_seconds
            settings = self.settings(limit=req.limit, eps=req.eps)

            def should_stop():
                return self.closing or self.generation[dof] != gen or budget_box[0].spent()

            def job():
                self.warm.wait()  # the budget counts the search, not the one-off warm-up
                budget_box.append(TimeBudget(seconds))
                return self.engine.fit(self.motion, dof, st.trigger_times, st.trigger_values, settings,
                                       params=self.params, seed=req.seed, should_stop=should_stop)

            out = await asyncio.get_running_loop().run_in_executor(self.pool(), job)
        finally:
            self.slots.release()
        if budget_box and budget_box[0].hit and out.stopped == "cancelled":
            out = replace(out, stopped="time")
        try:
            self.commit(dof, st.with_outcome(out), generation=gen)
        except Superseded:
            raise StudioConflict(f"the retrain of {dof} was superseded by a newer edit of {dof}; "
                                 "its result was discarded") from None
        return self.detail(dof)

    def undo(self) -> UndoResult:
        with self.lock:
            if not self.undo_stack:
                raise StudioConflict("nothing to undo")
            step = self.undo_stack.pop()
            for dof, old in step:
                self.generation[dof] += 1
                self.dofs[dof] = old
            self.revision += 1
            return UndoResult(dof=step[0][0], dofs=[d for d, _ in step], revision=self.revision,
                              can_undo=bool(self.undo_stack))

    # --- fit every DOF -----------------------------------------------------------------------------
    def start_fit_all(self, *, seed: int = 0) -> FitAllModel:
        """Fit every DOF in the background (one retrain slot, full search per DOF); see :meth:`fit_all_status`."""
        with self.lock:
            if self.fit_all_job.running:
                raise StudioConflict("fitting every DOF is already running; follow GET /api/fit-all")
            if not self.slots.acquire(blocking=False):
                raise StudioBusy(f"too many retrains running (at most {self.max_retrains} at once); "
                                 "wait for one to finish and try again")
            self._fit_all_cancel.clear()
            self.fit_all_job = FitAllModel(running=True, done=0, total=len(self.motion.dof_names), current=None,
                                           fitted=[], skipped={}, stopped="")
        try:
            self.pool().submit(self._fit_all, seed)
        except BaseException:
            self.slots.release()
            with self.lock:
                self.fit_all_job = self.fit_all_job.model_copy(update={"running": False, "stopped": "error"})
            raise
        return self.fit_all_status()

    def _fit_all(self, seed: int) -> None:
        fitted, skipped, stopped = [], {}, "done"
        try:
            self.warm.wait()
            for i, dof in enumerate(self.motion.dof_names):
                if self.closing or self._fit_all_cancel.is_set():
                    stopped = "cancelled"
                    break
                with self.lock:
                    self.fit_all_job = self.fit_all_job.model_copy(update={"current": dof, "done": i})
                gen = self.bump(dof)
                with self.lock:
                    st = self.dofs[dof]
                try:
                    out = self.engine.fit(
                        self.motion, dof, st.trigger_times, st.trigger_values, self.settings(limit=270),
                        params=self.params, seed=seed,
                        should_stop=lambda d=dof, g=gen: (self.closing or self._fit_all_cancel.is_set()
                                                          or self.generation[d] != g))
                    self.commit(dof, st.with_outcome(out), generation=gen)
                    fitted.append(dof)
                except Superseded:
                    skipped[dof] = "edited while it was being fitted"
                except MotionError as exc:  # e.g. a DOF that never moves
                    skipped[dof] = str(exc)
                with self.lock:
                    self.fit_all_job = self.fit_all_job.model_copy(
                        update={"done": i + 1, "fitted": list(fitted), "skipped": dict(skipped)})
        except Exception as exc:
            stopped = f"error: {type(exc).__name__}: {exc}"
            print(f"snnctl studio: fitting every DOF stopped: {stopped}", file=sys.stderr, flush=True)
        finally:
            self.slots.release()
            with self.lock:
                self.fit_all_job = self.fit_all_job.model_copy(
                    update={"running": False, "current": None, "fitted": fitted, "skipped": skipped,
                            "stopped": stopped})

    def fit_all_status(self) -> FitAllModel:
        with self.lock:
            return self.fit_all_job

    def cancel_fit_all(self) -> FitAllModel:
        self._fit_all_cancel.set()
        return self.fit_all_status()

    # --- sessions ----------------------------------------------------------------------------------
    def entries(self) -> list[dict]:
        with self.lock:
            return [dict(dof=d, error=s.error, trigger_times=list(s.trigger_times),
                         trigger_values=list(s.trigger_values), n_evaluated=s.n_evaluated, **s.spec.to_dict())
                    for d, s in self.dofs.items() if s.spec is not None]

    def _refuse_other_motion(self, path: Path) -> None:
        """:class:`StudioConflict` if ``path`` holds controllers fitted on another motion (Save would lose them)."""
        if not path.exists():
            return
        try:
            other = self.engine.load_session(path, self.motion)
        except SnnctlError as exc:
            raise StudioConflict(f"{path.name} exists and is not a controller file this studio wrote ({exc}); "
                                 "use Save as to write a new file") from None
        if not other.same_motion:
            raise StudioConflict(
                f"{path.name} holds controllers fitted on motion {other.motion!r} ({other.duration:g} s); this "
                f"session edits {self.motion.name!r} ({self.motion.duration:g} s): Save would overwrite them. "
                "Use Save as to write a new file")

    def _refuse_input(self, path: Path, fix: str) -> None:
        """:class:`StudioConflict` if ``path`` is (or links to) an input of the session: Save never writes there."""
        for what, src in self.inputs.items():
            if same_file(path, src):
                raise StudioConflict(f"{path.name} is an input of this session (its {what}, {src}); the studio "
                                     f"never writes over an input: {fix}")

    def _write(self, path: Path) -> SessionResult:
        entries = self.entries()
        self.engine.save_session(path, self.motion, entries, params=self.params, **self._save_kw())
        return SessionResult(path=str(path), n_controllers=len(entries), revision=self.revision)

    def save(self) -> SessionResult:
        if self.save_path is None:
            raise StudioConflict("no controller file to save to: use Save as, start the studio with "
                                 "--controllers FILE, or download the file from GET /api/session/controllers.json")
        self._refuse_input(self.save_path, "use Save as to write a new file")
        self._refuse_other_motion(self.save_path)
        return self._write(self.save_path)

    def save_as(self, name: str, *, overwrite: bool = False) -> SessionResult:
        """Write the session to ``name`` (a plain file name) next to the controller file; Save then writes there."""
        try:
            check_save_as_name(name)
        except ValueError as exc:
            raise ParameterError(str(exc)) from None
        folder = self.save_path.parent if self.save_path is not None else Path.cwd()
        path = folder / name
        self._refuse_input(path, "choose another name")
        if path.exists():
            self._refuse_other_motion(path)
            if not overwrite:
                raise StudioConflict(f"{name} exists; choose another name, or ask to overwrite it")
        result = self._write(path)
        self.save_path = path
        return result

    def download(self) -> bytes:
        """The controller file Save would write, as bytes (checked the same way)."""
        return self.engine.session_text(self.motion, self.entries(), params=self.params,
                                        **self._save_kw()).encode("utf-8")

    def load(self, doc: dict, *, name: str | None = None) -> SessionResult:
        """Apply an uploaded controller file (its JSON content, from the file ``name``); every entry is simulated,
        one slot in all. Messages name the upload, never a file of the server's."""
        self._sim_slot()
        try:
            loaded = self.engine.read_session(doc, self.motion, source=_upload_label(name))
            with self.lock:
                fitted = any(s.word is not None for s in self.dofs.values())
            settings = (self.params, self.search, self.drive, self.ease_choice)
            if loaded.params != self.params:
                if fitted:
                    raise StudioConflict(
                        f"the uploaded controllers were fitted with other model parameters (dt = "
                        f"{loaded.params.dt:g} s, this session: {self.params.dt:g} s); start a studio with that "
                        "file (--controllers) to use them")
                self.params = loaded.params
                self.search = getattr(loaded, "search", "refine")
                self.drive = _loaded_drive(loaded)
                self.ease_choice = getattr(loaded, "ease_choice", None)
            elif _loaded_drive(loaded) not in (None, self.drive_signal()):
                raise StudioConflict("the uploaded controllers were fitted with another drive than this "
                                     "session's; start a studio with that file (--controllers) to use them")
            try:
                n = self.apply_entries(loaded.entries, undoable=True)
            except BaseException:  # nothing of a refused upload stays, its model parameters neither
                self.params, self.search, self.drive, self.ease_choice = settings
                raise
        finally:
            self.sim_slots.release()
        return SessionResult(path=None, n_controllers=n, revision=self.revision)

    def apply_entries(self, entries: list[dict], *, undoable: bool) -> int:
        """Check controller-file entries against the motion, simulate each, and apply them."""
        prepared = []
        for e in entries:
            dof: Any = e.get("dof")
            if not isinstance(dof, str) or dof not in self.dofs:
                try:
                    self.check_dof(str(dof))
                except UnknownDOFError as exc:
                    raise ControllerFileError(f"controller for {exc}") from None
            if not isinstance(e.get("word"), str):
                raise ControllerFileError(f"controller for {dof}: 'word' must be the text of a word")
            if e.get("trigger_times") is None:  # fitted on another motion: keep this motion's triggers
                with self.lock:
                    times, values = self.dofs[dof].trigger_times, self.dofs[dof].trigger_values
            else:
                try:
                    times, values = self.check_triggers(e["trigger_times"], e["trigger_values"], dof)
                except (TypeError, ValueError) as exc:
                    raise ControllerFileError(f"controller for {dof}: triggers: {exc}") from None
            try:
                word = self._parse(e["word"], f"<controller {dof}>")
            except (WordSyntaxError, ParameterError) as exc:
                raise ControllerFileError(f"controller for {dof}: {exc}") from None
            spec = self._entry_spec(e, dof)
            prepared.append((dof, times, values, word, spec))
        results = []
        settings = self.settings()
        for dof, times, values, word, spec in prepared:
            out = self.engine.simulate(self.motion, dof, word, times, values, settings, params=self.params,
                                       spec=spec)
            results.append((dof, DofState(times, values).with_outcome(out)))
        for dof, st in results:
            self.commit(dof, st, undoable=undoable)
        return len(results)

    def _entry_spec(self, e: Mapping[str, Any], dof: str) -> ControllerSpec:
        """The spec of a controller-file entry, driven as this session drives its controllers."""
        values = {k: e[k] for k in SPEC_FIELDS if e.get(k) is not None}
        values.setdefault("seed", 0)
        values.update(drive=self.drive_signal(), lead=values.get("lead", SEARCH_PRESETS[self.search].lead))
        if values["drive"] != "ease":
            values.pop("ease", None)
        try:
            return ControllerSpec(**values, where=f"controller for {dof}")
        except (ParameterError, TypeError) as exc:
            raise ControllerFileError(str(exc)) from None
