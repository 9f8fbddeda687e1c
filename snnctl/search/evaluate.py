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

from snnctl.motion.error import SEARCH_ERROR
from snnctl.network import genome_graph, word_to_graph
from snnctl.sim import DEFAULT_PARAMS, Params, simulate
from snnctl.sim.reference import Batch, Template, assemble, graph_template

__all__ = ["Candidate", "candidate_template", "candidate_batch", "evaluate", "evaluate_genomes", "simulate_controller"]

#: A candidate controller: ``(genome, gain, speed)``.
Candidate = tuple


@functools.lru_cache(maxsize=8192)
def candidate_template(genome: tuple, seed: int, gain: float, speed: float, scale: float,
                       params: Params) -> Template:
    """The compiled template of one candidate (cached on its values)."""
    return graph_template(genome_graph(genome, seed=seed, gain=gain, speed=speed, scale=scale), params)


@functools.lru_cache(maxsize=8)
def candidate_batch(keys: tuple) -> Batch:
    """The assembled batch of the candidates ``keys`` (each the arguments of :func:`candidate_template`).

    Cached on those values: the first generations of a search are the same for every DOF (the same start and
    the same offspring), so a character's fit assembles them once.
    """
    return assemble([candidate_template(*k) for k in keys], keys[0][-1])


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
    cands = [(tuple(int(x) for x in g), float(a), float(s)) for g, a, s in candidates]
    if hasattr(task, "members"):  # a family: the mean error over its members, the first member's θ
        runs = [evaluate(cands, m, seed=seed, params=params, backend=backend, batched=batched, error=error)
                for m in task.members]
        return np.mean([e for e, _ in runs], axis=0), runs[0][1]
    keys = [(g, int(seed), a, s, float(task.scale), params) for g, a, s in cands]
    theta0 = float(task.reference[0])
    if batched:
        theta = _run(keys, task.target, theta0, params, backend)
    else:
        theta = np.vstack([_run([k], task.target, theta0, params, backend) for k in keys])
    errs = np.asarray(SEARCH_ERROR(task.reference, theta) if error is None else error(task, theta), dtype=float)
    return errs, theta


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
