"""GridPlanner re-uses a solved MDP for the same question on the same map (pure)."""

from __future__ import annotations

import numpy as np

from msl_planner.planning import GridPlanner
from msl_planner.targets import Target
from msl_runtime.grid import GridMap


def _grid() -> GridMap:
    occ = np.zeros((12, 16), dtype=bool)
    occ[3:9, 7] = True  # a wall to plan around
    return GridMap(occ, 0.5)


def test_the_same_goal_on_the_same_map_is_solved_once_with_identical_values() -> None:
    g, planner = _grid(), GridPlanner()
    first = planner.plan(g, Target(6.0, 3.0, "a"), 1)
    again = planner.plan(g, Target(6.1, 3.1, "b"), 1)  # same goal cell, another report
    assert planner.solves == 1
    assert not first.cached and again.cached
    assert again.target.report_robot == "b" and again.goal_xy == (6.1, 3.1)
    np.testing.assert_array_equal(again.result.values, first.result.values)
    fresh = GridPlanner().plan(g, Target(6.1, 3.1, "b"), 1)
    np.testing.assert_array_equal(again.result.policy, fresh.result.policy)


def test_a_new_map_version_blocked_cells_or_another_map_solve_again() -> None:
    g, planner = _grid(), GridPlanner()
    planner.plan(g, Target(6.0, 3.0), 1)
    planner.plan(g, Target(6.0, 3.0), 2)
    blocked = planner.plan(g, Target(6.0, 3.0), 2, blocked=[(2, 9)])
    other = planner.plan(_grid(), Target(6.0, 3.0), 2)  # equal content, another object
    assert planner.solves == 4
    assert not blocked.cached and not other.cached
    assert blocked.mdp.state_index[2, 9] == -1


def test_the_cache_keeps_only_the_most_recently_used_solutions() -> None:
    g, planner = _grid(), GridPlanner()
    goals = [Target(0.25 + 0.5 * k, 0.25) for k in range(GridPlanner.CACHE_SIZE + 1)]
    for t in goals:
        planner.plan(g, t, 1)
    assert planner.solves == len(goals)
    assert planner.plan(g, goals[-1], 1).cached  # kept
    assert not planner.plan(g, goals[0], 1).cached  # the oldest was evicted
    assert len(planner._solved) == GridPlanner.CACHE_SIZE
