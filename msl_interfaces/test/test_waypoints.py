"""Unit tests of the scripted driver's core (lawnmower, routing, following)."""

import math

import numpy as np

from msl_runtime.waypoints import FollowerConfig, GridRouter, WaypointFollower, lawnmower_waypoints


def _room_with_wall() -> np.ndarray:
    grid = np.zeros((6, 8), dtype=bool)
    grid[0, :] = grid[-1, :] = True
    grid[:, 0] = grid[:, -1] = True
    grid[1:4, 4] = True  # wall from the south, gap in row 4
    return grid


def test_lawnmower_waypoints_lie_in_free_cells_and_alternate_direction():
    grid = _room_with_wall()
    wps = lawnmower_waypoints(grid, 1.0, 1.0)
    cells = np.floor(wps).astype(int)
    assert not grid[cells[:, 1], cells[:, 0]].any()
    lane1 = wps[wps[:, 1] == 1.5]
    lane2 = wps[wps[:, 1] == 2.5]
    assert lane1[0, 0] < lane1[-1, 0]  # west to east
    assert lane2[0, 0] > lane2[-1, 0]  # east to west


def test_lawnmower_lanes_are_split_among_the_team():
    grid = np.zeros((10, 10), dtype=bool)
    a = lawnmower_waypoints(grid, 1.0, 1.0, 0, 2)
    b = lawnmower_waypoints(grid, 1.0, 1.0, 1, 2)
    assert set(a[:, 1]).isdisjoint(set(b[:, 1]))
    assert len(set(a[:, 1]) | set(b[:, 1])) == 10


def test_router_goes_around_the_wall_through_the_gap():
    grid = _room_with_wall()
    route = GridRouter(grid, 1.0).route(np.array([2.5, 1.5]), np.array([6.5, 1.5]))
    assert route is not None
    cells = np.floor(route).astype(int)
    assert not grid[cells[:, 1], cells[:, 0]].any()
    assert route[:, 1].max() >= 4.0  # had to pass through the gap in row 4
    np.testing.assert_allclose(route[-1], [6.5, 1.5])


def test_router_reports_unreachable_goal_as_none():
    grid = _room_with_wall()
    grid[4, 4] = True  # close the gap
    assert GridRouter(grid, 1.0).route(np.array([2.5, 1.5]), np.array([6.5, 1.5])) is None


def test_follower_turns_towards_target_then_drives_within_limits():
    cfg = FollowerConfig(speed=0.5, max_yaw_rate=1.0)
    f = WaypointFollower(np.array([[5.0, 0.0]]), None, cfg)
    v, w = f.command(0.0, 0.0, math.pi / 2)  # facing north, target east
    assert v == 0.0 and w < 0 and abs(w) <= 1.0
    v, w = f.command(0.0, 0.0, 0.0)
    assert v == 0.5 and abs(w) < 1e-9


def test_follower_reaches_waypoints_in_a_kinematic_rollout():
    f = WaypointFollower(np.array([[3.0, 0.0], [3.0, 3.0]]), None,
                         FollowerConfig(speed=0.5, max_yaw_rate=1.0, tolerance=0.2))
    x = y = yaw = 0.0
    for _ in range(400):
        v, w = f.command(x, y, yaw)
        yaw += w * 0.1
        x += v * math.cos(yaw) * 0.1
        y += v * math.sin(yaw) * 0.1
        if f.done:
            break
    assert f.done
    assert math.hypot(x - 3.0, y - 3.0) < 0.3


def test_follower_backs_up_and_retries_when_blocked_then_skips_the_waypoint():
    cfg = FollowerConfig(stuck_ticks=5, recovery_ticks=3, max_retries=1)
    f = WaypointFollower(np.array([[5.0, 0.0], [0.0, 5.0]]), None, cfg)
    cmds = [f.command(0.0, 0.0, 0.0) for _ in range(40)]  # never moves: blocked
    assert any(v < 0 for v, _ in cmds)  # a back-up manoeuvre happened
    assert f.index >= 1  # the blocked waypoint was eventually skipped
