"""Evaluating candidate controllers on a task: one batch per generation, on any backend.

A candidate is a genome (the 7 discrete genes of §3.6) with its two continuous genes, the drive ``gain`` and
the pool ``speed`` (1 and 1 are the neutral values). Its graph is the real ``word_to_graph`` of the genome's
word, compiled once per (genome, seed, gain, speed, scale, params) and cached on those values — never on the
identity of an object a caller could change.

Examples
--------
>>> from snnctl.motion import load_bundled
>>> from snnctl.search.task import make_task
>>> task = make_task(load_bundled("walk"), "RightKnee.z")
>>> err, theta = evaluate([((0, 0, 0, 0, 0, 1, 1), 1.0, 1.0)], task)
>>> err.shape, theta.shape == (1, task.t.size)
((1,), True)
"""

from __future__ import annotations

import functools
from typing import Any, Callable, Iterable, Sequence

import numpy as np

from snnctl.errors import SearchError
from snnctl.motion.drive import drive_signal
from snnctl.motion.metrics import SEARCH_ERROR
from snnctl.network import genome_graph, word_to_graph
from snnctl.search.task import is_clip
from snnctl.sim import DEFAULT_PARAMS, Params, simulate
from snnctl.sim.reference import Batch, Template, assemble, graph_template

__all__ = ["Candidate", "candidate_template", "candidate_batch", "evaluate", "evaluate_pruned", "evaluate_genomes",
           "simulate_controller"]

#: A candidate controller: ``(genome, gain, speed)`` or ``(genome, gain, speed, lead)`` (its own drive lead, s).
Candidate = tuple


@functools.lru_cache(maxsize=4096)
def _neutral_template(genome: tuple, seed: int, params: Params) -> Template:
    """The template of a genome with the neutral genes (gain 1, speed 1, scale 1): built from its graph once."""
    return graph_template(genome_graph(genome, seed=seed), params)


@functools.lru_cache(maxsize=8192)
def candidate_template(genome: tuple, seed: int, gain: float, speed: float, scale: float,
                       params: Params) -> Template:
    """The compiled template of one candidate (cached on its values).

    The continuous genes and the scale reach only three fields of a template: the eN drive gains ``a_in``, the
    dN gains ``a_d`` and the joint step ``jstep``. They are computed here from the genome's neutral template
    with the very expressions (and order of operations) of :func:`snnctl.sim.reference.graph_template`, so the
    result is bit for bit the template of ``genome_graph(genome, seed=seed, gain=gain, speed=speed,
    scale=scale)`` (a test checks it) without building a networkx graph per candidate.
    """
    base = _neutral_template(genome, seed, params)
    p = params
    s_in, s_d = np.sign(base.a_in), np.sign(base.a_d)
    a_in = np.where(s_in != 0, ((p.k_in * float(gain)) * s_in) / float(scale), 0.0)
    a_d = np.where(s_d != 0, (s_d * p.k_d) / (p.dt * float(scale)), 0.0)
    return base._replace(a_in=a_in, a_d=a_d, jstep=float((p.step * float(speed)) * float(scale)))


@functools.lru_cache(maxsize=8)
def candidate_batch(keys: tuple) -> Batch:
    """The assembled batch of the candidates ``keys`` (each the arguments of :func:`candidate_template`).

    Cached on those values: the first generations of a search are the same for every DOF (the same start and
    the same offspring), so a character's fit assembles them once.
    """
    return assemble([candidate_template(*k) for k in keys], keys[0][-1])


def _keys(cands: Sequence[tuple], task: Any, seed: int, params: Params) -> list[tuple]:
    """The :func:`candidate_template` arguments of normalised candidates on ``task``."""
    return [(c[0], int(seed), c[1], c[2], float(task.scale), params) for c in cands]


def _run(keys: Sequence[tuple], target: np.ndarray, theta0: Any, params: Params, backend: str) -> np.ndarray:
    net = candidate_batch(tuple(keys))
    return simulate(net, target, params=params, backend=backend, theta0=theta0, spikes=False).theta


def evaluate(candidates: Iterable[Candidate], task: Any, *, seed: int = 0, params: Params = DEFAULT_PARAMS,
             backend: str = "reference", batched: bool = True,
             error: Callable[[Any, np.ndarray], np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Simulate ``candidates`` on ``task``'s target; return (errors (B,), theta (B, n_steps)).

    ``error(task, theta) -> (B,)`` scores the tracks (e.g. :class:`snnctl.motion.realism.PositionVelocityError`;
    default: the per-sample ERR of the reference, :data:`SEARCH_ERROR`).
    ``batched=False`` runs one simulation per candidate in sequence (the paper's way; a baseline for timings).
    """
    cands = [(tuple(map(int, c[0])), float(c[1]), float(c[2]), *map(float, c[3:4])) for c in candidates]
    if not is_clip(task):  # a family: the mean error over its members, the first member's θ
        runs = [evaluate(cands, m, seed=seed, params=params, backend=backend, batched=batched, error=error)
                for m in task.members]
        return np.mean([e for e, _ in runs], axis=0), runs[0][1]
    if task.windows:  # screening windows: pooled over their scored samples (snnctl.search.screen)
        return _evaluate_windows(cands, task, seed=seed, params=params, backend=backend, batched=batched,
                                 error=error)
    keys = _keys(cands, task, seed, params)
    theta0 = float(task.reference[0])
    target = task.target
    if any(len(c) > 3 and c[3] != task.lead for c in cands):  # a lead of its own: the drive read further ahead
        leads = [float(c[3]) if len(c) > 3 else float(task.lead) for c in cands]  # type: ignore[arg-type]
        rows = {x: drive_signal(task.triggers, task.t, task.drive, x, task.ease) for x in dict.fromkeys(leads)}
        target = np.vstack([rows[x] for x in leads])
    if batched:
        theta = _run(keys, target, theta0, params, backend)
    else:
        theta = np.vstack([_run([k], target if target.ndim == 1 else target[i:i + 1], theta0, params, backend)
                           for i, k in enumerate(keys)])
    errs = np.asarray(SEARCH_ERROR(task.reference, theta) if error is None else error(task, theta), dtype=float)
    return errs, theta


def evaluate_pruned(genomes: Sequence[Sequence[int]], task: Any, *, keep: int, best: Sequence[float] = (),
                    seed: int = 0, params: Params = DEFAULT_PARAMS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`evaluate_genomes` on the compiled engine, cutting every run that cannot rank among the ``keep`` best.

    A run stops as soon as its summed distance to the reference exceeds that of the ``keep``-th best whole
    run known — of the errors ``best`` (earlier exact ERRs on this task) and of this batch's genomes before it
    (:func:`snnctl.sim.kernel.simulate_pruned`) — so at least ``keep`` exact errors are below every cut one.
    Returns ``(errors, theta, whole)``: where ``whole`` is true the error and θ are exactly
    :func:`evaluate_genomes`'s (default ERR); where false the error is a lower bound of the true one (θ is NaN
    after the cut). ``task`` is one clip (no family, no screening windows).

    >>> from snnctl.motion import load_bundled
    >>> from snnctl.search.task import make_task
    >>> task = make_task(load_bundled("walk"), "RightKnee.z")
    >>> gs = [(0, 0, 0, 0, 0, n, n) for n in (1, 50, 10, 35)]
    >>> err, _, whole = evaluate_pruned(gs, task, keep=1)
    >>> full, _ = evaluate_genomes(gs, task)
    >>> bool(np.all(err[whole] == full[whole]) and np.all(err[~whole] < full[~whole]))
    True
    """
    from snnctl.sim.kernel import simulate_pruned

    if not is_clip(task) or task.windows:
        raise SearchError("evaluate_pruned takes one clip's task (not a family or screening windows)")
    keys = _keys([(tuple(map(int, g)), 1.0, 1.0) for g in genomes], task, seed, params)
    ref = np.asarray(task.reference, dtype=float)
    n, rng = ref.size, float(ref.max() - ref.min())
    net = candidate_batch(tuple(keys))
    theta, sums, steps = simulate_pruned(net, task.target, ref, keep=keep,
                                         best=[float(e) * rng * n for e in best], theta0=float(ref[0]))
    whole = steps == n
    errs = sums / n / rng  # a lower bound where cut
    if whole.any():
        errs[whole] = SEARCH_ERROR(ref, theta[whole])
    return errs, theta, whole


def _evaluate_windows(cands, task, *, seed, params, backend, batched, error):
    if any(len(c) > 3 for c in cands):
        raise SearchError("a candidate's own lead needs the whole clip, not screening windows")
    full = task.full
    total = np.zeros(len(cands))
    n = 0
    theta = None
    for w, k in zip(task.windows, task.skip):
        if error is None:
            _, th = evaluate(cands, w, seed=seed, params=params, backend=backend, batched=batched,
                             error=lambda _t, th: np.zeros(th.shape[0]))
            total += np.abs(th[:, k:] - w.reference[k:]).sum(axis=1)
        else:
            e, th = evaluate(cands, w, seed=seed, params=params, backend=backend, batched=batched, error=error)
            total += e * (w.t.size - k)
        n += w.t.size - k
        theta = th if theta is None else theta
    if error is None:
        return total / (n * float(np.ptp(full.reference))), theta
    return total / n, theta


def evaluate_genomes(genomes: Iterable[Sequence[int]], task: Any, *, seed: int = 0, params: Params = DEFAULT_PARAMS,
                     backend: str = "reference", batched: bool = True,
                     error: Callable[[Any, np.ndarray], np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`evaluate` with the neutral continuous genes (gain 1, speed 1)."""
    return evaluate([(tuple(g), 1.0, 1.0) for g in genomes], task, seed=seed, params=params, backend=backend,
                    batched=batched, error=error)


def simulate_controller(word: Any, target: Any, *, theta0: float, seed: int = 0, gain: float = 1.0,
                        speed: float = 1.0, scale: float = 1.0, params: Params = DEFAULT_PARAMS,
                        backend: str = "reference") -> np.ndarray:
    """Drive one controller (any word of the language) with ``target``; return θ on the same grid."""
    G = word_to_graph(word, seed=seed, gain=gain, speed=speed, scale=scale)
    return simulate([G], np.asarray(target, dtype=float), params=params, backend=backend,
                    theta0=float(theta0), spikes=False).theta[0]
