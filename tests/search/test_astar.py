"""Algorithm 2 on exact tiny cases and on real DOFs."""

from dataclasses import replace

import numpy as np
import pytest

from snnctl.errors import SearchError
from snnctl.lang import POOL_SIZES
from snnctl.motion import cubic, load_bundled
from snnctl.motion.error import err_mean
from snnctl.search import (
    START,
    Execution,
    SearchSettings,
    astar,
    evaluate,
    evaluate_genomes,
    fit_dof,
    make_task,
    mutate,
    tune_genes,
    with_drive,
)


@pytest.fixture(scope="module")
def knee():
    return make_task(load_bundled("walk"), "RightKnee.z")


def test_paper_neighbourhood_has_180_distinct_offspring():
    kids = mutate(START)
    assert len(kids) == len(set(kids)) == 180
    for k in kids:
        assert sum(a != b for a, b in zip(k[:5], START[:5])) == 1
        assert k[5] != START[5] and k[6] != START[6] and k[5] in POOL_SIZES and k[6] in POOL_SIZES


def test_single_value_change_neighbourhood():
    kids = mutate((1, 0, 1, 1, 0, 15, 15), "single")
    assert len(kids) == len(set(kids)) == 17
    assert all(sum(a != b for a, b in zip(k, (1, 0, 1, 1, 0, 15, 15))) == 1 for k in kids)


class _Fake:
    """An error landscape with a known optimum, to test the search logic exactly."""

    def __init__(self, best):
        self.best = best
        self.calls = []

    def error(self, g):
        return sum(abs(a - b) for a, b in zip(g, self.best)) / 100 + 0.01

    def __call__(self, candidates, task, **kw):
        genomes = [c[0] for c in candidates]
        assert all(c[1:] == (1.0, 1.0) for c in candidates), "the discrete phase uses the neutral genes"
        self.calls.append(genomes)
        return np.array([self.error(g) for g in genomes]), np.zeros((len(genomes), 3))


def test_best_first_logic_on_a_known_landscape(monkeypatch, knee):
    fake = _Fake((1, 0, 0, 0, 0, 50, 50))
    monkeypatch.setattr(astar, "evaluate", fake)
    r = fit_dof(knee, SearchSettings.preset("refine", eps=0.0, limit=400, neighbourhood="single", tune=False))
    # every generation is one batch, and no genome is evaluated twice
    flat = [g for call in fake.calls for g in call]
    assert len(flat) == len(set(flat)) == r.n_evaluated <= 400
    assert [g for g, _ in r.trace] == flat and fake.calls[0] == [START]
    assert r.genome == (1, 0, 0, 0, 0, 50, 50) and r.error == pytest.approx(0.01)
    # the parent of each generation was the best genome evaluated so far that had not been a parent
    seen, parents = {}, set()
    for call in fake.calls:
        if seen:
            best = min((e, i, g) for i, (g, e) in enumerate(seen.items()) if g not in parents)[2]
            assert set(call) <= set(mutate(best, "single"))
            parents.add(best)
        seen.update({g: fake.error(g) for g in call})


def test_limit_is_exact_and_eps_stops(monkeypatch, knee):
    monkeypatch.setattr(astar, "evaluate", _Fake((1, 1, 1, 1, 1, 50, 50)))
    # (a fake error landscape has no simulation to cut: prune=False sends every generation to it)
    r = fit_dof(knee, SearchSettings.preset("paper", eps=0.0, limit=270), execution=Execution(prune=False))
    assert r.n_evaluated == 270 and r.stopped == "limit" and r.n_generations == 3
    monkeypatch.setattr(astar, "evaluate", _Fake(START))
    r = fit_dof(knee, SearchSettings.preset("paper", eps=0.05, limit=270), execution=Execution(prune=False))
    assert r.n_evaluated == 1 and r.stopped == "eps"


def test_refine_expands_wide_once_then_by_single_value_changes(monkeypatch, knee):
    fake = _Fake((1, 0, 1, 0, 0, 35, 20))
    monkeypatch.setattr(astar, "evaluate", fake)
    r = fit_dof(knee, SearchSettings.preset("refine", tune=False))
    assert fake.calls[0] == [START] and len(fake.calls[1]) == 180
    assert all(len(c) <= 17 for c in fake.calls[2:]) and r.n_evaluated == 270
    # the paper's neighbourhood never changes a pool size alone, so only refinement reaches the optimum
    assert r.genome == (1, 0, 1, 0, 0, 35, 20) and r.error == pytest.approx(0.01)
    p = fit_dof(knee, SearchSettings.preset("paper", eps=0.0), execution=Execution(prune=False))
    assert p.error > r.error


def test_cancellation_between_generations(monkeypatch, knee):
    monkeypatch.setattr(astar, "evaluate", _Fake((1, 1, 1, 1, 1, 50, 50)))
    r = fit_dof(knee, SearchSettings.preset("refine", eps=0.0, limit=1000), should_stop=lambda: True)
    assert r.stopped == "cancelled" and r.n_evaluated == 1


@pytest.mark.parametrize("kw,message", [
    ({"eps": -0.1}, "eps = -0.1 is out of range; allowed: 0 to 1"),
    ({"limit": 0}, "limit = 0 is out of range"),
    ({"limit": 2.5}, "limit = 2.5"),
    ({"neighbourhood": "wide"}, "neighbourhood 'wide' is unknown; allowed: paper, single"),
    ({"search": "fast"}, "search 'fast' is unknown; allowed: refine, paper"),
])
def test_bad_options(kw, message, knee):
    with pytest.raises(SearchError, match=message):
        fit_dof(knee, SearchSettings.preset(**kw))


def test_real_search_is_seeded_and_consistent(knee):
    a = fit_dof(knee, SearchSettings.preset("refine", limit=60), seed=3)
    b = fit_dof(knee, SearchSettings.preset("refine", limit=60), seed=3)
    assert a.trace == b.trace and a.genome == b.genome and (a.gain, a.speed) == (b.gain, b.speed)
    assert a.error <= min(e for _, e in a.trace) and a.scale == knee.scale
    # the stored reconstruction is the chosen controller's, and its error is what the result says
    from snnctl.search.task import with_ease_policy

    fitted = with_ease_policy(knee, SearchSettings.preset("refine").ease)  # the task as the fit drove it
    errs, theta = evaluate([(a.genome, a.gain, a.speed, a.lead)], fitted, seed=3)
    assert np.array_equal(theta[0], a.theta) and errs[0] == a.error
    # batched and sequential evaluation agree exactly
    g = [a.genome, START, (1, 1, 1, 1, 1, 50, 50)]
    e1, t1 = evaluate_genomes(g, knee, seed=3)
    e2, t2 = evaluate_genomes(g, knee, seed=3, batched=False)
    assert np.array_equal(t1, t2)


def test_search_improves_on_the_shortest_word_and_beats_cubic_on_the_knee(knee):
    r = fit_dof(knee)
    assert r.error < r.trace[0][1]
    # the walk's right knee: the default search beats a natural cubic spline through the same triggers
    assert r.error < err_mean(knee.reference, cubic(knee.triggers, knee.t))


def test_tuning_never_worsens_and_stays_in_bounds(knee):
    genomes = [(1, 1, 0, 1, 1, 20, 20), (0, 1, 1, 0, 0, 35, 35)]
    g, gain, speed, e, theta, n = tune_genes(knee, genomes, seed=0, params=astar.DEFAULT_PARAMS)
    neutral, _ = evaluate([(x, 1.0, 1.0) for x in genomes], knee)
    assert e <= neutral.min() and g in genomes and n > 25
    assert astar.GAIN_RANGE[0] <= gain <= astar.GAIN_RANGE[1] and astar.SPEED_RANGE[0] <= speed <= astar.SPEED_RANGE[1]
    e2, th2 = evaluate([(g, gain, speed)], knee)
    assert e2[0] == e and np.array_equal(th2[0], theta)


def test_paper_search_works_in_radians_with_its_own_parameters(knee):
    r = fit_dof(knee, SearchSettings.preset("paper"))
    assert r.scale == 1.0 and (r.gain, r.speed) == (1.0, 1.0) and r.stopped in ("eps", "limit")
    paper_task = with_drive(replace(knee, scale=1.0), "staircase", 0.0)  # Algorithm 1's staircase, as printed
    assert r.drive == "staircase" and r.lead == 0.0
    errs, _ = evaluate([(r.genome, 1.0, 1.0)], paper_task, params=astar.ABSOLUTE_PARAMS)
    assert errs[0] == r.error


@pytest.mark.parametrize("genome", [(0, 0, 0, 0, 0, 1, 1), (1, 1, 1, 1, 1, 50, 35), (1, 0, 1, 1, 0, 15, 15),
                                    (0, 1, 0, 0, 1, 10, 20)])
@pytest.mark.parametrize("gain, speed, scale", [(1.0, 1.0, 1.0), (0.917004043205, 3.084421650816, 1.2982965874234977),
                                                (4.0, 0.25, 0.0241), (1.5, 0.8, 0.3)])
def test_candidate_templates_are_the_graphs_templates_bit_for_bit(genome, gain, speed, scale):
    from snnctl.network import genome_graph
    from snnctl.search.evaluate import candidate_template
    from snnctl.sim import ABSOLUTE_PARAMS, DEFAULT_PARAMS
    from snnctl.sim.reference import graph_template

    for params in (DEFAULT_PARAMS, ABSOLUTE_PARAMS):
        fast = candidate_template(genome, 3, gain, speed, scale, params)
        slow = graph_template(genome_graph(genome, seed=3, gain=gain, speed=speed, scale=scale), params)
        for name in slow._fields:
            a, b = getattr(fast, name), getattr(slow, name)
            assert (np.array_equal(a, b) and np.asarray(a).tobytes() == np.asarray(b).tobytes()
                    if isinstance(b, np.ndarray) else a == b), name
