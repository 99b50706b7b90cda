"""Unit tests of multi-agent Q-learning (msl_planner.qlearning) and the §6.3 world."""

from __future__ import annotations

import numpy as np
import pytest

from msl_planner.errors import MdpConfigError
from msl_planner.mdp import grid_mdp, parse_ascii_grid
from msl_planner.qlearning import (
    EpisodeTables,
    QLearningConfig,
    greedy_policy,
    greedy_return,
    policy_agreement,
    q_episode,
    run_qlearning,
)
from msl_planner.qworld import door_world
from msl_planner.value_iteration import greedy_path, policy_evaluation, value_iteration


def _corridor():
    return grid_mdp(np.zeros((1, 2), bool), [(0, 1)], connectivity=4, p_intended=1.0,
                    goal_reward=10.0, metric_costs=False)


def test_update_is_equation_3_37_with_terminal_target() -> None:
    mdp = _corridor()
    tables = EpisodeTables(mdp)
    q = tables.new_table(0.0)
    q[0] = [0.5, -5.0, -5.0, -5.0]  # east is the greedy move
    cfg = QLearningConfig(alpha=0.3, epsilon=0.0)
    stats = q_episode(tables, q, np.array([0]), cfg, np.random.default_rng(0))
    reward = -1.0 + 10.0  # living cost, then the goal's reward; no future at a terminal
    assert q[0, 0] == pytest.approx(0.5 + 0.3 * (reward - 0.5))
    assert stats.steps == 1 and stats.reached_goal.tolist() == [True]
    assert stats.returns.tolist() == [pytest.approx(9.0)]
    assert (q[1] == 0).all() and (q[2] == 0).all()  # goal row and sink stay zero


def test_update_bootstraps_on_the_max_of_the_next_state() -> None:
    mdp = grid_mdp(np.zeros((1, 3), bool), [(0, 2)], connectivity=4, p_intended=1.0,
                   goal_reward=0.0, metric_costs=False)
    tables = EpisodeTables(mdp)
    q = tables.new_table(0.0)
    q[0] = [1.0, -9.0, -9.0, -9.0]
    q[1] = [4.0, 2.0, -9.0, -9.0]
    cfg = QLearningConfig(alpha=0.5, epsilon=0.0, gamma=0.9, max_steps=1)
    q_episode(tables, q, np.array([0]), cfg, np.random.default_rng(0))
    assert q[0, 0] == pytest.approx(1.0 + 0.5 * (-1.0 + 0.9 * 4.0 - 1.0))


@pytest.mark.parametrize("alpha", [0.1, 0.5, 1.0])
def test_simultaneous_updates_of_one_pair_act_like_sequential_ones(alpha: float) -> None:
    mdp = _corridor()
    tables = EpisodeTables(mdp)
    q = tables.new_table(0.0)
    q[0] = [0.5, -5.0, -5.0, -5.0]
    cfg = QLearningConfig(alpha=alpha, epsilon=0.0)
    q_episode(tables, q, np.array([0, 0, 0, 0, 0]), cfg, np.random.default_rng(0))
    sequential = 0.5
    for _ in range(5):
        sequential += alpha * (9.0 - sequential)
    assert q[0, 0] == pytest.approx(sequential)
    assert q[0, 0] <= 9.0  # never overshoots the target


def test_q_learning_converges_to_the_optimal_policy_on_a_small_grid() -> None:
    masks = parse_ascii_grid("""
        ......
        .##.X.
        S...#G
    """)
    mdp = grid_mdp(masks["occupied"], masks["goal"], penalties=masks["penalty"],
                   connectivity=4, p_intended=1.0, goal_reward=20.0, metric_costs=False)
    start = int(mdp.state_index[0, 0])
    opt = value_iteration(mdp, start=start)
    cfg = QLearningConfig(alpha=0.5, epsilon=0.2, max_episodes=2000, conv_tol=0.5,
                          start="fixed", patience=5)
    run = run_qlearning([mdp], [start], [opt], 2, cfg, np.random.default_rng(7))
    assert run.converged
    j, exact = greedy_return(mdp, greedy_policy(run.q[0]), start, 100)
    assert exact and j == pytest.approx(opt.values[start])
    learned = greedy_path(mdp, greedy_policy(run.q[0]), start)
    assert len(learned) == len(greedy_path(mdp, opt.policy, start))
    assert mdp.goal[learned[-1]]


def test_q_learning_is_reproducible_from_the_seed() -> None:
    dw = door_world(p_intended=1.0)
    opt = [value_iteration(m, start=s) for m, s in zip(dw.mdps, dw.starts, strict=True)]
    cfg = QLearningConfig(max_episodes=8, max_steps=100)
    a = run_qlearning(dw.mdps, dw.starts, opt, 3, cfg, np.random.default_rng(5))
    b = run_qlearning(dw.mdps, dw.starts, opt, 3, cfg, np.random.default_rng(5))
    np.testing.assert_array_equal(a.q[0], b.q[0])
    assert a.total_steps == b.total_steps


def test_greedy_return_matches_policy_evaluation_with_slips() -> None:
    dw = door_world(p_intended=0.8)
    for mdp, start in zip(dw.mdps, dw.starts, strict=True):
        opt = value_iteration(mdp, start=start, tol=1e-10)
        j, exact = greedy_return(mdp, opt.policy, start, 2000)
        assert exact
        assert j == pytest.approx(policy_evaluation(mdp, opt.policy, horizon=2000)[start])
        assert j == pytest.approx(opt.values[start], abs=1e-6)


def test_greedy_return_stops_early_below_the_threshold() -> None:
    dw = door_world(p_intended=1.0)
    mdp, start = dw.mdps[0], dw.starts[0]
    west = np.full(mdp.n_states, 2)  # walks into the western edge forever
    j, exact = greedy_return(mdp, west, start, 400, stop_below=0.0)
    assert not exact and j < 0.0


def test_door_world_is_30_by_20_with_the_door_shortcut() -> None:
    dw = door_world(p_intended=1.0)
    assert dw.masks["occupied"].shape == (20, 30)
    assert dw.masks["door"].sum() == 1 and dw.masks["penalty"].sum() >= 5
    opt = [value_iteration(m, start=s) for m, s in zip(dw.mdps, dw.starts, strict=True)]
    lengths = [len(greedy_path(m, o.policy, s)) - 1
               for m, o, s in zip(dw.mdps, opt, dw.starts, strict=True)]
    assert lengths[0] < lengths[1]  # the open door is a shortcut
    assert policy_agreement(dw.mdps[0], np.zeros((dw.mdps[0].n_states, 4)), opt[0]) < 1.0


def test_bad_learning_settings_are_rejected() -> None:
    with pytest.raises(MdpConfigError) as err:
        QLearningConfig(alpha=0.0).validate()
    assert err.value.field == "alpha"
    with pytest.raises(MdpConfigError):
        QLearningConfig(start="anywhere").validate()
