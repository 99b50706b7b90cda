"""The stall reflex of the evolved search agents (msl_agents.search.escape), no ROS graph."""

from __future__ import annotations

import math

import numpy as np
import pytest

from msl_agents.search.base import RaySpec, RobotLimits, SearchEnv
from msl_agents.search.escape import EscapeConfig, StallEscape
from msl_runtime.grid import GridMap

LIMITS = RobotLimits(0.5, 1.5, 1.0, 0.2, 0.2)
N_WIN = 10  # 2 s window at dt 0.2


def corridor() -> GridMap:
    g = np.zeros((6, 20), dtype=bool)
    g[0, :] = g[-1, :] = g[:, 0] = g[:, -1] = True
    return GridMap(g, 1.0)


def reflex(n_robots: int = 1, n_worlds: int = 1, team=None, seed: int = 0) -> StallEscape:
    team = tuple(range(n_robots)) if team is None else tuple(team)
    env = SearchEnv(corridor(), LIMITS, RaySpec(np.zeros(1), 1.5, 0.01), n_worlds, n_robots,
                    team, 3)
    esc = StallEscape()
    esc.reset(env, np.random.default_rng(seed))
    return esc


def forward(shape: tuple[int, int], v: float = 1.5) -> np.ndarray:
    cmd = np.zeros((*shape, 2))
    cmd[..., 0] = v
    return cmd


def test_a_robot_pushing_against_a_wall_gets_a_clear_escape_run_after_the_window() -> None:
    esc = reflex()
    pose = np.array([[[10.0, 4.99, math.pi / 2]]])  # pressed against the northern wall
    cmd = forward((1, 1))
    outs = [esc.filter(pose, np.ones((1, 1), bool), cmd) for _ in range(N_WIN + 1)]
    assert all(np.array_equal(o, cmd) for o in outs[:N_WIN])  # not before the window is full
    assert esc.escapes[0, 0] == 1
    assert not np.array_equal(outs[N_WIN], cmd)
    h = esc.heading[0, 0]
    assert esc.avoid.clear(pose[0, :, :2], np.array([h]))[0]  # a heading the map allows
    # the run lasts escape_s, then the strategy is in control again
    rest = [esc.filter(pose, np.ones((1, 1), bool), cmd) for _ in range(15)]
    assert not any(np.array_equal(o, cmd) for o in rest[:14])
    assert np.array_equal(rest[14], cmd)


def test_a_robot_that_follows_its_commands_is_never_overridden() -> None:
    esc = reflex()
    cmd = forward((1, 1), 1.0)
    for k in range(60):
        pose = np.array([[[2.0 + 0.2 * k * 0.9, 3.0, 0.0]]])  # 90 % of the commanded step
        assert np.array_equal(esc.filter(pose, np.ones((1, 1), bool), cmd), cmd)
    assert esc.escapes.sum() == 0


@pytest.mark.parametrize("v", [0.0, 0.2])
def test_turning_on_the_spot_or_creeping_is_not_a_stall(v: float) -> None:
    esc = reflex()
    cmd = forward((1, 1), v)
    cmd[..., 1] = 1.0
    pose = np.array([[[10.0, 3.0, 0.0]]])
    for _ in range(40):
        assert np.array_equal(esc.filter(pose, np.ones((1, 1), bool), cmd), cmd)
    assert esc.escapes.sum() == 0


def test_inactive_robots_are_left_alone() -> None:
    esc = reflex(n_robots=2)
    pose = np.array([[[10.0, 4.99, 1.5], [5.0, 4.99, 1.5]]])
    active = np.array([[True, False]])
    cmd = forward((1, 2))
    for _ in range(N_WIN + 3):
        out = esc.filter(pose, active, cmd)
    assert esc.escapes[0].tolist() == [1, 0]
    assert np.array_equal(out[0, 1], cmd[0, 1])


def test_a_robot_escapes_the_same_way_alone_or_served_with_its_team() -> None:
    team = reflex(n_robots=3, seed=7)
    alone = reflex(n_robots=1, team=(2,), seed=7)  # agent_2 in its own process
    pose = np.array([[[4.0, 3.0, 0.0], [10.0, 4.99, 1.5], [15.0, 4.99, 1.5]]])
    moving = np.zeros((1, 3, 3))
    cmd = forward((1, 3))
    for k in range(40):
        p = pose.copy()
        if k < 25:  # agent_1 moves for a while (no escape), agent_2 is stuck throughout
            p[0, 1, 0] += 0.3 * k
        moving = p
        a = team.filter(moving, np.ones((1, 3), bool), cmd)
        b = alone.filter(moving[:, 2:], np.ones((1, 1), bool), cmd[:, 2:])
        np.testing.assert_array_equal(a[:, 2:], b)
    assert team.escapes[0, 2] == alone.escapes[0, 0] >= 2


def test_bad_settings_are_refused() -> None:
    with pytest.raises(ValueError):
        StallEscape(EscapeConfig(min_progress=1.5))


def test_the_evolved_team_no_longer_stands_still_in_a_generated_maze() -> None:
    """Generated maze 9101 (never used for training or tuning): without the reflex both
    evolved searchers push against a wall / the parked MDP agent from the 6th second on."""
    from msl_agents.benchmark.runner import MissionBatch
    from msl_sim.scenario.generate import generate_scenario

    scn = generate_scenario("maze", 9101)
    batch = MissionBatch(scn, [("enn", 1, {"homing": False}),
                               ("enn", 1, {"escape": None, "homing": False})], 9101,
                         max_ticks=300)
    with_reflex, bare = batch.run()
    assert bare["path_length_m"] < 10.0  # 2 robots, 60 s: stuck
    assert with_reflex["path_length_m"] > 5 * bare["path_length_m"]
    assert with_reflex["coverage"] > 2 * bare["coverage"]
    assert batch.groups[0].strategy.escape.escapes.sum() >= 2
