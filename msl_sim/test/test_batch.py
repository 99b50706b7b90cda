"""BatchSim: kinematics, aborted moves, tides, odometry, sensors, confirmation, batching."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from msl_runtime.geometry import wrap_angle
from msl_sim.batch import BatchSim
from msl_sim.scenario import load_scenario, parse_scenario
from msl_sim.world import World

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"
OPEN = "\n".join(["." * 10] * 10) + "\n"
DT = 0.1


def make_world(
    map_text: str = OPEN,
    starts=((5.5, 5.5, 0.0),),
    sources=({"x": 8.5, "y": 8.5},),
    tide: str = "none",
    direction_deg: float = 0.0,
    odom_noise=(0.0, 0.0),
    sensor_noise: float = 0.0,
    beacons: dict | None = None,
    mission: dict | None = None,
) -> World:
    """A noise-free world by default; robots: one search agent per start, no mdp agent."""
    data = {
        "name": "b",
        "world": {"map": map_text},
        "sources": [dict(s) for s in sources],
        "beacons": {"noise_std": 0.0, **(beacons or {})},
        "current": {"tide": tide, "direction_deg": direction_deg},
        "robots": {
            "search_agents": len(starts),
            "mdp_agent": False,
            "starts": [list(s) for s in starts],
            "odom_noise": list(odom_noise),
        },
        "sensors": {"noise_std": sensor_noise},
        "mission": {"dt": DT, **(mission or {})},
    }
    return World(parse_scenario(data))


def sim_of(world: World, n_worlds: int = 1, seed: int = 0) -> BatchSim:
    return BatchSim(world, n_worlds=n_worlds, rng=np.random.default_rng(seed))


def cmd(v: float, w: float, n_robots: int = 1) -> np.ndarray:
    return np.tile([v, w], (n_robots, 1)).astype(float)


# ------------------------------------------------------------------ kinematics


def test_forward_speed_is_clamped_to_thrust2_and_reverse_to_thrust1():
    sim = sim_of(make_world())
    sim.step(cmd(100.0, 0.0))
    assert sim.pose[0, 0, 0] == pytest.approx(5.5 + 1.5 * DT)  # thrust 2 = 3 x 0.5 m/s
    sim.step(cmd(-100.0, 0.0))
    assert sim.pose[0, 0, 0] == pytest.approx(5.5 + 1.5 * DT - 0.5 * DT)


def test_yaw_rate_is_clamped_to_turn_step_per_tick_and_wrapped():
    w = make_world(starts=((5.5, 5.5, math.pi - 0.05),))
    sim = sim_of(w)
    res = sim.step(cmd(0.0, 100.0))
    assert res.applied_cmd[0, 0, 1] == pytest.approx(0.1 / DT)
    assert sim.pose[0, 0, 2] == pytest.approx(-math.pi + 0.05)  # pi + 0.05 wrapped
    assert -math.pi < sim.pose[0, 0, 2] <= math.pi


def test_wrap_angle_maps_to_half_open_interval():
    np.testing.assert_allclose(
        wrap_angle(np.array([math.pi, -math.pi, 3 * math.pi, 0.3, -7.0])),
        [math.pi, math.pi, math.pi, 0.3, -7.0 + 2 * math.pi],
    )


def test_yaw_turns_first_then_the_robot_translates_along_the_new_heading():
    sim = sim_of(make_world())
    sim.step(cmd(1.0, 1.0))
    np.testing.assert_allclose(
        sim.pose[0, 0], [5.5 + 0.1 * math.cos(0.1), 5.5 + 0.1 * math.sin(0.1), 0.1]
    )


def test_nan_command_counts_as_zero_and_cmd_shape_is_checked():
    sim = sim_of(make_world())
    res = sim.step(np.array([[np.nan, np.inf]]))
    np.testing.assert_array_equal(sim.pose[0, 0], [5.5, 5.5, 0.0])
    assert res.moved[0, 0]  # a zero move is not an aborted one
    with pytest.raises(ValueError):
        sim.step(np.zeros((2, 2)))


# ------------------------------------------------------------------ aborted moves (§5.2.5)

WALL = "\n".join(["...#......"] * 10) + "\n"  # column 3 is a wall


def test_move_into_a_wall_is_aborted_but_the_turn_is_kept():
    sim = sim_of(make_world(WALL, starts=((2.95, 5.5, 0.0),), sources=({"x": 0.5, "y": 0.5},)))
    res = sim.step(cmd(1.0, 0.5))
    assert not res.moved[0, 0]
    assert tuple(sim.pose[0, 0, :2]) == (2.95, 5.5)
    assert sim.pose[0, 0, 2] == pytest.approx(0.05)


def test_move_off_the_map_edge_is_aborted():
    sim = sim_of(make_world(starts=((9.95, 5.5, 0.0),)))
    res = sim.step(cmd(1.0, 0.0))
    assert not res.moved[0, 0]
    assert sim.pose[0, 0, 0] == 9.95
    res = sim.step(cmd(-0.5, 0.0))  # backing away from the edge is fine
    assert res.moved[0, 0]


def test_move_whose_segment_cuts_an_obstacle_corner_is_aborted():
    # obstacle cell (1, 1); start in (0, 1), end in (1, 0): both free, the segment
    # crosses x = 1 at y = 1.03, inside the obstacle.
    text = "\n".join(["." * 10] * 8 + [".#" + "." * 8, "." * 10]) + "\n"
    yaw = -math.pi / 4
    w = make_world(text, starts=((0.95, 1.08, yaw + 0.0),), sources=({"x": 5.5, "y": 5.5},))
    sim = sim_of(w)
    step = 1.5 * DT
    end = np.array([0.95 + step * math.cos(yaw), 1.08 + step * math.sin(yaw)])
    assert w.is_free(end)
    res = sim.step(cmd(1.5, 0.0))
    assert not res.moved[0, 0]
    np.testing.assert_array_equal(sim.pose[0, 0, :2], [0.95, 1.08])


def test_move_that_comes_within_two_radii_of_another_robot_is_aborted():
    w = make_world(starts=((2.0, 5.5, 0.0), (2.5, 5.5, 0.0)))
    sim = sim_of(w)
    res = sim.step(np.array([[1.5, 0.0], [0.0, 0.0]]))  # robot 0 would end 0.35 m from robot 1
    np.testing.assert_array_equal(res.moved[0], [False, True])
    assert sim.pose[0, 0, 0] == 2.0
    res = sim.step(np.array([[0.5, 0.0], [0.0, 0.0]]))  # 0.05 m: ends 0.45 m away, allowed
    assert res.moved[0, 0]


def test_robots_are_resolved_in_index_order_within_a_tick():
    # Robot 1 checks against robot 0's position *after* robot 0 moved this tick.
    w = make_world(starts=((2.0, 5.5, 0.0), (2.45, 5.5, math.pi)))
    sim = sim_of(w)
    res = sim.step(np.array([[-0.5, 0.0], [0.0, 0.0]]))  # robot 0 backs off to x = 1.95
    assert res.moved[0, 0]
    # Both close in: robot 0 to x = 2.0 (0.45 m from robot 1: fine); robot 1 by 0.06 m to
    # x = 2.39 would be 0.39 m from robot 0's new position (< 0.4 m) -> aborted, although
    # it would have been 0.44 m from robot 0's old position.
    res = sim.step(np.array([[0.5, 0.0], [0.6, 0.0]]))
    np.testing.assert_array_equal(res.moved[0], [True, False])


def test_robots_starting_too_close_may_separate():
    w = make_world(starts=((2.0, 5.5, math.pi), (2.5, 5.5, 0.0)))
    sim = sim_of(w)
    sim.reset(np.array([[2.0, 5.5, math.pi], [2.2, 5.5, 0.0]]))  # 0.2 m < 2 radii
    res = sim.step(np.array([[0.5, 0.0], [0.5, 0.0]]))  # both drive apart
    assert np.all(res.moved)


# ------------------------------------------------------------------ currents and tides (§5.3.4)


def test_medium_tide_against_thrust1_keeps_the_robot_stationary():
    w = make_world(tide="medium", direction_deg=-90.0, starts=((5.5, 5.5, math.pi / 2),))
    sim = sim_of(w)
    for _ in range(20):
        res = sim.step(cmd(0.5, 0.0))  # thrust 1 north into a southward current of 0.5 m/s
        assert res.moved[0, 0]
    np.testing.assert_allclose(sim.pose[0, 0, :2], [5.5, 5.5], atol=1e-12)
    np.testing.assert_allclose(res.current[0], [0.0, -0.5], atol=1e-15)


@pytest.mark.parametrize(
    ("tide", "v", "net"),
    [("low", 0.5, 0.25), ("high", 1.5, 0.75), ("high", 0.5, -0.25), ("none", 0.5, 0.5)],
)
def test_tide_speeds_are_fractions_of_thrust1(tide, v, net):
    # low: thrust 1 makes half its speed upstream; high: thrust 2 makes half its speed.
    w = make_world(tide=tide, direction_deg=180.0, starts=((5.5, 5.5, 0.0),))
    sim = sim_of(w)
    sim.step(cmd(v, 0.0))
    assert sim.pose[0, 0, 0] == pytest.approx(5.5 + net * DT)


def test_random_tide_picks_among_the_four_levels_per_world_and_tick():
    sim = sim_of(make_world(tide="random"), n_worlds=50, seed=3)
    seen = []
    for _ in range(20):
        seen.append(sim.tide_level.copy())
        sim.step(np.zeros((50, 1, 2)))
    levels = np.array(seen)
    assert set(np.unique(levels)) == {0.0, 0.25, 0.5, 0.75}
    assert len(np.unique(levels[0])) > 1  # worlds differ
    assert len(np.unique(levels[:, 0])) > 1  # ticks differ


# ------------------------------------------------------------------ odometry


def test_odometry_equals_ground_truth_without_current_and_noise():
    text = "\n".join(["." * 10] * 6 + ["....##...."] * 4) + "\n"
    w = make_world(text, starts=((1.5, 1.5, 0.3), (2.5, 1.5, 0.0)))
    sim = sim_of(w)
    rng = np.random.default_rng(1)
    aborted = 0
    for _ in range(300):
        res = sim.step(np.stack([rng.uniform(-1, 2, 2), rng.uniform(-2, 2, 2)], axis=-1))
        aborted += int((~res.moved).sum())
        np.testing.assert_array_equal(sim.odom, sim.pose)
    assert aborted > 0  # the run did hit walls, edges or each other


def test_odometry_does_not_see_the_current_and_drift_grows_with_it():
    errors = {}
    for tide in ("none", "low", "high"):
        w = make_world(tide=tide, direction_deg=90.0, starts=((0.5, 0.5, 0.0),))
        sim = sim_of(w)
        for _ in range(50):
            sim.step(cmd(0.5, 0.0))  # east, while the current pushes north
        errors[tide] = float(np.hypot(*(sim.odom[0, 0, :2] - sim.pose[0, 0, :2])))
    assert errors["none"] == 0.0
    assert errors["low"] == pytest.approx(0.25 * 50 * DT)
    assert errors["high"] == pytest.approx(0.75 * 50 * DT)


def test_aborted_move_gives_no_odometry_translation():
    sim = sim_of(make_world(starts=((9.95, 5.5, 0.0),)))
    res = sim.step(cmd(1.0, 0.0))
    np.testing.assert_array_equal(res.odom_delta[0, 0], [0.0, 0.0, 0.0])


def test_odometry_noise_scales_with_distance_and_turn():
    n = 4000
    w = make_world(odom_noise=(0.1, 0.05))
    sim = sim_of(w, n_worlds=n, seed=5)
    res = sim.step(np.tile([1.0, 0.5], (n, 1, 1)))
    d, dth = 1.0 * DT, 0.5 * DT
    delta = res.odom_delta[:, 0]
    # undo the rotation by the (noisy) dyaw to get the body-frame translation noise
    c, s = np.cos(delta[:, 2]), np.sin(delta[:, 2])
    fx = c * delta[:, 0] + s * delta[:, 1]
    fy = -s * delta[:, 0] + c * delta[:, 1]
    assert np.std(fx) == pytest.approx(0.1 * d, rel=0.1)
    assert np.std(fy) == pytest.approx(0.1 * d, rel=0.1)
    assert np.std(delta[:, 2]) == pytest.approx(0.05 * (dth + d), rel=0.1)
    assert np.mean(fx) == pytest.approx(d, abs=3 * 0.1 * d / math.sqrt(n))
    # the true motion is noise-free
    np.testing.assert_allclose(sim.pose[:, 0, 0], 5.5 + d * math.cos(dth))


def test_odom_delta_composes_to_the_odometry_pose():
    w = make_world(odom_noise=(0.2, 0.1))
    sim = sim_of(w, n_worlds=3, seed=2)
    before = sim.odom.copy()
    res = sim.step(np.tile([1.2, -0.7], (3, 1, 1)))
    x, y, yaw = before[..., 0], before[..., 1], before[..., 2]
    dx, dy, dyaw = res.odom_delta[..., 0], res.odom_delta[..., 1], res.odom_delta[..., 2]
    np.testing.assert_allclose(sim.odom[..., 0], x + np.cos(yaw) * dx - np.sin(yaw) * dy)
    np.testing.assert_allclose(sim.odom[..., 1], y + np.sin(yaw) * dx + np.cos(yaw) * dy)
    np.testing.assert_allclose(sim.odom[..., 2], wrap_angle(yaw + dyaw))


# ------------------------------------------------------------------ gradient sensor (§5.4.1)


def test_gradient_rays_read_the_field_at_their_end_points():
    src = {"x": 7.5, "y": 5.5, "intensity": 1.0, "profile": "gaussian", "spread": 1.0}
    sim = sim_of(make_world(sources=(src,)))
    g = sim.sense_gradient()
    assert g.concentration.shape == (1, 1, 5) and g.center.shape == (1, 1)
    h = 1.5 / math.sqrt(2)
    ends = [(5.5, 4.0), (5.5 + h, 5.5 - h), (7.0, 5.5), (5.5 + h, 5.5 + h), (5.5, 7.0)]
    expected = [math.exp(-((x - 7.5) ** 2 + (y - 5.5) ** 2) / 2) for x, y in ends]
    np.testing.assert_allclose(g.concentration[0, 0], expected, rtol=1e-12)
    assert g.center[0, 0] == pytest.approx(math.exp(-2.0))
    assert not g.obstacle.any()


def test_gradient_rays_follow_the_heading():
    src = {"x": 5.5, "y": 8.5, "profile": "exponential", "spread": 1.0}
    sim = sim_of(make_world(sources=(src,), starts=((5.5, 5.5, math.pi / 2),)))
    g = sim.sense_gradient()
    assert g.concentration[0, 0, 2] == pytest.approx(math.exp(-1.5))  # 0 deg ray points north
    assert g.concentration[0, 0, 0] == pytest.approx(g.concentration[0, 0, 4])  # symmetric


def test_ray_ending_in_an_obstacle_or_off_map_is_flagged_and_nan():
    sim = sim_of(make_world(WALL, starts=((2.0, 9.0, 0.0),), sources=({"x": 0.5, "y": 0.5},)))
    g = sim.sense_gradient()
    # rays -90, -45, 0, 45, 90 deg: 0 deg ends at (3.5, 9) in the wall, 45 and 90 deg go off
    # the top edge (y > 10), -45 deg ends at (3.06, 7.94), also in the wall.
    np.testing.assert_array_equal(g.obstacle[0, 0], [False, True, True, True, True])
    assert np.isnan(g.concentration[0, 0, 1:]).all()
    assert np.isfinite(g.concentration[0, 0, 0]) and np.isfinite(g.center[0, 0])


def test_gradient_noise_has_the_configured_std():
    n = 3000
    sim = sim_of(make_world(sensor_noise=0.05), n_worlds=n, seed=4)
    clean = sim_of(make_world(), n_worlds=1).sense_gradient()
    g = sim.sense_gradient()
    err = g.concentration[:, 0, :] - clean.concentration[0, 0]
    assert np.std(err) == pytest.approx(0.05, rel=0.05)
    assert np.std(g.center[:, 0] - clean.center[0, 0]) == pytest.approx(0.05, rel=0.1)


def test_confirmed_source_is_attenuated_in_the_sensor_readings():
    src = {"x": 7.5, "y": 5.5, "profile": "gaussian", "spread": 2.0}
    sim = sim_of(make_world(sources=(src,), mission={"attenuation": 0.25}))
    before = sim.sense_gradient().center[0, 0]
    assert sim.confirm(0, np.array([7.3, 5.6])) == 0
    assert sim.sense_gradient().center[0, 0] == pytest.approx(0.25 * before)


# ------------------------------------------------------------------ beacons (§5.3.5, §6.4)


def test_beacon_ranges_are_distances_plus_noise():
    w = make_world(starts=((3.0, 4.0, 0.0),), beacons={"noise_std": 0.0})
    r = sim_of(w).sense_beacons()
    np.testing.assert_allclose(r[0, 0], [5.0, math.hypot(7, 4), math.hypot(7, 6), math.hypot(3, 6)])
    n = 4000
    w = make_world(starts=((3.0, 4.0, 0.0),), beacons={"noise_std": 0.3})
    r = sim_of(w, n_worlds=n, seed=1).sense_beacons()
    assert np.std(r[:, 0, 0] - 5.0) == pytest.approx(0.3, rel=0.06)
    assert np.mean(r[:, 0, 0]) == pytest.approx(5.0, abs=0.03)


def test_tdoa_values_are_range_differences_with_an_exact_zero_reference():
    w = make_world(starts=((3.0, 4.0, 0.0),), beacons={"model": "tdoa", "reference": 1})
    r = sim_of(w).sense_beacons()[0, 0]
    d = np.array([5.0, math.hypot(7, 4), math.hypot(7, 6), math.hypot(3, 6)])
    np.testing.assert_allclose(r, d - d[1])
    assert r[1] == 0.0
    w = make_world(starts=((3.0, 4.0, 0.0),),
                   beacons={"model": "tdoa", "noise_std": 0.2, "reference": 1})
    r = sim_of(w, n_worlds=50, seed=2).sense_beacons()
    assert np.all(r[:, 0, 1] == 0.0) and np.std(r[:, 0, 0]) > 0.1


@pytest.mark.parametrize("model", ["range", "tdoa"])
def test_reverberation_outliers_are_uniform_over_the_range(model):
    n = 4000
    w = make_world(beacons={"model": model, "outlier_prob": 1.0})
    r = sim_of(w, n_worlds=n, seed=3).sense_beacons()[:, 0, 1:]
    mr = w.beacon_max_range
    lo = -mr if model == "tdoa" else 0.0
    assert r.min() >= lo and r.max() <= mr
    assert np.mean(r) == pytest.approx((lo + mr) / 2, abs=0.05 * mr)
    assert np.std(r) == pytest.approx((mr - lo) / math.sqrt(12), rel=0.05)


def test_outlier_fraction_matches_outlier_prob():
    n = 5000
    w = make_world(starts=((3.0, 4.0, 0.0),), beacons={"outlier_prob": 0.2})
    r = sim_of(w, n_worlds=n, seed=6).sense_beacons()[:, 0, 0]
    assert np.mean(np.abs(r - 5.0) > 1e-9) == pytest.approx(0.2, abs=0.02)


def test_missed_pings_are_nan_and_a_missed_tdoa_reference_voids_the_reading():
    n = 2000
    w = make_world(beacons={"miss_prob": 0.3})
    r = sim_of(w, n_worlds=n, seed=7).sense_beacons()
    assert np.mean(np.isnan(r)) == pytest.approx(0.3, abs=0.02)
    w = make_world(beacons={"model": "tdoa", "miss_prob": 0.3})
    r = sim_of(w, n_worlds=n, seed=7).sense_beacons()[:, 0, :]
    ref_missed = np.isnan(r[:, 0])
    assert ref_missed.any() and np.all(np.isnan(r[ref_missed]))
    assert np.all(r[~ref_missed, 0] == 0.0)


# ------------------------------------------------------------------ confirmation


def test_confirm_takes_the_nearest_unconfirmed_source_within_the_radius():
    srcs = ({"x": 2.5, "y": 2.5}, {"x": 3.0, "y": 2.5}, {"x": 8.5, "y": 8.5})
    sim = sim_of(make_world(sources=srcs, mission={"confirm_radius": 1.0}), n_worlds=2)
    assert sim.confirm(0, np.array([2.9, 2.5])) == 1
    assert sim.confirm(0, np.array([2.9, 2.5])) == 0  # 1 is taken, 0 is 0.4 m away
    assert sim.confirm(0, np.array([2.9, 2.5])) == -1
    assert sim.confirm(0, np.array([6.0, 6.0])) == -1  # a false report
    np.testing.assert_array_equal(sim.confirmed, [[True, True, False], [False, False, False]])
    np.testing.assert_allclose(sim.gains, [[0.1, 0.1, 1.0], [1.0, 1.0, 1.0]])
    assert sim.confirm(1, np.array([np.nan, 1.0])) == -1


# ------------------------------------------------------------------ reset, batching, determinism


def test_reset_spreads_robots_from_one_start_without_collisions():
    w = World(load_scenario(SCENARIO_DIR / "default_mission.yaml"))
    sim = BatchSim(w, n_worlds=4, rng=np.random.default_rng(0))
    assert sim.robot_names == ["agent_0", "agent_1", "mdp_agent"]
    p = sim.pose[0, :, :2]
    d = np.hypot(*(p[:, None] - p[None]).transpose(2, 0, 1))
    assert np.all(d[~np.eye(3, dtype=bool)] >= 2 * w.radius)
    assert np.all(w.is_free(sim.pose[..., :2]))
    np.testing.assert_array_equal(sim.pose, np.broadcast_to(sim.pose[0], sim.pose.shape))
    np.testing.assert_array_equal(sim.odom, sim.pose)
    sim8 = BatchSim(w, n_worlds=1, n_robots=8, rng=np.random.default_rng(0))
    assert sim8.robot_names[-1] == "agent_7"
    p = sim8.pose[0, :, :2]
    d = np.hypot(*(p[:, None] - p[None]).transpose(2, 0, 1))
    assert np.all(d[~np.eye(8, dtype=bool)] >= 2 * w.radius)


def test_reset_rejects_starts_in_obstacles_and_wrong_shapes():
    sim = sim_of(make_world(WALL, starts=((0.5, 0.5, 0.0),), sources=({"x": 1.5, "y": 1.5},)))
    with pytest.raises(ValueError):
        sim.reset(np.array([[3.5, 0.5, 0.0]]))
    with pytest.raises(ValueError):
        sim.reset(np.zeros((2, 2, 3)) + 0.5)
    sim.reset(np.array([[1.5, 0.5, 4.0]]))
    assert sim.pose[0, 0, 2] == pytest.approx(4.0 - 2 * math.pi)


def run(sim: BatchSim, cmds: np.ndarray) -> list:
    out = []
    for c in cmds:
        res = sim.step(c)
        g = sim.sense_gradient()
        out.append((sim.pose.copy(), sim.odom.copy(), res.moved.copy(), res.odom_delta.copy(),
                    g.concentration.copy(), g.center.copy(), sim.sense_beacons().copy()))
    return out


def test_batch_step_equals_stepping_worlds_one_by_one():
    # Noise-free and a fixed tide: the batch must be bit-identical to W single worlds.
    # (With noise the draws are consumed in a different order, so only the
    # distribution, not the values, can match.)
    scn = load_scenario(SCENARIO_DIR / "walls_30x20.yaml")
    data_w = World(scn)
    w = make_world(
        "\n".join(scn.world.map_rows) + "\n",
        starts=tuple(tuple(p) for p in scn.start_poses()),
        sources=[{"x": s.x, "y": s.y, "profile": s.profile, "spread": s.spread,
                  "intensity": s.intensity} for s in scn.sources],
        tide="medium",
        direction_deg=30.0,
    )
    assert w.n_sources == data_w.n_sources
    n_w, n_r, ticks = 6, 3, 80
    rng = np.random.default_rng(11)
    shift = np.array([[rng.uniform(-0.3, 0.3), 0.0, rng.uniform(-3, 3)] for _ in range(n_w)])
    starts = w.start_poses(n_r)[None] + shift[:, None, :]
    cmds = np.stack([rng.uniform(-1, 2, (ticks, n_w, n_r)), rng.uniform(-2, 2, (ticks, n_w, n_r))],
                    axis=-1)
    batch = BatchSim(w, n_worlds=n_w, rng=np.random.default_rng(0))
    batch.reset(starts)
    got = run(batch, cmds)
    for k in range(n_w):
        single = BatchSim(w, n_worlds=1, rng=np.random.default_rng(0))
        single.reset(starts[k : k + 1])
        ref = run(single, cmds[:, k : k + 1])
        for t in range(ticks):
            for a, b in zip(got[t], ref[t], strict=True):
                np.testing.assert_array_equal(a[k : k + 1], b)
    moved = np.array([g[2] for g in got])
    assert (~moved).any() and moved.any()


def noisy_world() -> World:
    """tide_world with a random tide: every kind of random draw is exercised."""
    data = yaml.safe_load((SCENARIO_DIR / "tide_world.yaml").read_text())
    data["current"]["tide"] = "random"
    data["beacons"]["miss_prob"] = 0.1
    return World(parse_scenario(data))


def test_same_seed_gives_the_same_run_and_another_seed_does_not():
    # walls_30x20: range beacons with outliers and misses; noisy_world: TDoA, random tide
    w = World(load_scenario(SCENARIO_DIR / "walls_30x20.yaml"))
    for world in (w, noisy_world()):
        cmds = np.random.default_rng(0).uniform(-1, 1.5, (60, 4, world.scenario.robots.count, 2))
        a = run(BatchSim(world, n_worlds=4, rng=np.random.default_rng(42)), cmds)
        b = run(BatchSim(world, n_worlds=4, rng=np.random.default_rng(42)), cmds)
        c = run(BatchSim(world, n_worlds=4, rng=np.random.default_rng(43)), cmds)
        for x, y in zip(a, b, strict=True):
            for u, v in zip(x, y, strict=True):
                np.testing.assert_array_equal(u, v)
        assert not np.array_equal(a[-1][1], c[-1][1])  # odometry noise differs


def test_default_rng_comes_from_the_scenario_seed():
    w = noisy_world()
    a = BatchSim(w, n_worlds=2)
    b = BatchSim(w, n_worlds=2)
    a.step(np.ones((2, 3, 2)))
    b.step(np.ones((2, 3, 2)))
    np.testing.assert_array_equal(a.odom, b.odom)
    np.testing.assert_array_equal(a.sense_beacons(), b.sense_beacons())


def test_ground_truth_is_a_copy_of_the_pose():
    sim = sim_of(make_world())
    gt = sim.ground_truth()
    gt[...] = 0.0
    assert sim.pose[0, 0, 0] == 5.5
    assert sim.time == 0.0
    sim.step(cmd(0.0, 0.0))
    assert sim.tick == 1 and sim.time == pytest.approx(DT)
