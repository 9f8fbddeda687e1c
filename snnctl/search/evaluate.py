"""Evaluating genomes on a task: one batch per generation, on any backend.

Graphs of genome words are cached per (genome, seed), so a worker that fits many DOFs builds each of the
1,568 graphs at most once.
"""

from __future__ import annotations

import functools

import numpy as np

from snnctl.lang import genome_to_word
from snnctl.motion.error import SEARCH_ERROR
from snnctl.network import word_to_graph
from snnctl.sim import DEFAULT_PARAMS, simulate

__all__ = ["genome_graph", "evaluate_genomes", "simulate_theta", "simulate_controller", "track_error"]


@functools.lru_cache(maxsize=4096)
def genome_graph(genome, seed=0):
    """The (cached) network graph of a genome word."""
    return word_to_graph(genome_to_word(genome), seed=seed)


def track_error(reference, theta):
    """The search's error, :data:`snnctl.motion.error.SEARCH_ERROR` (per-sample mean ERR), along the last axis."""
    return SEARCH_ERROR(reference, theta)


def evaluate_genomes(genomes, task, *, seed=0, params=DEFAULT_PARAMS, backend="reference", batched=True,
                     error=None):
    """Simulate ``genomes`` on ``task``'s target; return (errors (B,), theta (B, n_steps)).

    ``batched=False`` runs one simulation per genome in sequence (the paper's way; a baseline for timings).
    ``error``: the objective, called as ``error(task, theta)`` -> (B,) (e.g.
    :class:`snnctl.motion.realism.PositionVelocityError`); default :func:`track_error` of the reference.
    """
    graphs = [genome_graph(tuple(g), seed) for g in genomes]
    theta0 = float(task.reference[0])
    if batched:
        theta = simulate_theta(graphs, task.target, theta0=theta0, params=params, backend=backend)
    else:
        theta = np.vstack([simulate([G], task.target, params=params, backend=backend, theta0=theta0).theta
                           for G in graphs])
    return (track_error(task.reference, theta) if error is None else np.asarray(error(task, theta))), theta


def simulate_theta(graphs, target, *, theta0, params=DEFAULT_PARAMS, backend="reference"):
    """θ (B, n_steps) of a batch of graphs driven by ``target`` ((n_steps,) or (B, n_steps)), without spikes."""
    return simulate(graphs, target, params=params, backend=backend, theta0=theta0, spikes=False).theta


def simulate_controller(word, target, *, theta0, seed=0, params=DEFAULT_PARAMS, backend="reference"):
    """Drive one controller (any word of the language) with ``target``; return θ on the same grid."""
    G = word_to_graph(word, seed=seed)
    return simulate([G], np.asarray(target, dtype=float), params=params, backend=backend,
                    theta0=float(theta0)).theta[0]
