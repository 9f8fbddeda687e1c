"""Pruning in the discrete phase: runs that cannot rank among the best are cut, and nothing the search
decides changes (exact cases on the kernel, then whole searches with and without it)."""

import importlib

import numpy as np
import pytest

from snnctl.lang import genome_to_word
from snnctl.lang.genome import POOL_SIZES
from snnctl.motion import load_bundled
from snnctl.network import word_to_graph
from snnctl.search import Execution, SearchSettings, fit_dof, make_task
from snnctl.search.task import with_drive
from snnctl.sim.kernel import PRUNE_MARGIN, simulate_compiled, simulate_pruned
from snnctl.sim.reference import compile_batch

astar = importlib.import_module("snnctl.search.astar")


def _random_batch(rng, n):
    genomes = [list(rng.integers(0, 2, 5)) + list(rng.choice(POOL_SIZES, 2)) for _ in range(n)]
    return compile_batch([word_to_graph(genome_to_word(g), seed=int(rng.integers(0, 99))) for g in genomes])


@pytest.mark.parametrize("seed", range(6))
def test_kernel_cuts_only_runs_worse_than_the_keep_best_and_leaves_the_others_bit_identical(seed):
    rng = np.random.default_rng(seed)
    B, n = int(rng.integers(2, 25)), 600
    net = _random_batch(rng, B)
    t = np.arange(n) * 1e-3
    drive = 0.4 * np.sin(2 * np.pi * t * rng.uniform(0.5, 2.0))
    ref = drive + rng.normal(0, 0.02, n)
    keep = int(rng.integers(1, 5))
    theta, sums, steps = simulate_pruned(net, drive, ref, keep=keep, theta0=0.0)
    full = simulate_compiled(net, np.broadcast_to(drive, (B, n)), theta0=0.0, spikes=False)["theta"]
    whole = steps == n
    assert np.array_equal(theta[whole], full[whole])  # bit for bit
    seq = np.cumsum(np.abs(full - ref), axis=1)  # sequential sums, as the kernel adds them
    assert np.array_equal(sums[whole], seq[whole, -1])
    for b in np.nonzero(~whole)[0]:
        assert np.all(np.isnan(theta[b, steps[b]:])) and np.array_equal(theta[b, :steps[b]], full[b, :steps[b]])
        assert sums[b] == seq[b, steps[b] - 1]  # the sum up to the cut, a lower bound of the whole one
        before = np.sort(seq[:b][whole[:b], -1])
        assert before.size >= keep and sums[b] > before[keep - 1] * (1 + PRUNE_MARGIN)
    # so every cut run is worse than `keep` whole ones
    if (~whole).any():
        assert np.sum(seq[whole, -1] < seq[~whole, -1].min()) >= keep


def test_kernel_takes_earlier_best_sums_and_cuts_from_the_first_run():
    rng = np.random.default_rng(7)
    net = _random_batch(rng, 6)
    drive = np.full(400, 0.3)
    ref = np.linspace(0.1, 0.3, 400)  # 0.1 away at the start
    _, _, steps = simulate_pruned(net, drive, ref, keep=2, best=[0.0, 0.0], theta0=0.0)
    assert np.all(steps == 1)  # nothing can beat two perfect runs: every run stops at its first distance
    _, _, steps = simulate_pruned(net, drive, ref, keep=2, best=[np.inf], theta0=0.0)
    assert steps[0] == steps[1] == 400  # one known sum is not two: the first two runs are whole


def _tasks(names=("RightKnee.z", "LeftShoulder.y", "Chest.x", "Root.y")):
    m = load_bundled("walk")
    return [with_drive(make_task(m, d), "staircase", 0.0) for d in names]


def _same(a, b):
    assert (a.genome, a.error, a.n_evaluated, a.stopped, a.n_generations) == \
        (b.genome, b.error, b.n_evaluated, b.stopped, b.n_generations)
    assert (a.gain, a.speed, a.lead) == (b.gain, b.speed, b.lead) and np.array_equal(a.theta, b.theta)
    assert [g for g, _ in a.trace] == [g for g, _ in b.trace]
    cut = 0
    for (_, ea), (_, eb) in zip(a.trace, b.trace):
        assert ea == eb or ea < eb  # exact, or a lower bound of the whole-clip error
        cut += ea < eb
    return cut


def test_the_paper_search_prunes_by_default_and_finds_exactly_the_same():
    cut = 0
    for task in _tasks():
        a, b = fit_dof(task, SearchSettings.preset("paper")), fit_dof(task, SearchSettings.preset("paper"),
                       execution=Execution(prune=False))
        cut += _same(a, b)
    assert cut > 100  # it did cut (the 270-genome searches of 4 DOFs)


def test_more_parents_than_kept_are_made_exact_first(monkeypatch):
    """With one genome kept beyond the parents, the refine search (many single-change expansions) needs cut
    genomes as parents: they are simulated whole before they are chosen, and nothing changes."""
    monkeypatch.setattr(astar, "_PRUNE_KEEP", 1)
    made_whole = []
    orig = astar.evaluate

    def spy(cands, task, **kw):
        cands = list(cands)
        if kw.get("error") is None and all(len(c) == 3 and c[1:] == (1.0, 1.0) for c in cands):
            made_whole.append(len(cands))
        return orig(cands, task, **kw)

    monkeypatch.setattr(astar, "evaluate", spy)
    m = load_bundled("walk")
    for d in ("RightKnee.z", "LeftHip.z"):
        task = make_task(m, d)
        a = fit_dof(task, SearchSettings.preset("refine", tune=False), execution=Execution(prune=True))
        b = fit_dof(task, SearchSettings.preset("refine", tune=False), execution=Execution(prune=False))
        _same(a, b)
    assert made_whole  # the lazy path ran


def test_no_pruning_for_a_custom_error_a_family_or_the_default_search():
    from snnctl.search.task import make_family_task

    task = _tasks(("RightKnee.z",))[0]

    def my_error(t, theta):
        return np.abs(theta - t.reference).mean(axis=1)

    a = fit_dof(task, SearchSettings.preset("paper"), error=my_error)
    assert a.trace == fit_dof(task, SearchSettings.preset("paper"), error=my_error,
                              execution=Execution(prune=False)).trace
    m = load_bundled("walk")
    a = fit_dof(make_task(m, "RightKnee.z"),
                SearchSettings.preset("refine", tune=False))  # refine: no pruning by default
    assert a.trace == fit_dof(make_task(m, "RightKnee.z"), SearchSettings.preset("refine", tune=False),
                              execution=Execution(prune=False)).trace
    fam = make_family_task([load_bundled("turn_left0"), load_bundled("turn_right0")], "RightKnee.z")
    a = fit_dof(fam, SearchSettings.preset("paper", limit=60))
    assert a.trace == fit_dof(fam, SearchSettings.preset("paper", limit=60), execution=Execution(prune=False)).trace
