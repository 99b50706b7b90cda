"""NSGA-II: dominance, sorting, crowding and hypervolume on hand-made fronts; ZDT vs pymoo."""

import numpy as np
import pytest

from msl_agents.benchfuncs import zdt_problem
from msl_agents.errors import AlgorithmConfigError
from msl_agents.optim import (
    NSGA2,
    GAVariation,
    Problem,
    crowding_distance,
    hypervolume_2d,
    minimize,
    non_dominated_sort,
)
from msl_agents.optim.nsga2 import binary_tournament, dominates, survive

# Three hand-made fronts: A on front 0, B dominated only by A, C dominated by B.
FRONTS = np.array(
    [
        [1.0, 5.0], [2.0, 3.0], [4.0, 1.0],  # front 0
        [2.0, 6.0], [3.0, 4.0], [5.0, 2.0],  # front 1
        [6.0, 6.0],                          # front 2
        [4.0, 1.0],                          # duplicate of a front-0 point: also front 0
    ]
)


def test_dominance_needs_no_worse_everywhere_and_better_somewhere():
    d = dominates(np.array([[1.0, 1.0], [1.0, 2.0]]), np.array([[1.0, 2.0], [1.0, 1.0]]))
    assert d.tolist() == [[True, False], [False, False]]
    assert not dominates(np.array([[1.0, 1.0]]), np.array([[1.0, 1.0]]))[0, 0]


def test_non_dominated_sort_finds_the_hand_made_fronts():
    rank = non_dominated_sort(FRONTS)
    assert rank.tolist() == [0, 0, 0, 1, 1, 1, 2, 0]


def test_non_dominated_sort_of_a_chain_and_of_an_antichain():
    chain = np.array([[3.0, 3.0], [1.0, 1.0], [2.0, 2.0]])
    assert non_dominated_sort(chain).tolist() == [2, 0, 1]
    anti = np.column_stack([np.arange(5.0), -np.arange(5.0)])
    assert np.all(non_dominated_sort(anti) == 0)


def test_crowding_distance_by_hand():
    f = np.array([[0.0, 4.0], [1.0, 3.0], [3.0, 1.0], [4.0, 0.0]])
    cd = crowding_distance(f)
    assert np.isinf(cd[0]) and np.isinf(cd[3])
    # member 1: (3 - 0)/4 + (4 - 1)/4 = 1.5 ; member 2: (4 - 1)/4 + (3 - 0)/4 = 1.5
    np.testing.assert_allclose(cd[1:3], [1.5, 1.5])
    f2 = np.array([[0.0, 4.0], [0.5, 3.5], [3.0, 1.0], [4.0, 0.0]])
    cd2 = crowding_distance(f2)
    # the crowded member 1 gets less than the isolated member 2
    np.testing.assert_allclose(cd2[1:3], [(3.0 - 0.0) / 4 + (4.0 - 1.0) / 4, (4 - 0.5) / 4 * 2])
    assert cd2[1] < cd2[2]
    assert np.all(np.isinf(crowding_distance(f[:2])))


def test_survival_keeps_whole_better_fronts_then_the_least_crowded():
    f = np.array(
        [[0.0, 4.0], [1.0, 3.0], [1.1, 2.9], [4.0, 0.0], [5.0, 5.0], [6.0, 6.0]]
    )
    keep, rank, crowd = survive(f, 3)
    # front 0 has four members; the two extremes (inf) and the less crowded middle one
    # (member 2: 0.75 + 0.75 against member 1: 0.275 + 0.275) stay
    assert set(keep.tolist()) == {0, 2, 3}
    assert np.all(rank == 0)
    keep5, rank5, _ = survive(f, 5)
    assert set(keep5.tolist()) == {0, 1, 2, 3, 4}
    assert rank5.tolist() == [0, 0, 0, 0, 1]


def test_survival_lets_copies_of_a_point_compete_only_once():
    x = np.array([[0.0], [0.0], [0.0], [1.0], [2.0]])
    f = np.array([[0.0, 1.0], [0.0, 1.0], [0.0, 1.0], [1.0, 2.0], [2.0, 3.0]])
    keep, _, _ = survive(f, 3, x)
    assert sorted(keep.tolist())[1:] == [3, 4]


def test_binary_tournament_prefers_lower_rank_then_larger_crowding():
    rank = np.array([0, 1])
    crowd = np.array([0.1, 5.0])
    idx = binary_tournament(rank, crowd, 4000, np.random.default_rng(0))
    # pairs (0,1)/(1,0) go to 0; (0,0)/(1,1) are self-pairs
    assert np.mean(idx == 0) == pytest.approx(0.75, abs=0.03)
    same = np.array([0, 0])
    idx = binary_tournament(same, crowd, 4000, np.random.default_rng(0))
    assert np.mean(idx == 1) == pytest.approx(0.75, abs=0.03)


def test_hypervolume_2d_by_hand():
    f = np.array([[1.0, 3.0], [2.0, 2.0], [3.0, 1.0], [2.5, 2.5], [5.0, 0.0]])
    # ref (4, 4): the dominated (2.5, 2.5) and the point beyond ref (5, 0) add nothing
    assert hypervolume_2d(f, (4.0, 4.0)) == pytest.approx(3 * 1 + 2 * 1 + 1 * 1)
    assert hypervolume_2d(np.empty((0, 2)), (1, 1)) == 0.0


def test_nsga2_final_set_is_mutually_non_dominated_and_spread():
    res = minimize(zdt_problem(1, n_var=10), NSGA2(pop_size=40), 4000, np.random.default_rng(0))
    assert res.n_evals == 4000
    assert not dominates(res.f, res.f).any()
    assert res.f[:, 0].max() - res.f[:, 0].min() > 0.5
    assert res.x.shape[1] == 10


def test_nsga2_with_the_hybrids_ga_operators_also_converges():
    p = zdt_problem(1, n_var=5)
    res = minimize(p, NSGA2(pop_size=40, variation=GAVariation()), 4000, np.random.default_rng(0))
    assert hypervolume_2d(res.f, (1.1, 1.1)) > 0.6


def test_nsga2_needs_a_multi_objective_problem():
    p = Problem(lambda x: x.sum(axis=1), lower=[0, 0], upper=[1, 1])
    with pytest.raises(AlgorithmConfigError):
        minimize(p, NSGA2(), 100, np.random.default_rng(0))


def test_nsga2_is_deterministic_by_seed():
    p = zdt_problem(2, n_var=6)
    a = minimize(p, NSGA2(pop_size=20), 600, np.random.default_rng(4))
    b = minimize(p, NSGA2(pop_size=20), 600, np.random.default_rng(4))
    np.testing.assert_array_equal(a.f, b.f)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # pymoo's own np.row_stack
@pytest.mark.parametrize("which", [1, 2, 3])
def test_nsga2_hypervolume_within_one_percent_of_pymoo_on_zdt(which):
    from pymoo.algorithms.moo.nsga2 import NSGA2 as PymooNSGA2
    from pymoo.indicators.hv import HV
    from pymoo.optimize import minimize as pymoo_minimize
    from pymoo.problems import get_problem

    ref = np.array([1.1, 1.1])
    budget, seeds = 20_000, range(3)
    ours = [
        hypervolume_2d(
            minimize(zdt_problem(which), NSGA2(), budget, np.random.default_rng(s)).f, ref
        )
        for s in seeds
    ]
    theirs = [
        HV(ref_point=ref)(
            pymoo_minimize(
                get_problem(f"zdt{which}"), PymooNSGA2(pop_size=100), ("n_evals", budget),
                seed=s, verbose=False,
            ).F
        )
        for s in seeds
    ]
    ratio = np.mean(ours) / np.mean(theirs)
    print(f"ZDT{which}: HV ours {np.mean(ours):.5f} pymoo {np.mean(theirs):.5f} ratio {ratio:.4f}")
    assert abs(ratio - 1) <= 0.01
