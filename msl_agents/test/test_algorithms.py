"""Behaviour of the operators and of every single-objective algorithm."""

import math

import numpy as np
import pytest

from msl_agents.benchfuncs import get_function
from msl_agents.optim import (
    CK,
    GA,
    HYB,
    ORDERINGS,
    POLY,
    PSO,
    SA,
    BlendCrossover,
    BoltzmannSelection,
    GAOperators,
    GaussianMutation,
    OnStall,
    PolygamyAfter,
    PolygamyAlternate,
    Problem,
    RankRouletteSelection,
    TournamentSelection,
    UniformResetMutation,
    cuckoo_generation,
    ga_generation,
    levy_mantegna,
    minimize,
    ordering_label,
)


def sphere(x):
    return np.sum((x - 1.0) ** 2, axis=1)


def run_to_completion(gen, objective):
    """Drive an operator generator (ga_generation / cuckoo_generation) to its result."""
    try:
        x = next(gen)
        while True:
            x = gen.send(objective(x))
    except StopIteration as stop:
        return stop.value


# --------------------------------------------------------------------------- selection
def test_tournament_of_the_whole_population_size_mostly_picks_the_best():
    f = np.arange(10.0)
    idx = TournamentSelection(size=30)(f, 1000, np.random.default_rng(0))
    assert np.mean(idx == 0) > 0.9


def test_tournament_of_one_is_uniform():
    f = np.arange(10.0)
    idx = TournamentSelection(size=1)(f, 5000, np.random.default_rng(0))
    counts = np.bincount(idx, minlength=10)
    assert counts.min() > 400 and counts.max() < 600


def test_rank_roulette_weights_are_linear_in_rank_whatever_the_scale():
    rng = np.random.default_rng(0)
    f = np.array([-1e9, 3.0, 2.0, 1e12])  # ranks 0, 2, 1, 3 -> weights 4, 2, 3, 1
    idx = RankRouletteSelection()(f, 20000, rng)
    freq = np.bincount(idx, minlength=4) / 20000
    np.testing.assert_allclose(freq, np.array([4, 2, 3, 1]) / 10, atol=0.015)


def test_boltzmann_selection_pressure_rises_as_the_temperature_falls():
    sel = BoltzmannSelection(t0=4.0, cooling=0.9, t_min=0.05)
    assert sel.temperature(0) == 4.0
    assert sel.temperature(10) < sel.temperature(1)
    assert sel.temperature(10_000) == 0.05
    f = np.linspace(0.0, 1.0, 20)
    rng = np.random.default_rng(0)
    early = np.mean(sel(f, 5000, rng, generation=0) == 0)
    late = np.mean(sel(f, 5000, rng, generation=200) == 0)
    assert late > 3 * early
    assert early > 1 / 20 * 0.8  # still favours the best a little


# --------------------------------------------------------------------------- variation
def test_blend_crossover_blends_one_variable_and_swaps_one_side():
    rng = np.random.default_rng(0)
    p1 = np.tile([0.0, 0.0, 0.0], (500, 1))
    p2 = np.tile([1.0, 1.0, 1.0], (500, 1))
    c1, c2 = BlendCrossover(rate=1.0)(p1, p2, rng)
    # exactly one variable per child is strictly between the parents
    blended = (c1 > 0) & (c1 < 1)
    assert np.all(blended.sum(axis=1) <= 1)
    assert blended.sum() > 490
    np.testing.assert_allclose(c1 + c2, 1.0)  # new1 + new2 = p1 + p2 at the blend point
    assert np.all((c1 >= 0) & (c1 <= 1))


def test_blend_crossover_rate_zero_copies_parents():
    rng = np.random.default_rng(0)
    p1, p2 = rng.random((20, 4)), rng.random((20, 4))
    c1, c2 = BlendCrossover(rate=0.0)(p1, p2, rng)
    np.testing.assert_array_equal(c1, p1)
    np.testing.assert_array_equal(c2, p2)


def test_uniform_reset_mutation_rate_and_bounds():
    rng = np.random.default_rng(0)
    x = np.zeros((2000, 5))
    lo, hi = np.full(5, -3.0), np.full(5, 7.0)
    y = UniformResetMutation(rate=0.2)(x, lo, hi, rng)
    changed = y != 0
    assert abs(changed.mean() - 0.2) < 0.01
    assert np.all((y >= lo) & (y <= hi))
    np.testing.assert_array_equal(UniformResetMutation(rate=0.0)(x, lo, hi, rng), x)


def test_gaussian_mutation_stays_in_bounds():
    rng = np.random.default_rng(0)
    x = np.full((1000, 2), 0.99)
    y = GaussianMutation(rate=1.0, sigma=0.5)(x, np.zeros(2), np.ones(2), rng)
    assert np.all((y >= 0) & (y <= 1)) and np.any(y != x)


def test_mantegna_levy_steps_are_heavy_tailed_with_the_right_sigma():
    beta = 1.5
    sigma_u = (
        math.gamma(1 + beta)
        * math.sin(math.pi * beta / 2)
        / (math.gamma((1 + beta) / 2) * beta * 2 ** ((beta - 1) / 2))
    ) ** (1 / beta)
    assert sigma_u == pytest.approx(0.696575, rel=1e-5)
    s = levy_mantegna(np.random.default_rng(0), (200_000,), beta)
    med = np.median(np.abs(s))
    # far more mass beyond 10 medians than a Gaussian (which has ~1e-20 there)
    assert np.mean(np.abs(s) > 10 * med) > 0.01


# --------------------------------------------------------------------------- GA / POLY
def test_ga_generation_keeps_the_elites_and_their_values():
    rng = np.random.default_rng(0)
    x = rng.random((10, 2))
    f = sphere(x)
    ops = GAOperators(n_elite=3)
    lo, hi = np.zeros(2), np.ones(2)
    nx, nf = run_to_completion(ga_generation(x, f, lo, hi, rng, ops, False), sphere)
    best3 = np.argsort(f)[:3]
    np.testing.assert_array_equal(nx[:3], x[best3])
    np.testing.assert_array_equal(nf[:3], f[best3])
    assert nx.shape == (10, 2) and np.all((nx >= 0) & (nx <= 1))
    np.testing.assert_allclose(nf, sphere(nx))


def test_polygamy_children_descend_from_the_fittest():
    rng = np.random.default_rng(1)
    x = rng.random((40, 3)) * 10
    f = sphere(x)
    best = x[np.argmin(f)]
    ops = GAOperators(crossover=BlendCrossover(rate=1.0), mutation=UniformResetMutation(0.0))
    lo, hi = np.zeros(3), np.full(3, 10.0)

    def mean_shared(poly):
        gen = ga_generation(x, f, lo, hi, np.random.default_rng(2), ops, poly)
        kids = next(gen)
        return np.mean(np.sum(kids == best, axis=1))

    # under polygamy every child inherits variables from the fittest member
    assert mean_shared(True) > 0.9
    assert mean_shared(False) < 0.5


def test_polygamy_schedules_switch_as_documented():
    assert [PolygamyAfter(3)(g, 0) for g in range(5)] == [False, False, False, True, True]
    alt = PolygamyAlternate(5, 5)
    assert [alt(g, 0) for g in range(12)] == [False] * 5 + [True] * 5 + [False] * 2
    assert not OnStall(5)(100, 4) and OnStall(5)(100, 5)


def test_ga_counts_polygamy_generations_of_its_schedule():
    p = Problem(sphere, lower=[-5, -5], upper=[5, 5])
    res = minimize(p, GA(polygamy=PolygamyAfter(30)), 50 + 46 * 50, np.random.default_rng(0))
    assert res.info["generations"] == 50
    assert res.info["polygamy_generations"] == 20
    res = minimize(p, POLY(), 50 + 46 * 10, np.random.default_rng(0))
    assert res.info["polygamy_generations"] == 10


# --------------------------------------------------------------------------- CK
def test_cuckoo_generation_never_makes_a_nest_worse():
    rng = np.random.default_rng(0)
    x = rng.random((30, 2)) * 4 - 2
    f = sphere(x)
    lo, hi = np.full(2, -2.0), np.full(2, 2.0)
    nx, nf = run_to_completion(cuckoo_generation(x, f, lo, hi, rng), sphere)
    assert np.all(nf <= f)
    np.testing.assert_allclose(nf, sphere(nx))


def test_cuckoo_generation_asks_for_the_discovered_fraction():
    rng = np.random.default_rng(0)
    x = rng.random((1000, 2))
    f = sphere(x)
    gen = cuckoo_generation(x, f, np.zeros(2), np.ones(2), rng, pa=0.25)
    eggs = next(gen)
    walk = gen.send(sphere(eggs))
    assert eggs.shape == (1000, 2)
    assert 200 < walk.shape[0] < 300


# --------------------------------------------------------------------------- improvement
@pytest.mark.parametrize("make", [GA, POLY, CK, SA, PSO, HYB])
def test_every_algorithm_improves_on_a_shifted_sphere(make):
    d = 5
    p = Problem(sphere, lower=np.full(d, -10.0), upper=np.full(d, 10.0))
    res = minimize(p, make(), 10_000, np.random.default_rng(0))
    start = res.history[:50].min()  # best of the initial random population (~48)
    assert res.f < start * 2e-2
    assert res.f < 1.0


@pytest.mark.parametrize("make", [GA, POLY, CK, SA, PSO, HYB])
def test_every_algorithm_solves_booth_in_two_dimensions(make):
    bf = get_function("F7")
    res = minimize(bf.problem(), make(), 25000, np.random.default_rng(0))
    assert res.f < 1e-2


# --------------------------------------------------------------------------- HYB
def test_hyb_records_winning_orderings_and_stops_after_max_major():
    p = Problem(sphere, lower=[-5, -5], upper=[5, 5])
    res = minimize(p, HYB(max_major=3), 10**7, np.random.default_rng(0))
    assert res.stop == "finished"
    assert res.info["major_epochs"] == 3
    wins = res.info["winning_orderings"]
    assert len(wins) == 3 and all(0 <= w < 6 for w in wins)
    assert 0 <= res.info["best_ordering"] < 6
    order, *counts = res.info["best_schedule"]
    assert 0 <= order < 6 and all(0 <= c <= 5 for c in counts)
    assert res.n_evals < 10**7


def test_hyb_stops_at_its_target():
    p = Problem(sphere, lower=[-5, -5], upper=[5, 5])
    res = minimize(p, HYB(target=1e-6), 10**6, np.random.default_rng(0))
    assert res.stop == "finished" and res.f <= 1e-6


@pytest.mark.parametrize("mode", ["merge", "branch", "chain", "restart"])
def test_hyb_modes_all_run_and_improve(mode):
    p = Problem(sphere, lower=[-5, -5], upper=[5, 5])
    res = minimize(p, HYB(mode=mode), 6000, np.random.default_rng(0))
    assert res.n_evals == 6000 and res.f < 1e-3


def test_hyb_next_schedules_keep_the_elite_and_stay_in_range():
    h = HYB(n_schedules=10, n_elite=5, schedule_mutation=1.0)
    h.setup(Problem(sphere, lower=[0, 0], upper=[1, 1]), np.random.default_rng(0))
    sched = h._random_schedules(10)
    order = np.arange(10)[::-1]  # schedule 9 ranked best
    nxt = h._next_schedules(sched, order)
    np.testing.assert_array_equal(nxt[:5], sched[order[:5]])
    assert nxt.shape == (10, 4)
    assert np.all((nxt[:, 0] >= 0) & (nxt[:, 0] < 6))
    assert np.all((nxt[:, 1:] >= 0) & (nxt[:, 1:] <= 5))


def test_orderings_are_the_six_permutations_in_thesis_order():
    assert len(set(ORDERINGS)) == 6
    assert all(sorted(o) == ["CK", "GA", "POLY"] for o in ORDERINGS)
    assert ordering_label(0) == "GA, POLY, CK" and ordering_label(5) == "CK, POLY, GA"
