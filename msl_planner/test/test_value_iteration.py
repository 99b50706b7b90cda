"""Unit tests of value iteration and policy extraction (msl_planner.value_iteration)."""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from msl_planner.errors import MdpConfigError, UnreachableGoalError
from msl_planner.mdp import GridMDP, grid_mdp, parse_ascii_grid
from msl_planner.value_iteration import (
    extract_policy,
    greedy_path,
    policy_evaluation,
    q_values,
    reachability,
    value_iteration,
    value_iteration_naive,
    value_iteration_sparse,
)


def _bfs_distance(mdp: GridMDP, goals: np.ndarray) -> np.ndarray:
    """Moves from every state to the nearest goal in the one-step move graph (-1: none)."""
    dist = np.full(mdp.n_states, -1)
    # predecessors: t is reached from s by some direction
    preds: list[list[int]] = [[] for _ in range(mdp.n_states)]
    for d in range(mdp.succ.shape[0]):
        for s, t in enumerate(mdp.succ[d]):
            if t != s and not mdp.terminal[s]:
                preds[int(t)].append(s)
    queue = deque(int(g) for g in goals)
    for g in goals:
        dist[g] = 0
    while queue:
        t = queue.popleft()
        for s in preds[t]:
            if dist[s] < 0:
                dist[s] = dist[t] + 1
                queue.append(s)
    return dist


def test_deterministic_corridor_values_are_minus_the_distance() -> None:
    mdp = grid_mdp(np.zeros((1, 6), bool), [(0, 5)], connectivity=4, p_intended=1.0,
                   goal_reward=10.0)
    res = value_iteration(mdp)
    assert res.converged
    np.testing.assert_allclose(res.values, [5, 6, 7, 8, 9, 10])
    assert (res.policy[:5] == 0).all()  # all go east
    assert res.policy[5] == -1


def test_slippery_corridor_needs_one_over_p_attempts_per_cell() -> None:
    # In a one-row corridor every slip (north/south) is blocked, so each move east
    # succeeds with p: the expected number of actions per cell is 1/p.
    p = 0.8
    mdp = grid_mdp(np.zeros((1, 5), bool), [(0, 4)], connectivity=4, p_intended=p)
    res = value_iteration(mdp, tol=1e-12)
    expected = -np.arange(4, -1, -1) / p
    np.testing.assert_allclose(res.values, expected, atol=1e-9)


def test_discounted_corridor_values_are_gamma_powers() -> None:
    mdp = grid_mdp(np.zeros((1, 5), bool), [(0, 4)], connectivity=4, p_intended=1.0,
                   living_cost=0.0, goal_reward=1.0, gamma=0.9)
    res = value_iteration(mdp, tol=1e-12)
    np.testing.assert_allclose(res.values, 0.9 ** np.arange(4, -1, -1))


def test_room_with_a_wall_matches_hand_computed_values() -> None:
    masks = parse_ascii_grid("""
        .....
        .###.
        ..G..
    """)
    mdp = grid_mdp(masks["occupied"], masks["goal"], connectivity=4, p_intended=1.0)
    res = value_iteration(mdp)
    v = np.full(masks["occupied"].shape, np.nan)
    v[mdp.cells[:, 0], mdp.cells[:, 1]] = res.values
    # row 2 is the northern line: around the wall from either side
    np.testing.assert_allclose(v[2], [-4, -5, -6, -5, -4])
    np.testing.assert_allclose(v[1, [0, 4]], [-3, -3])
    np.testing.assert_allclose(v[0], [-2, -1, 0, -1, -2])


def test_slip_makes_the_policy_avoid_an_edge_along_absorbing_cells() -> None:
    # The direct route along row 1 passes the penalty cells of row 0; with slips the
    # optimal policy first steps north to the safe row 2 (the "cliff" example).
    masks = parse_ascii_grid("""
        ......
        S....G
        .XXXX.
    """)
    kwargs = {"penalties": masks["penalty"], "connectivity": 4, "penalty_reward": -100.0}
    start = (1, 0)
    slip = grid_mdp(masks["occupied"], masks["goal"], p_intended=0.8, **kwargs)
    res = value_iteration(slip)
    assert res.policy[slip.state_index[start]] == 1  # north
    exact = grid_mdp(masks["occupied"], masks["goal"], p_intended=1.0, **kwargs)
    res = value_iteration(exact)
    assert res.policy[exact.state_index[start]] == 0  # east, straight along the edge


@pytest.mark.parametrize("connectivity", [4, 8])
def test_deterministic_values_and_paths_agree_with_breadth_first_search(
    connectivity: int,
) -> None:
    rng = np.random.default_rng(11)
    for trial in range(3):
        occ = rng.random((17, 23)) < 0.3
        goal = (int(rng.integers(17)), int(rng.integers(23)))
        occ[goal] = False
        mdp = grid_mdp(occ, [goal], connectivity=connectivity, p_intended=1.0,
                       metric_costs=False)
        res = value_iteration(mdp)
        dist = _bfs_distance(mdp, mdp.goal_states)
        reach = dist >= 0
        np.testing.assert_allclose(res.values[reach], -dist[reach], err_msg=f"trial {trial}")
        assert np.isneginf(res.values[~reach]).all()
        for s in rng.choice(np.flatnonzero(reach), size=20):
            path = greedy_path(mdp, res.policy, int(s), require_goal=True)
            assert len(path) - 1 == dist[s]


def test_eight_connected_metric_costs_agree_with_dijkstra() -> None:
    rng = np.random.default_rng(5)
    occ = rng.random((15, 15)) < 0.25
    occ[7, 7] = False
    mdp = grid_mdp(occ, [(7, 7)], connectivity=8, p_intended=1.0)
    res = value_iteration(mdp, tol=1e-12)
    own = np.broadcast_to(np.arange(mdp.n_states), mdp.succ.shape)
    moving = mdp.succ != own
    lengths = np.broadcast_to(np.hypot(*mdp.moves.T)[:, None], mdp.succ.shape)
    graph = sp.coo_array(
        (lengths[moving], (mdp.succ[moving], own[moving])), shape=(mdp.n_states,) * 2
    ).tocsr()  # reversed edges: distance *to* the goal
    dist = dijkstra(graph, indices=int(mdp.state_index[7, 7]))
    finite = np.isfinite(dist)
    np.testing.assert_allclose(res.values[finite], -dist[finite], atol=1e-9)


def test_several_goals_value_is_the_nearest_goal() -> None:
    mdp = grid_mdp(np.zeros((1, 7), bool), [(0, 0), (0, 6)], connectivity=4, p_intended=1.0)
    res = value_iteration(mdp)
    np.testing.assert_allclose(res.values, [0, -1, -2, -3, -2, -1, 0])


def test_unreachable_goal_is_reported_not_looped_on() -> None:
    masks = parse_ascii_grid("""
        .......
        ...###.
        ...#G#.
        ...###.
        S......
    """)
    mdp = grid_mdp(masks["occupied"], masks["goal"], connectivity=8, p_intended=0.8)
    start = int(mdp.state_index[0, 0])
    res = value_iteration(mdp, start=start, max_sweeps=1_000_000)
    assert res.sweeps == 0  # nothing can reach a terminal: no sweep at all
    assert not res.any_goal_reachable
    assert res.goal_reachable.tolist() == [False]
    assert np.isneginf(res.values[~mdp.terminal]).all()
    assert (res.policy == -1).all()
    with pytest.raises(UnreachableGoalError):
        greedy_path(mdp, res.policy, start, require_goal=True)


def test_region_without_goal_is_left_out_while_the_rest_converges() -> None:
    masks = parse_ascii_grid("""
        ..#..
        ..#.G
        ..#..
    """)
    mdp = grid_mdp(masks["occupied"], masks["goal"], connectivity=4, p_intended=0.9)
    res = value_iteration(mdp, start=int(mdp.state_index[0, 0]))
    left = mdp.cells[:, 1] < 2
    assert res.converged
    assert np.isneginf(res.values[left]).all() and (res.policy[left] == -1).all()
    assert np.isfinite(res.values[~left]).all()
    assert not res.goal_reachable[0]
    assert res.reachability.goals_reachable_from(mdp, int(mdp.state_index[0, 3]))[0]
    assert res.n_updated == int((~left).sum()) - 1


def test_goal_reachable_only_diagonally_past_a_penalty_cell() -> None:
    # s (0,0) and t (1,1) are joined by a diagonal move whose corner cells are a wall and a
    # penalty cell; t's side holds the goal. s must still see the goal as reachable.
    occ = np.zeros((2, 3), bool)
    occ[1, 0] = True
    mdp = grid_mdp(occ, [(1, 2)], penalties=[(0, 1)], connectivity=8, corner_cutting=True)
    reach = reachability(mdp)
    assert reach.reaches_goal[mdp.state_index[0, 0]]


def test_three_solvers_give_identical_sweeps() -> None:
    rng = np.random.default_rng(2)
    occ = rng.random((12, 14)) < 0.25
    goals = [(0, 0), (11, 13)]
    pens = [(5, 6), (6, 6)]
    for g in goals + pens:
        occ[g] = False
    for conn in (4, 8):
        mdp = grid_mdp(occ, goals, penalties=pens, connectivity=conn, p_intended=0.7,
                       goal_reward=[5.0, 20.0])
        a = value_iteration(mdp, tol=1e-10)
        b = value_iteration_sparse(mdp, tol=1e-10)
        c = value_iteration_naive(mdp, tol=1e-10)
        assert a.sweeps == b.sweeps == c.sweeps
        finite = np.isfinite(a.values)
        np.testing.assert_array_equal(finite, np.isfinite(c.values))
        np.testing.assert_allclose(a.values[finite], b.values[finite], atol=1e-9)
        np.testing.assert_allclose(a.values[finite], c.values[finite], atol=1e-9)
        np.testing.assert_array_equal(a.policy, c.policy)


def test_max_sweeps_stops_unconverged_with_residual() -> None:
    mdp = grid_mdp(np.zeros((1, 30), bool), [(0, 29)], connectivity=4)
    res = value_iteration(mdp, max_sweeps=5)
    assert res.sweeps == 5 and not res.converged and res.residual > 0


def test_float32_sweeps_reach_a_coarse_tolerance() -> None:
    mdp = grid_mdp(np.zeros((20, 20), bool), [(10, 10)], connectivity=8)
    a = value_iteration(mdp, tol=1e-3, dtype=np.float32)
    b = value_iteration(mdp, tol=1e-9)
    assert a.converged
    np.testing.assert_allclose(a.values, b.values, atol=1e-2)


def test_policy_extraction_and_evaluation_reproduce_the_optimum() -> None:
    rng = np.random.default_rng(8)
    occ = rng.random((10, 10)) < 0.2
    occ[9, 9] = False
    mdp = grid_mdp(occ, [(9, 9)], connectivity=8, p_intended=0.8)
    res = value_iteration(mdp, tol=1e-12)
    pol = extract_policy(mdp, res.values)
    np.testing.assert_array_equal(pol, res.policy)
    finite = np.isfinite(res.values)
    v = policy_evaluation(mdp, res.policy, horizon=5000)
    np.testing.assert_allclose(v[finite], res.values[finite], atol=1e-6)
    q = q_values(mdp, res.values)
    live = finite & ~mdp.terminal
    np.testing.assert_allclose(q[:, live].max(axis=0), res.values[live], atol=1e-9)


def test_bad_run_arguments_raise() -> None:
    mdp = grid_mdp(np.zeros((2, 2), bool), [(0, 0)])
    with pytest.raises(MdpConfigError):
        value_iteration(mdp, tol=-1.0)
    with pytest.raises(MdpConfigError):
        value_iteration(mdp, start=99)
    with pytest.raises(MdpConfigError):
        value_iteration(mdp, init=np.zeros(3))


def test_init_near_the_solution_converges_to_the_same_values() -> None:
    mdp = grid_mdp(np.zeros((8, 8), bool), [(0, 0)], connectivity=8, p_intended=0.8)
    a = value_iteration(mdp, tol=1e-12)
    b = value_iteration(mdp, tol=1e-12, init=a.values + 3.0)
    np.testing.assert_allclose(a.values, b.values, atol=1e-8)
    assert math.isfinite(b.residual)


def test_general_weight_matrix_uses_the_dense_path_and_matches_the_naive_loop() -> None:
    import dataclasses

    rng = np.random.default_rng(4)
    occ = rng.random((9, 9)) < 0.2
    occ[4, 4] = False
    base = grid_mdp(occ, [(4, 4)], connectivity=8, p_intended=0.8)
    w = rng.random((8, 8))
    w /= w.sum(axis=1, keepdims=True)  # every direction possible: not the slip structure
    mdp = dataclasses.replace(base, weights=w)
    a = value_iteration(mdp, tol=1e-10)
    c = value_iteration_naive(mdp, tol=1e-10)
    assert a.sweeps == c.sweeps and a.converged
    finite = np.isfinite(a.values)
    np.testing.assert_allclose(a.values[finite], c.values[finite], atol=1e-9)
