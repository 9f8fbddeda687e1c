"""Algorithm 2 and the default search: best-first over genomes for one DOF, then the continuous genes.

Both searches start from the shortest word ``[0,0,0,0,0,1,1]``, repeatedly take the best evaluated genome
that has not yet been a parent, evaluate all of its offspring that were never evaluated — **one batch per
generation** on the chosen backend — and keep a record sorted by error. They stop when the best error is at
most ``eps`` or when ``limit`` genomes have been evaluated (the last generation is cut to the remaining
budget, in the neighbourhood's fixed order, so the count never exceeds ``limit``).

Searches (:data:`SEARCH_PRESETS`)
---------------------------------
``"paper"``
    Algorithm 2 as printed, with the paper's numbers: ε = 0.08, 270 genomes, the paper's 180-offspring
    neighbourhood, absolute units (the controller works in radians, ``scale`` 1) and the model parameters
    it was calibrated with (:data:`snnctl.sim.ABSOLUTE_PARAMS`); no continuous genes; the controller is
    driven by Algorithm 1's staircase.
``"refine"`` (default)
    Range-normalised units (the controller works in units of the DOF's range, ``task.scale``) with
    :data:`snnctl.sim.DEFAULT_PARAMS`; the first expansion is the paper's neighbourhood (a wide first
    look), every later one the paper's own definition of a mutation, "a single allowed value change" (17
    offspring), so the search can refine; no early stop (ε = 0) within the same budget of 270 genomes.
    Then the continuous genes — the drive ``gain`` and the pool ``speed`` — are tuned for the best genomes on
    a log grid, one batch per round (:func:`tune_genes`). The controller is driven by the eased interpolant
    through the trigger points (tangents fitted on the DOF's own motion, a family's on all its members),
    read 30 ms ahead, its lead tuned last (:mod:`snnctl.motion.drive` says why).

Neighbourhoods
--------------
``"paper"``: flip exactly one of the five binary genes *and* move both pool sizes to any of their six other
values (180 offspring: the number §3.6 reports). ``"single"``: flip one binary gene (5) or change one pool
size to one of its six other values (12): 17 offspring. ``"refine"``: ``"paper"`` for the first parent,
``"single"`` after.

The error is the per-sample mean ERR (Eq. 5 divided by the number of samples; see
:mod:`snnctl.motion.error` for why ε = 0.08 needs a per-sample measure).

Examples
--------
>>> len(mutate((0, 0, 0, 0, 0, 1, 1))), len(mutate((0, 0, 0, 0, 0, 1, 1), "single"))
(180, 17)
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from snnctl.errors import SearchError
from snnctl.lang import format_word, genome_to_word, validate_genome
from snnctl.lang.genome import POOL_SIZES
from snnctl.motion.drive import MAX_LEAD
from snnctl.motion.metrics import lag_seconds
from snnctl.search.evaluate import evaluate, evaluate_pruned
from snnctl.search.screen import FINALISTS, screen_plan, screen_task
from snnctl.search.settings import NEIGHBOURHOODS, SEARCH_PRESETS, SEARCHES, Execution, SearchSettings
from snnctl.search.task import is_clip, with_drive, with_ease_policy
from snnctl.sim import ABSOLUTE_PARAMS, DEFAULT_PARAMS, Params
from snnctl.spec import ControllerSpec, SpecView

__all__ = ["START", "NEIGHBOURHOODS", "SEARCHES", "SEARCH_PRESETS", "FitResult", "mutate", "fit_dof",
           "tune_genes", "GAIN_RANGE", "SPEED_RANGE"]

START = (0, 0, 0, 0, 0, 1, 1)

#: Bounds of the continuous genes (factors of the model's k_in and step).
GAIN_RANGE = (0.25, 4.0)
SPEED_RANGE = (0.25, 4.0)
#: The log2 grid of one tuning round, around the current best (round k uses steps / 2**k).
_GRID_STEPS = (-1.0, -0.5, 0.0, 0.5, 1.0)
_TUNE_ROUNDS = 3
_TUNE_TOP = 3
#: The leads tried last, around the drive's own (s): one batch on the whole clip (0 to 150 ms with the default).
_LEAD_STEPS = (-0.03, -0.02, -0.01, 0.01, 0.02, 0.035, 0.05, 0.08, 0.12)
#: When the best lead is the largest tried, the round goes on upwards by these steps (up to MAX_LEAD).
_LEAD_MORE = (0.05, 0.1, 0.2, 0.35)
#: Leads whose whole-clip error is within this fraction of the best are told apart by their lag.
_LAG_TIE = 0.01
#: Pruning keeps this many genomes beyond the parents exact (see fit_dof's ``prune``).
_PRUNE_KEEP = 8
#: Whether each search prunes by default. Not a setting of the fit (the result is the same either way), so it is
#: an :class:`~snnctl.search.settings.Execution` option, which controller files do not record.
_PRUNES = {"paper": True, "refine": False}
#: How fit_dof runs when it is not told.
_EXECUTION = Execution(progress=False)


@dataclass(frozen=True, eq=False)
class FitResult(SpecView):
    """The outcome of :func:`fit_dof`: the controller found (``spec``; its fields read as the result's own,
    ``r.gain``) and how the search went."""

    dof: str
    spec: ControllerSpec
    error: float
    n_evaluated: int
    trace: tuple
    theta: np.ndarray
    n_generations: int
    stopped: str  # "eps", "limit", "exhausted" or "cancelled"
    search: str = "refine"
    windows: int = 0  # screening windows the discrete phase ranked on (0: the whole clip)


def mutate(genome: Sequence[int], neighbourhood: str = "paper") -> list[tuple]:
    """Offspring of ``genome`` in a fixed order (see the module docstring)."""
    g = tuple(genome)
    bits, n_p, n_m = g[:5], g[5], g[6]
    other_p = [n for n in POOL_SIZES if n != n_p]
    other_m = [n for n in POOL_SIZES if n != n_m]
    out: list[tuple[int, ...]] = []
    if neighbourhood == "paper":
        for i in range(5):
            flipped = bits[:i] + (1 - bits[i],) + bits[i + 1:]
            out.extend(flipped + (a, b) for a in other_p for b in other_m)
    elif neighbourhood == "single":
        for i in range(5):
            out.append(bits[:i] + (1 - bits[i],) + bits[i + 1:] + (n_p, n_m))
        out.extend(bits + (a, n_m) for a in other_p)
        out.extend(bits + (n_p, b) for b in other_m)
    else:
        raise SearchError(f"neighbourhood {neighbourhood!r} is unknown; allowed: paper, single (and refine "
                          "in a search: paper first, single after)")
    return out


def _first(task: Any) -> Any:
    """A task's first member (itself for a single task)."""
    return task.members[0]


def _clip_log(x: float, lo: float, hi: float) -> float:
    return float(min(max(x, lo), hi))


def tune_genes(task: Any, genomes: Sequence[tuple], *, seed: int, params: Params, backend: str = "reference",
               error: Callable | None = None, should_stop: Callable[[], bool] | None = None,
               rounds: int = _TUNE_ROUNDS, _cut: list | None = None
               ) -> tuple[tuple, float, float, float, np.ndarray | None, int]:
    """Tune the continuous genes (gain, speed) of the best ``genomes``: a shrinking log2 grid, one batch a round.

    Round *k* evaluates, for each genome, the 5 × 5 grid ``gain · 2^(i/2^(k+1))``, ``speed · 2^(j/2^(k+1))``
    (i, j in -2..2) around its best so far, within :data:`GAIN_RANGE` and :data:`SPEED_RANGE`; every point is
    deterministic, so the same task gives the same genes. Returns ``(genome, gain, speed, error, theta,
    n_evaluated)`` of the best candidate (the neutral genes count as evaluated: they are never worse than
    the search's own best).
    """
    best = {g: (1.0, 1.0) for g in genomes}
    cut = _cut if _cut is not None else [False]
    seen: dict[tuple, float] = {}
    top: tuple = (None, math.inf, None)
    n = 0
    for k in range(rounds):
        if should_stop is not None and should_stop():
            cut[0] = True
            break
        step = 2.0 ** (-k)
        cands = []
        for g, (a0, s0) in best.items():
            for i in _GRID_STEPS:
                for j in _GRID_STEPS:
                    a = _clip_log(a0 * 2.0 ** (i * step), *GAIN_RANGE)
                    s = _clip_log(s0 * 2.0 ** (j * step), *SPEED_RANGE)
                    c = (g, round(a, 12), round(s, 12))
                    if c not in seen and c not in cands:
                        cands.append(c)
        if not cands:
            break
        errs, th = evaluate(cands, task, seed=seed, params=params, backend=backend, error=error)
        n += len(cands)
        for c, e, row in zip(cands, errs, th):
            seen[c] = float(e)
            if float(e) < top[1]:
                top = (c, float(e), row)
        for g in best:
            mine = [(e, c) for c, e in seen.items() if c[0] == g]
            e, c = min(mine)
            best[g] = (c[1], c[2])
    c, e, row = top
    if c is None:  # stopped before the first round: nothing tuned
        return tuple(genomes[0]), 1.0, 1.0, math.inf, None, n
    return c[0], c[1], c[2], e, row, n


def _lead_round(genome: tuple, gain: float, speed: float, lead: float, err: float, theta: Any, task: Any, *,
                seed: int, params: Params, backend: str, batched: bool, error: Callable | None
                ) -> tuple[float, float, Any, int]:
    """The chosen controller at other leads of its drive, on the whole clip: ``(lead, error, theta, n_evaluated)``.

    One batch tries :data:`_LEAD_STEPS` around ``lead``; while the best is the largest lead tried (and below
    :data:`~snnctl.motion.drive.MAX_LEAD`), another batch goes on upwards by :data:`_LEAD_MORE`, so a slow
    controller is not held at an arbitrary bound. Of the leads whose error is within :data:`_LAG_TIE` of the
    best, the one whose θ lags the reference least (:func:`~snnctl.search.lag_seconds`, in absolute value;
    a family: averaged over its members) is kept: ERR hardly tells those leads apart, timing does.
    """
    tried = {lead: (err, theta)}

    def untried(base: float, steps: tuple) -> list:
        return [x for x in dict.fromkeys(round(min(max(base + d, 0.0), MAX_LEAD), 6) for d in steps)
                if x not in tried]

    leads, best, n = untried(lead, _LEAD_STEPS), lead, 0
    while leads:
        le, lr = evaluate([(genome, gain, speed, x) for x in leads], task, seed=seed, params=params,
                          backend=backend, batched=batched, error=error)
        n += len(leads)
        tried.update((x, (float(e), r)) for x, e, r in zip(leads, le, lr))
        best = min(tried, key=lambda x: (tried[x][0], x))
        leads = untried(best, _LEAD_MORE) if best == max(tried) else []
    near = sorted(x for x, (e, _) in tried.items() if e <= tried[best][0] * (1.0 + _LAG_TIE))
    if len(near) > 1:
        members = task.members
        if len(members) == 1:
            rows: list = [[tried[x][1] for x in near]]
        else:  # a family's θ is its first member's: each member's own, for its lag
            rows = [evaluate([(genome, gain, speed, x) for x in near], m, seed=seed, params=params,
                             backend=backend, batched=batched)[1] for m in members]
            n += len(near) * len(members)
        lag = [np.mean([abs(lag_seconds(m.reference, r[i], m.dt)) for m, r in zip(members, rows)])
               for i in range(len(near))]
        best = near[int(np.argmin(lag))]
    return best, tried[best][0], tried[best][1], n


def fit_dof(task: Any, settings: SearchSettings = SEARCH_PRESETS["refine"], *, seed: int = 0,
            params: Params | None = None, execution: Execution = _EXECUTION,
            should_stop: Callable[[], bool] | None = None, error: Callable | None = None,
            start: Sequence[int] = START) -> FitResult:
    """Search the controller that best reproduces one DOF.

    Parameters
    ----------
    task : DofTask or FamilyTask
    settings : SearchSettings
        The search and its settings (:data:`SEARCH_PRESETS`, see the module docstring and
        :class:`~snnctl.search.settings.SearchSettings`): ``eps``, ``limit``, ``neighbourhood``, ``units``,
        ``tune``, the drive (``drive``, ``lead``; the task's target is remade from its triggers when it differs,
        an ``"ease"`` drive's ease then fitted on the task's reference) and ``screen``. ``settings.ease``
        chooses the ease drive's tangents (:func:`~snnctl.search.task.with_ease_policy`): ``"own"`` and
        ``"shared"`` fit with the task's as it is, ``"directional"`` and ``"coarticulated"`` fit theirs on the
        task's reference, numbers are used as they are.
        With ``screen`` (``None``: for clips of at least :data:`~snnctl.search.screen.SCREEN_MIN_S` in the
        ``refine`` search), candidates are ranked on short windows of the clip and only the finalists scored on
        the whole clip (:mod:`snnctl.search.screen`); the returned error and θ are always the whole clip's,
        ``trace`` holds the windows' errors.
    seed : int
        Seed of the motor weights of every candidate.
    params : Params, optional
        Model parameters (default: the settings' units' own, :data:`~snnctl.sim.ABSOLUTE_PARAMS` for
        ``"absolute"``, :data:`~snnctl.sim.DEFAULT_PARAMS` for ``"range"``).
    execution : Execution
        How the candidates are simulated: ``backend``, ``batched`` (each generation as one batch, or one
        simulation per genome, the paper's way) and ``prune``: cut a candidate's simulation in the discrete
        phase as soon as its error so far shows it cannot rank among the parents and the next
        :data:`_PRUNE_KEEP` genomes (one clip, the reference backend, the default error, batched). The search's
        choices, result and ``n_evaluated`` are exactly those without pruning (a genome that is needed as a
        parent after all is simulated whole first); only a cut genome's ``trace`` error is a lower bound of its
        ERR. ``None`` takes the search's: ``paper`` prunes (its staircase-driven candidates differ widely, most
        are cut early: 1.3× faster per DOF), ``refine`` does not (its candidates' errors are close, so few are
        cut early: no faster, measured by ``validation/bench_kernel.py``).
    should_stop : callable, optional
        Polled before each generation; when it returns true the search ends with ``stopped="cancelled"``.
    error : callable, optional
        ``error(task, theta) -> (B,)`` to minimise (default: the per-sample ERR).
    start : sequence of int
        The first generation (default the shortest word).

    Returns
    -------
    FitResult

    Examples
    --------
    >>> from snnctl.motion import load_bundled
    >>> from snnctl.search import make_task
    >>> r = fit_dof(make_task(load_bundled("walk"), "RightKnee.z"), SEARCH_PRESETS["refine"].replace(limit=5,
    ...             tune=False))
    >>> r.n_evaluated, r.spec.gain
    (5, 1.0)
    """
    if not isinstance(settings, SearchSettings):
        raise SearchError(f"settings is a {type(settings).__name__}; allowed: a SearchSettings "
                          "(SEARCH_PRESETS[name], or SearchSettings.preset(name, ...))")
    if not isinstance(execution, Execution):
        raise SearchError(f"execution is a {type(execution).__name__}; allowed: a snnctl.search.Execution")
    backend, batched, screen = execution.backend, execution.batched, settings.screen
    prune = _PRUNES[settings.search] if execution.prune is None else execution.prune
    eps, limit, nb = settings.eps, settings.limit, settings.neighbourhood
    if params is None:
        params = ABSOLUTE_PARAMS if settings.units == "absolute" else DEFAULT_PARAMS
    scale = 1.0 if settings.units == "absolute" else float(task.scale)
    if scale != task.scale:
        from dataclasses import replace

        task = replace(task.with_members(tuple(replace(m, scale=scale) for m in task.members)), scale=scale)
    task = with_drive(task, settings.drive, settings.lead)
    if settings.drive == "ease":
        task = with_ease_policy(task, settings.ease)
    full = task
    lead = float(settings.lead)
    if screen is None or screen:
        n_win = None if screen is None else max(2, screen_plan(float(_first(full).t[-1])))
        task = screen_task(full, n=n_win)
    n_windows = max([len(m.windows) for m in task.members], default=0)
    screened = n_windows > 0
    if not screened:
        task = full
    start = validate_genome(start)
    errors: dict[tuple, float] = {}
    thetas: dict[tuple, np.ndarray] = {}
    trace: list = []
    record: list = []  # (error, order, genome) sorted ascending
    parents: set = set()
    # pruned candidates: their errors are lower bounds, all above the best len(parents) + _PRUNE_KEEP exact ones
    pruning = (prune and not screened and error is None and batched and backend == "reference"
               and is_clip(task))
    pruned: dict[tuple, int] = {}  # genome -> its place in trace, while its error is a lower bound

    def run(generation: list) -> None:
        if pruning:
            keep = len(parents) + _PRUNE_KEEP
            best = [e for e, _, g in record if g not in pruned][:keep]  # exact errors only
            errs, th, whole = evaluate_pruned(generation, task, keep=keep, best=best, seed=seed, params=params)
        else:
            errs, th = evaluate([(g, 1.0, 1.0) for g in generation], task, seed=seed, params=params,
                                backend=backend, batched=batched, error=error)
            whole = np.ones(len(generation), dtype=bool)
        for g, e, row, ok in zip(generation, errs, th, whole):
            e = float(e)
            errors[g] = e
            trace.append((g, e))
            if not ok:
                pruned[g] = len(trace) - 1
            bisect.insort(record, (e, len(trace), g))
            if g == record[0][2]:
                thetas.clear()
                thetas[g] = row

    def next_parent() -> tuple | None:
        """The best genome not yet a parent, by its exact error: pruned genomes ahead of it are simulated whole
        first (lowest bound first, a few at a time), until the first non-parent in the record is exact."""
        while True:
            g = next((g for _, _, g in record if g not in parents), None)
            if g not in pruned:
                return g
            todo = [c for _, _, c in record if c in pruned][:_PRUNE_KEEP]
            errs, _ = evaluate([(c, 1.0, 1.0) for c in todo], task, seed=seed, params=params, backend=backend)
            for c, e in zip(todo, errs):
                i = pruned.pop(c)
                record.remove((errors[c], i + 1, c))
                errors[c] = float(e)
                trace[i] = (c, float(e))
                bisect.insort(record, (float(e), i + 1, c))

    run([start])
    generations = 1
    stopped = "limit"
    while True:
        if record[0][0] <= eps:
            stopped = "eps"
            break
        if len(trace) >= limit:
            stopped = "limit"
            break
        if should_stop is not None and should_stop():
            stopped = "cancelled"
            break
        parent = next_parent()
        if parent is None:
            stopped = "exhausted"
            break
        kind = nb if nb != "refine" else ("paper" if not parents else "single")
        parents.add(parent)
        offspring = [g for g in dict.fromkeys(mutate(parent, kind)) if g not in errors]
        offspring = offspring[: limit - len(trace)]
        if offspring:
            run(offspring)
            generations += 1
    best_err, _, best = record[0]
    theta, gain, speed, n_tuned, n_full = thetas.get(best), 1.0, 1.0, 0, 0
    top = [g for _, _, g in record[:_TUNE_TOP]]
    if screened:  # the finalists on the whole clip: the choice is made on exact errors
        finalists = [g for _, _, g in record[:FINALISTS]]
        ferr, fth = evaluate([(g, 1.0, 1.0) for g in finalists], full, seed=seed, params=params, backend=backend,
                             batched=batched, error=error)
        n_full += len(finalists)
        order = np.argsort(ferr, kind="stable")
        best, best_err, theta = finalists[order[0]], float(ferr[order[0]]), fth[order[0]]
        top = [finalists[i] for i in order[:_TUNE_TOP]]
    if settings.tune and stopped != "cancelled" and best_err > eps:
        # tuning is a fine choice between near neighbours: on the whole clip (windows rank only the genomes)
        cut = [False]
        g, a, s, e, row, n_tuned = tune_genes(full, top, seed=seed, params=params, backend=backend, error=error,
                                              should_stop=should_stop, _cut=cut)
        if cut[0]:  # stopped while tuning: the best so far, like a discrete phase that was cancelled
            stopped = "cancelled"
        if e < best_err and row is not None:  # (row is None only when nothing was tuned, e = inf)
            best, gain, speed, best_err, theta = g, a, s, e, row
        generations += 1
        if not cut[0] and not (should_stop is not None and should_stop()):
            # the drive's lead, on the whole clip: where the controller's own delay puts it on the triggers
            lead, best_err, theta, n_lead = _lead_round(best, gain, speed, lead, best_err, theta, full, seed=seed,
                                                        params=params, backend=backend, batched=batched,
                                                        error=error)
            n_full += n_lead
            generations += 1
    assert theta is not None  # the best genome's θ is always kept
    spec = ControllerSpec(word=format_word(genome_to_word(best)), genome=best, gain=gain, speed=speed, scale=scale,
                          seed=seed, drive=settings.drive, lead=lead, ease=full.ease)
    return FitResult(dof=task.dof, spec=spec, error=best_err, n_evaluated=len(trace) + n_tuned + n_full,
                     trace=tuple(trace), theta=theta, n_generations=generations, stopped=stopped,
                     search=settings.search, windows=n_windows)
