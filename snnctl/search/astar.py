"""Algorithm 2: best-first (A*-like) search over genomes for one DOF.

Start from the shortest word ``[0,0,0,0,0,1,1]``. Repeatedly take the best evaluated genome that has not yet
been a parent, evaluate all of its offspring that were never evaluated — **one batch per generation** on the
chosen backend — and insert them into a record sorted by error. Stop when the best error is at most ``eps``
or when ``limit`` genomes have been evaluated (the last generation is cut to the remaining budget, in the
neighbourhood's fixed order, so the count never exceeds ``limit``).

Neighbourhoods
--------------
``"paper"`` (default)
    The paper's count of 180 offspring per parent, "5 possible binary mutations × 6² MN pool size mutations":
    flip exactly one of the five binary genes *and* move both pool sizes to any of their six other values.
    This does not match the paper's own definition of a mutation ("a single allowed value change"), but it
    is the number the paper reports, so it is the default.
``"single"``
    The "single value change" definition: flip one binary gene (5) or change one pool size to one of its six
    other values (12): 17 offspring per parent.

The error is the per-sample mean ERR (Eq. 5 divided by the number of samples; see
:mod:`snnctl.motion.error` for why ε = 0.08 needs a per-sample measure).

Examples
--------
>>> len(mutate((0, 0, 0, 0, 0, 1, 1))), len(mutate((0, 0, 0, 0, 0, 1, 1), "single"))
(180, 17)
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np

from snnctl.errors import SearchError
from snnctl.lang import format_word, genome_to_word, validate_genome
from snnctl.lang.genome import POOL_SIZES
from snnctl.search.evaluate import evaluate_genomes
from snnctl.sim import DEFAULT_PARAMS

__all__ = ["START", "NEIGHBOURHOODS", "FitResult", "mutate", "fit_dof", "check_search_options"]

START = (0, 0, 0, 0, 0, 1, 1)
NEIGHBOURHOODS = ("paper", "single")


@dataclass(frozen=True, eq=False)
class FitResult:
    """The outcome of :func:`fit_dof`."""

    dof: str
    genome: tuple
    word: str
    error: float
    n_evaluated: int
    trace: tuple
    theta: np.ndarray
    seed: int
    n_generations: int
    stopped: str  # "eps", "limit", "exhausted" or "cancelled"


def mutate(genome, neighbourhood="paper"):
    """Offspring of ``genome`` in a fixed order (see the module docstring)."""
    g = tuple(genome)
    bits, n_p, n_m = g[:5], g[5], g[6]
    other_p = [n for n in POOL_SIZES if n != n_p]
    other_m = [n for n in POOL_SIZES if n != n_m]
    out = []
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
        raise SearchError(f"neighbourhood {neighbourhood!r} is unknown; allowed: {', '.join(NEIGHBOURHOODS)}")
    return out


def check_search_options(eps, limit, neighbourhood="paper"):
    """Raise :class:`SearchError` for options out of range."""
    if not isinstance(eps, (int, float)) or not (0.0 <= eps <= 1.0) or eps != eps:
        raise SearchError(f"eps = {eps!r} is out of range; allowed: 0 to 1 (a per-sample ERR; default 0.08)")
    if isinstance(limit, bool) or not isinstance(limit, int) or not (1 <= limit <= 1568):
        raise SearchError(f"limit = {limit!r} is out of range; allowed: a whole number from 1 to 1568 "
                          "(the number of genomes; default 270)")
    if neighbourhood not in NEIGHBOURHOODS:
        raise SearchError(f"neighbourhood {neighbourhood!r} is unknown; allowed: {', '.join(NEIGHBOURHOODS)}")


def fit_dof(task, *, backend="reference", eps=0.08, limit=270, neighbourhood="paper", seed=0,
            params=DEFAULT_PARAMS, start=START, should_stop=None, batched=True, error=None):
    """Search the genome that best reproduces one DOF (Algorithm 2).

    Parameters
    ----------
    task : DofTask
    backend : {"reference", "brian2"}
    eps : float
        Stop once the best per-sample ERR is at most this (default 0.08, §4.7).
    limit : int
        Evaluate at most this many genomes (default 270, §4.7).
    neighbourhood : {"paper", "single"}
    seed : int
        Seed of the motor weights of every candidate.
    start : sequence of int
        The first generation (default the shortest word).
    should_stop : callable, optional
        Polled before each generation; when it returns true the search ends with ``stopped="cancelled"``.
    batched : bool
        Evaluate each generation as one batch (default) or one simulation per genome (the paper's way).
    error : callable, optional
        The objective ``error(task, theta)`` -> (B,) that ranks genomes and is compared with ``eps`` (default:
        the per-sample ERR), e.g. :class:`snnctl.motion.realism.PositionVelocityError`.

    Returns
    -------
    FitResult
    """
    check_search_options(eps, limit, neighbourhood)
    start = validate_genome(start)
    errors = {}
    thetas = {}
    trace = []
    record = []  # (error, order, genome) sorted ascending
    parents = set()

    def run(generation):
        errs, th = evaluate_genomes(generation, task, seed=seed, params=params, backend=backend, batched=batched,
                                     error=error)
        for g, e, row in zip(generation, errs, th):
            e = float(e)
            errors[g] = e
            trace.append((g, e))
            bisect.insort(record, (e, len(trace), g))
            if g == record[0][2]:
                thetas.clear()
                thetas[g] = row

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
        parent = next((g for _, _, g in record if g not in parents), None)
        if parent is None:
            stopped = "exhausted"
            break
        parents.add(parent)
        offspring = [g for g in dict.fromkeys(mutate(parent, neighbourhood)) if g not in errors]
        offspring = offspring[: limit - len(trace)]
        if offspring:
            run(offspring)
            generations += 1
    best_err, _, best = record[0]
    return FitResult(dof=task.dof, genome=best, word=format_word(genome_to_word(best)), error=best_err,
                     n_evaluated=len(trace), trace=tuple(trace), theta=thetas[best], seed=seed,
                     n_generations=generations, stopped=stopped)
