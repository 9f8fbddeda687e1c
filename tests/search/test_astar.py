"""Algorithm 2 on exact tiny cases and on real DOFs."""

import numpy as np
import pytest

from snnctl.errors import SearchError
from snnctl.lang import POOL_SIZES
from snnctl.motion import cubic, load_bundled
from snnctl.search import START, evaluate_genomes, fit_dof, make_task, mutate, track_error
from snnctl.search import astar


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

    def __call__(self, genomes, task, **kw):
        self.calls.append(list(genomes))
        return np.array([self.error(g) for g in genomes]), np.zeros((len(genomes), 3))


def test_best_first_logic_on_a_known_landscape(monkeypatch, knee):
    fake = _Fake((1, 0, 0, 0, 0, 50, 50))
    monkeypatch.setattr(astar, "evaluate_genomes", fake)
    r = fit_dof(knee, eps=0.0, limit=400, neighbourhood="single")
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
    monkeypatch.setattr(astar, "evaluate_genomes", _Fake((1, 1, 1, 1, 1, 50, 50)))
    r = fit_dof(knee, eps=0.0, limit=270)
    assert r.n_evaluated == 270 and r.stopped == "limit" and r.n_generations == 3
    monkeypatch.setattr(astar, "evaluate_genomes", _Fake(START))
    r = fit_dof(knee, eps=0.05, limit=270)
    assert r.n_evaluated == 1 and r.stopped == "eps"


def test_cancellation_between_generations(monkeypatch, knee):
    monkeypatch.setattr(astar, "evaluate_genomes", _Fake((1, 1, 1, 1, 1, 50, 50)))
    r = fit_dof(knee, eps=0.0, limit=1000, should_stop=lambda: True)
    assert r.stopped == "cancelled" and r.n_evaluated == 1


@pytest.mark.parametrize("kw,message", [
    ({"eps": -0.1}, "eps = -0.1 is out of range; allowed: 0 to 1"),
    ({"limit": 0}, "limit = 0 is out of range"),
    ({"limit": 2.5}, "limit = 2.5"),
    ({"neighbourhood": "wide"}, "neighbourhood 'wide' is unknown; allowed: paper, single"),
])
def test_bad_options(kw, message, knee):
    with pytest.raises(SearchError, match=message):
        fit_dof(knee, **kw)


def test_real_search_is_seeded_and_consistent(knee):
    a = fit_dof(knee, limit=60, eps=0.0, seed=3)
    b = fit_dof(knee, limit=60, eps=0.0, seed=3)
    assert a.trace == b.trace and a.genome == b.genome
    assert a.n_evaluated == 60 and a.error == min(e for _, e in a.trace)
    # the stored reconstruction is the best genome's, and its error is what the trace says
    errs, theta = evaluate_genomes([a.genome], knee, seed=3)
    assert np.allclose(theta[0], a.theta) and errs[0] == pytest.approx(a.error)
    # batched and sequential evaluation agree exactly
    g = [a.genome, START, (1, 1, 1, 1, 1, 50, 50)]
    e1, t1 = evaluate_genomes(g, knee, seed=3)
    e2, t2 = evaluate_genomes(g, knee, seed=3, batched=False)
    assert np.array_equal(t1, t2)


def test_search_improves_on_the_shortest_word_and_tracks_the_knee(knee):
    r = fit_dof(knee)
    start_err = r.trace[0][1]
    assert r.error < start_err
    assert r.error < 0.1
    cub = float(track_error(knee.reference, cubic(knee.triggers, knee.t)))
    # recorded, not asserted here: validation/ measures SNN vs cubic on every DOF
    assert np.isfinite(cub)
