"""Unit tests of the grid MDP construction (msl_planner.mdp)."""

from __future__ import annotations

import numpy as np
import pytest

from msl_planner.errors import MdpConfigError
from msl_planner.mdp import MOVES4, MOVES8, grid_mdp, parse_ascii_grid, slip_weights


def _random_grid(rng: np.random.Generator, shape: tuple[int, int], density: float) -> np.ndarray:
    occ = rng.random(shape) < density
    occ[0, 0] = False
    return occ


@pytest.mark.parametrize("connectivity", [4, 8])
@pytest.mark.parametrize("p", [1.0, 0.8, 0.5, 0.0])
def test_transition_probabilities_sum_to_one(connectivity: int, p: float) -> None:
    rng = np.random.default_rng(3)
    occ = _random_grid(rng, (9, 11), 0.3)
    mdp = grid_mdp(occ, [(0, 0)], connectivity=connectivity, p_intended=p)
    t = mdp.transition_matrix()
    assert t.shape == (mdp.n_actions * mdp.n_states, mdp.n_states)
    np.testing.assert_allclose(t.sum(axis=1), 1.0, atol=1e-12)
    assert (t.data >= 0).all()
    np.testing.assert_allclose(mdp.weights.sum(axis=1), 1.0)


def test_intended_move_and_slips_to_neighbouring_directions_in_open_space() -> None:
    mdp = grid_mdp(np.zeros((3, 3), bool), [(0, 0)], connectivity=4, p_intended=0.8)
    centre = int(mdp.state_index[1, 1])
    east, north, south = (int(mdp.state_index[r, c]) for r, c in ((1, 2), (2, 1), (0, 1)))
    probs = mdp.transition_probs(centre, 0)  # action E
    assert probs == pytest.approx({east: 0.8, north: 0.1, south: 0.1})


def test_eight_connected_slips_are_45_degrees() -> None:
    mdp = grid_mdp(np.zeros((3, 3), bool), [(0, 0)], connectivity=8, p_intended=0.6)
    centre = int(mdp.state_index[1, 1])
    n, ne, nw = (int(mdp.state_index[r, c]) for r, c in ((2, 1), (2, 2), (2, 0)))
    assert mdp.transition_probs(centre, 2) == pytest.approx({n: 0.6, ne: 0.2, nw: 0.2})


def test_move_into_wall_or_off_map_stays() -> None:
    occ = np.zeros((2, 3), bool)
    occ[0, 1] = True
    mdp = grid_mdp(occ, [(1, 2)], connectivity=4, p_intended=1.0)
    s = int(mdp.state_index[0, 0])
    assert mdp.transition_probs(s, 0) == {s: 1.0}  # east is a wall
    assert mdp.transition_probs(s, 3) == {s: 1.0}  # south is off the map
    assert mdp.transition_probs(s, 2) == {s: 1.0}  # west is off the map
    assert mdp.transition_probs(s, 1) == {int(mdp.state_index[1, 0]): 1.0}


def test_blocked_slip_outcomes_add_up_on_the_own_state() -> None:
    corridor = np.zeros((1, 4), bool)
    mdp = grid_mdp(corridor, [(0, 3)], connectivity=4, p_intended=0.8)
    s = int(mdp.state_index[0, 1])
    assert mdp.transition_probs(s, 0) == pytest.approx({s + 1: 0.8, s: 0.2})


def test_diagonal_move_does_not_cut_obstacle_corners_unless_allowed() -> None:
    occ = np.zeros((2, 2), bool)
    occ[0, 1] = True  # south-east cell blocked
    strict = grid_mdp(occ, [(1, 1)], connectivity=8, p_intended=1.0)
    s = int(strict.state_index[0, 0])
    ne = 1
    assert strict.transition_probs(s, ne) == {s: 1.0}
    loose = grid_mdp(occ, [(1, 1)], connectivity=8, p_intended=1.0, corner_cutting=True)
    assert loose.transition_probs(int(loose.state_index[0, 0]), ne) == {
        int(loose.state_index[1, 1]): 1.0
    }


def test_terminal_states_are_absorbing() -> None:
    mdp = grid_mdp(np.zeros((3, 3), bool), [(1, 1)], penalties=[(0, 0)], connectivity=8)
    for cell in ((1, 1), (0, 0)):
        s = int(mdp.state_index[cell])
        assert mdp.terminal[s]
        for a in range(mdp.n_actions):
            assert mdp.transition_probs(s, a) == pytest.approx({s: 1.0})
    assert mdp.terminal_reward[int(mdp.state_index[0, 0])] == -100.0


def test_metric_costs_make_diagonals_sqrt2_more_expensive() -> None:
    mdp = grid_mdp(np.zeros((2, 2), bool), [(1, 1)], connectivity=8, living_cost=2.0)
    np.testing.assert_allclose(mdp.action_reward[::2], -2.0)
    np.testing.assert_allclose(mdp.action_reward[1::2], -2.0 * np.sqrt(2.0))
    flat = grid_mdp(np.zeros((2, 2), bool), [(1, 1)], connectivity=8, metric_costs=False)
    np.testing.assert_allclose(flat.action_reward, -1.0)


def test_moves_are_counter_clockwise_from_east() -> None:
    np.testing.assert_allclose(np.arctan2(MOVES4[:, 1], MOVES4[:, 0]), [0, np.pi / 2, np.pi,
                                                                        -np.pi / 2])
    angles = np.mod(np.arctan2(MOVES8[:, 1], MOVES8[:, 0]), 2 * np.pi)
    np.testing.assert_allclose(angles, np.arange(8) * np.pi / 4)
    w = slip_weights(8, 0.8)
    assert w[0, 1] == pytest.approx(0.1) and w[0, 7] == pytest.approx(0.1)


def test_goal_in_obstacle_is_rejected_naming_the_field() -> None:
    occ = np.zeros((3, 3), bool)
    occ[1, 1] = True
    with pytest.raises(MdpConfigError) as err:
        grid_mdp(occ, [(0, 0), (1, 1)])
    assert err.value.field == "goals[1]"


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"connectivity": 6}, "connectivity"),
        ({"p_intended": 1.5}, "p_intended"),
        ({"gamma": 0.0}, "gamma"),
        ({"gamma": 1.1}, "gamma"),
        ({"living_cost": -1.0}, "living_cost"),
        ({"penalties": [(0, 0)]}, "penalties"),
        ({"penalties": [(5, 0)]}, "penalties[0]"),
    ],
)
def test_bad_arguments_raise_config_errors(kwargs: dict, field: str) -> None:
    with pytest.raises(MdpConfigError) as err:
        grid_mdp(np.zeros((3, 3), bool), [(0, 0)], **kwargs)
    assert err.value.field == field


def test_goal_mask_and_cell_list_give_the_same_mdp() -> None:
    mask = np.zeros((3, 4), bool)
    mask[2, 3] = mask[0, 1] = True
    a = grid_mdp(np.zeros((3, 4), bool), mask)
    b = grid_mdp(np.zeros((3, 4), bool), [(0, 1), (2, 3)])
    np.testing.assert_array_equal(a.goal, b.goal)
    assert a.goal_states.tolist() == [1, 11]


def test_state_of_returns_minus_one_off_map_and_in_obstacles() -> None:
    occ = np.zeros((2, 2), bool)
    occ[1, 0] = True
    mdp = grid_mdp(occ, [(0, 0)])
    got = mdp.state_of(np.array([0, 1, 1, -1, 0]), np.array([1, 0, 1, 0, 2]))
    assert got.tolist() == [1, -1, 2, -1, -1]


def test_ascii_map_first_line_is_north() -> None:
    masks = parse_ascii_grid("""
        G..
        #.X
        S.D
    """)
    assert masks["goal"][2, 0] and masks["start"][0, 0]
    assert masks["occupied"][1, 0] and masks["penalty"][1, 2] and masks["door"][0, 2]
    with pytest.raises(MdpConfigError):
        parse_ascii_grid("..\n...")
