"""Unit tests of the scripted driver's core (lawnmower, routing, following)."""

import math

import numpy as np
import pytest

from msl_sim.driver_core import FollowerConfig, GridRouter, WaypointFollower, lawnmower_waypoints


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


def test_peak_detector_reports_the_peak_once_and_ignores_weak_bumps():
    from msl_sim.driver_core import PeakDetector

    det = PeakDetector(threshold=0.4, drop=0.1, min_separation=2.0)
    xs = np.linspace(0, 10, 101)
    strong = np.exp(-((xs - 4.0) ** 2) / 2.0)  # peak 1.0 at x = 4
    weak = 0.3 * np.exp(-((xs - 8.0) ** 2) / 2.0)  # below the threshold
    out = [det.update(float(x), 1.0, float(c)) for x, c in zip(xs, strong + weak, strict=True)]
    reports = [r for r in out if r is not None]
    assert len(reports) == 1
    assert reports[0][0] == pytest.approx(4.0, abs=0.05) and reports[0][2] > 0.99
    # passing the same peak again (the next lane) is not reported twice
    again = [det.update(float(x), 1.5, float(c)) for x, c in zip(xs, strong, strict=True)]
    assert all(r is None for r in again)
    assert det.update(1.0, 1.0, float("nan")) is None


def test_peak_detector_ignores_a_lane_passing_the_plume_at_a_distance():
    from msl_sim.driver_core import PeakDetector

    det = PeakDetector(threshold=0.4)
    xs = np.linspace(0, 10, 101)
    d2 = (xs - 4.0) ** 2 + 2.25**2  # lane 2.25 m from a broad source
    center = np.exp(-d2 / 12.5)
    rays = np.exp(-((xs - 4.0) ** 2 + 0.75**2) / 12.5)  # the ray towards the source reads more
    out = [det.update(float(x), 0.0, float(c), float(r))
           for x, c, r in zip(xs, center, rays, strict=True)]
    assert all(o is None for o in out)
