"""Unit tests of the referee: coverage, report attribution, termination, report.json."""

import json

import numpy as np
import pytest

from msl_sim.referee import Referee, Termination
from msl_sim.scenario import parse_scenario
from msl_sim.world import World

SCN = {
    "name": "ref",
    "world": {"resolution": 1.0, "map": "######\n#....#\n#....#\n######\n"},
    "sources": [
        {"x": 1.5, "y": 1.5, "intensity": 1.0, "profile": "gaussian", "spread": 1.0},
        {"x": 4.5, "y": 2.5, "intensity": 0.5, "profile": "gaussian", "spread": 1.0},
    ],
    "robots": {"search_agents": 1, "mdp_agent": False, "start": [2.5, 1.5, 0.0]},
    "mission": {"max_time": 10.0, "confirm_radius": 1.0, "coverage_goal": 0.75},
}


@pytest.fixture
def referee() -> Referee:
    world = World(parse_scenario(SCN))
    return Referee(world, ["agent_0"], confirm_radius=1.0, coverage_goal=0.75, max_time=10.0)


def test_coverage_counts_each_reachable_cell_once(referee):
    referee.observe_tick(1, 0.1, np.array([[1.5, 1.5, 0.0]]))
    referee.observe_tick(2, 0.2, np.array([[1.6, 1.4, 0.0]]))  # same cell
    assert referee.coverage() == pytest.approx(1 / 8)
    referee.observe_tick(3, 0.3, np.array([[2.5, 1.5, 0.0]]))
    assert referee.coverage() == pytest.approx(2 / 8)


def test_kept_coverage_count_equals_the_visited_grid_sum_with_shared_and_blocked_cells():
    """The referee keeps a running count of visited reachable cells; it must equal the
    grid sum for several robots entering one new cell together, walls and off-map poses."""
    world = World(parse_scenario({**SCN, "robots": {"search_agents": 3, "mdp_agent": False,
                                                    "starts": [[1.5, 1.5, 0.0], [2.5, 1.5, 0.0],
                                                               [3.5, 1.5, 0.0]]}}))
    ref = Referee(world, ["a", "b", "c"], confirm_radius=1.0, coverage_goal=1.0, max_time=10.0)
    rng = np.random.default_rng(3)
    for k in range(60):
        poses = np.zeros((3, 3))
        poses[:, :2] = rng.uniform(-1.0, 7.0, size=(3, 2))  # walls and off the map too
        if k % 4 == 0:
            poses[1:, :2] = poses[0, :2]  # three robots in one cell
        ref.observe_tick(k + 1, 0.1 * (k + 1), poses)
        expected = (ref.visited & world.reachable_mask).sum() / world.reachable_mask.sum()
        assert ref.coverage() == expected


def test_coverage_goal_ends_the_mission(referee):
    for k, x in enumerate([1.5, 2.5, 3.5, 4.5]):
        referee.observe_tick(k, 0.1 * k, np.array([[x, 1.5, 0.0]]))
        referee.observe_tick(k, 0.1 * k, np.array([[x, 2.5, 0.0]]))
    assert referee.check_termination() is Termination.COVERAGE


def test_reports_are_attributed_within_the_confirm_radius(referee):
    assert referee.on_report("agent_0", 1.9, 1.5, 3.0) == 0
    assert referee.on_report("agent_0", 3.0, 1.0, 4.0) == -1  # 1.5 m from both
    assert referee.false_reports == 1
    assert referee.sources[0].reported_at_s == 3.0
    assert referee.sources[0].error_m() == pytest.approx(0.4)


def test_unmatched_confirmation_counts_as_false_report(referee):
    referee.on_confirmation("mdp_agent", 3.0, 1.0, 5.0, matched=-1)
    assert referee.false_reports == 1 and referee.false_confirmations == 1
    assert referee.sources_confirmed() == 0


def test_all_sources_confirmed_is_success(referee, tmp_path):
    referee.on_confirmation("mdp_agent", 1.5, 1.6, 5.0, matched=0)
    referee.on_confirmation("mdp_agent", 4.4, 2.5, 6.0, matched=1)
    referee.observe_tick(60, 6.0, np.array([[1.5, 1.5, 0.0]]))
    assert referee.check_termination() is Termination.ALL_SOURCES
    rep = referee.report("ref", 0, wall_time_s=2.0)
    assert rep["success"] is True and rep["termination"] == "all_sources"
    assert rep["ticks_per_s"] == pytest.approx(30.0)
    assert rep["sources"][1]["error_m"] == pytest.approx(0.1)
    path = referee.write(tmp_path, rep, plots=True)
    loaded = json.loads(path.read_text())
    for key in ("scenario", "seed", "success", "termination", "sim_time_s", "wall_time_s",
                "ticks", "ticks_per_s", "coverage", "sources", "false_reports", "localization"):
        assert key in loaded
    assert (tmp_path / "mission.png").stat().st_size > 1000


def test_timeout_when_sim_time_reaches_max_time(referee):
    referee.observe_tick(100, 10.0, np.array([[1.5, 1.5, 0.0]]))
    assert referee.check_termination() is Termination.TIMEOUT


def test_pose_error_statistics(referee):
    referee.on_pose_estimate("agent_0", (0.0, 0.0), (3.0, 4.0))
    referee.on_pose_estimate("agent_0", (0.0, 0.0), (0.0, 0.0))
    loc = referee.report("ref", 0, 1.0)["localization"]["agent_0"]
    assert loc["rmse_m"] == pytest.approx(np.sqrt(25 / 2))
    assert loc["max_error_m"] == pytest.approx(5.0)
