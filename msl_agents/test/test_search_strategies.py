"""Behaviour of the search baselines' cores (synthetic observations, no simulator)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from msl_agents.search import registry
from msl_agents.search.base import RaySpec, RobotLimits, SearchEnv, SearchObs, robot_streams
from msl_agents.search.brw import BiasedRandomWalkStrategy
from msl_agents.search.frontier import FrontierStrategy
from msl_agents.search.gradient import Climber, GradientStrategy
from msl_agents.search.gso import GsoStrategy
from msl_agents.search.lawnmower import LawnmowerStrategy
from msl_agents.search.motion import MapAvoider, gradient_estimate, heading_command
from msl_agents.search.nav import NavGrid, frontier_mask
from msl_agents.search.pso import PsoStrategy
from msl_agents.search.random_walk import RandomWalkStrategy
from msl_runtime.contract import SEARCH_STRATEGIES, TEAM_COUPLED_SEARCH
from msl_runtime.grid import GridMap

ANGLES = np.radians([-90.0, -45.0, 0.0, 45.0, 90.0])
LIMITS = RobotLimits(0.5, 1.5, 1.0, 0.2, 0.2)


def open_map(cols: int = 20, rows: int = 12) -> GridMap:
    g = np.zeros((rows, cols), dtype=bool)
    g[0, :] = g[-1, :] = g[:, 0] = g[:, -1] = True
    return GridMap(g, 1.0)


def env_for(grid: GridMap, n_robots: int = 1, n_worlds: int = 1, team=None, size=None,
            noise: float = 0.01) -> SearchEnv:
    team = tuple(range(n_robots)) if team is None else tuple(team)
    return SearchEnv(grid, LIMITS, RaySpec(ANGLES, 1.5, noise), n_worlds, n_robots, team,
                     size or n_robots)


def obs_at(pose, rays=None, center=None, coverage=None, known=None, t=0.0) -> SearchObs:
    pose = np.asarray(pose, dtype=float)
    W, R = pose.shape[:2]
    rays = np.zeros((W, R, 5)) if rays is None else np.asarray(rays, dtype=float)
    center = np.zeros((W, R)) if center is None else np.asarray(center, dtype=float)
    if coverage is None:
        coverage = np.full((W, R, 12, 20), -1, dtype=np.int8)
    known = np.zeros((W, 0, 2)) if known is None else np.asarray(known, dtype=float)
    return SearchObs(t, pose, rays, np.zeros((W, R, 5), dtype=bool), center, coverage, known,
                     np.ones((W, R), dtype=bool))


def linear_rays(pose: np.ndarray, g: np.ndarray, c0: float) -> tuple[np.ndarray, np.ndarray]:
    """Ray/centre readings of the linear field c = c0 + g · (p − pose)."""
    ang = pose[..., 2:3] + ANGLES
    px, py = 1.5 * np.cos(ang), 1.5 * np.sin(ang)
    return c0 + g[0] * px + g[1] * py, np.full(pose.shape[:2], c0)


# ------------------------------------------------------------------ registry


def test_registry_names_equal_the_contract_and_baselines_instantiate():
    assert registry.names() == SEARCH_STRATEGIES
    for name in registry.names():
        if name == "enn" and registry.unusable("enn") is not None:
            continue  # the evolved team needs its module and a policy file
        strat = registry.make(name)
        assert strat.name == name
        assert strat.team_coupled == (name in TEAM_COUPLED_SEARCH)


def test_registry_rejects_unknown_names():
    with pytest.raises(KeyError, match="volcano"):
        registry.get("volcano")


# ------------------------------------------------------------------ helpers


def test_gradient_estimate_recovers_a_linear_field_in_any_heading():
    g = np.array([0.03, -0.02])
    pose = np.array([[[5.0, 5.0, 0.3], [5.0, 5.0, 2.5]]])
    rays, center = linear_rays(pose, g, 0.4)
    est, snr = gradient_estimate(rays, center, pose[..., 2], RaySpec(ANGLES, 1.5, 0.01))
    np.testing.assert_allclose(est, np.broadcast_to(g, est.shape), atol=1e-12)
    assert np.all(snr > 3)
    rays[0, 0, 2:] = np.nan  # only two rays left: still a 2-D fit
    est2, _ = gradient_estimate(rays, center, pose[..., 2], RaySpec(ANGLES, 1.5, 0.01))
    np.testing.assert_allclose(est2[0, 0], g, atol=1e-12)
    rays[0, 0, 1] = np.nan  # one ray: no estimate
    est3, snr3 = gradient_estimate(rays, center, pose[..., 2], RaySpec(ANGLES, 1.5, 0.01))
    assert np.all(est3[0, 0] == 0) and snr3[0, 0] == 0


def test_heading_command_turns_towards_the_heading_and_stops_to_turn_sharply():
    cmd = heading_command(np.array([[0.0, 0.0]]), np.array([[0.2, 2.5]]), 1.5, LIMITS)
    assert cmd[0, 0, 1] > 0 and cmd[0, 0, 0] == pytest.approx(1.5 * math.cos(0.2))
    assert cmd[0, 1, 0] == 0.0 and cmd[0, 1, 1] == LIMITS.max_omega


def test_map_avoider_bends_headings_that_run_into_walls_only():
    av = MapAvoider(open_map())
    xy = np.array([[[1.4, 6.0], [10.0, 6.0]]])
    out = av.steer(xy, np.array([[math.pi, math.pi]]))  # west: a wall 0.4 m ahead of robot 0
    assert av.clear(xy[:, :1], out[:, :1]).all() and out[0, 0] != pytest.approx(math.pi)
    assert out[0, 1] == pytest.approx(math.pi)


def test_nav_grid_descends_the_shortest_path_around_a_wall():
    g = np.zeros((7, 9), dtype=bool)
    g[0:5, 4] = True  # a wall from the south edge, open in the north
    nav = NavGrid(GridMap(g, 1.0))
    goal = nav.cell_index(np.array([7.5, 0.5]))
    field = nav.fields(np.array([goal]))[0]
    cell = int(nav.cell_index(np.array([0.5, 0.5])))
    path = [cell]
    for _ in range(30):
        cell = int(nav.next_cell(np.array(cell), field[nav.nbr_pad[cell]], field[cell]))
        if cell == path[-1]:
            break
        path.append(cell)
        assert nav.free[cell]
    assert path[-1] == goal
    rows = [c // 9 for c in path]
    assert max(rows) >= 5  # it went around the top of the wall
    assert field[path[0]] == pytest.approx(sum(
        math.hypot(*np.subtract(divmod(a, 9), divmod(b, 9))) for a, b in itertools.pairwise(path)))


def test_frontier_mask_marks_unvisited_cells_next_to_visited_ones():
    cov = np.full((3, 4), -1, dtype=np.int8)
    cov[:, 0] = 0
    cov[0, 3] = 100
    f = frontier_mask(cov)
    assert f[:, 1].all() and not f[:, 2:].any() and not f[:, 0].any()


def test_robot_streams_do_not_depend_on_how_the_team_is_split():
    grid = open_map()
    team = RandomWalkStrategy()
    team.reset(env_for(grid, 2), np.random.default_rng(5))
    solo = [RandomWalkStrategy(), RandomWalkStrategy()]
    for k, s in enumerate(solo):
        s.reset(env_for(grid, 1, team=(k,), size=2), np.random.default_rng(5))
    pose = np.array([[[5.0, 5.0, 0.0], [12.0, 6.0, 1.0]]])
    for _ in range(40):
        both = team.act(obs_at(pose))
        one = np.concatenate([s.act(obs_at(pose[:, k:k + 1])) for k, s in enumerate(solo)], 1)
        np.testing.assert_array_equal(both, one)
        pose[..., 2] += 0.05
    assert robot_streams(np.random.default_rng(5), env_for(grid, 1))[0].random() != \
        robot_streams(np.random.default_rng(6), env_for(grid, 1))[0].random()


# ------------------------------------------------------------------ strategies


def test_lawnmower_splits_lanes_among_the_team_and_drives_at_thrust2():
    grid = open_map(20, 12)
    lm = LawnmowerStrategy()
    lm.reset(env_for(grid, 2), np.random.default_rng(0))
    pose = np.array([[[3.5, 1.5, math.pi], [3.5, 4.5, math.pi]]])  # facing the lane ends
    cmd = lm.act(obs_at(pose))
    lanes = [sorted({round(y, 2) for y in lm.plan.xy[r, :lm.plan.count[r], 1]}) for r in (0, 1)]
    assert lanes[0] == [1.5, 7.5] and lanes[1] == [4.5, 10.5]  # every 2nd lane, 3 m apart
    assert np.all(cmd[..., 0] <= LIMITS.thrust2 + 1e-9) and cmd[0, :, 0].max() > 1.0


def test_lawnmower_holds_its_waypoint_while_busy_and_advances_when_reached():
    grid = open_map(20, 12)
    lm = LawnmowerStrategy()
    lm.reset(env_for(grid, 1), np.random.default_rng(0))
    first = obs_at(np.array([[[2.5, 1.5, 0.0]]]))
    lm.targets(first)
    k = lm.plan.count[0]
    goal = lm.plan.xy[0, 0] if lm.forward[0, 0] else lm.plan.xy[0, k - 1]
    at_goal = obs_at(np.array([[[goal[0], goal[1], 0.0]]]))
    lm.targets(at_goal, hold=np.array([[True]]))
    assert lm.index[0, 0] == 0
    lm.targets(at_goal)
    assert lm.index[0, 0] == 1


def test_climber_follows_a_significant_gradient_but_not_towards_a_known_source():
    grid = open_map()
    env = env_for(grid, 1)
    pose = np.array([[[6.0, 6.0, 0.0]]])
    rays, center = linear_rays(pose, np.array([0.05, 0.0]), 0.3)
    cl = Climber(env)
    climb, heading = cl.heading(obs_at(pose, rays, center))
    assert climb[0, 0] and heading[0, 0] == pytest.approx(0.0, abs=1e-9)
    cl2 = Climber(env)
    climb2, _ = cl2.heading(obs_at(pose, rays, center, known=[[[9.0, 6.0]]]))
    assert not climb2[0, 0]  # the plume of a reported source
    flat_rays, flat_c = linear_rays(pose, np.array([0.0, 0.0]), 0.3)
    assert not Climber(env).heading(obs_at(pose, flat_rays, flat_c))[0][0, 0]


def test_climber_gives_up_a_peak_that_gains_nothing_and_taboos_it():
    env = env_for(open_map(), 1)
    cl = Climber(env, patience_s=2.0)
    pose = np.array([[[6.0, 6.0, 0.0]]])
    rays, center = linear_rays(pose, np.array([0.05, 0.0]), 0.3)
    states = [cl.heading(obs_at(pose, rays, center))[0][0, 0] for _ in range(20)]
    assert states[0] and not states[-1]  # no gain for > patience: stopped and remembered
    assert np.isfinite(cl.taboo[0, 0]).all(axis=-1).sum() >= 1


def test_gradient_strategy_climbs_where_it_can_and_sweeps_elsewhere():
    grid = open_map()
    gs = GradientStrategy()
    gs.reset(env_for(grid, 1), np.random.default_rng(0))
    pose = np.array([[[6.0, 6.0, 1.0]]])
    rays, center = linear_rays(pose, np.array([0.0, 0.06]), 0.3)  # uphill = north (+y)
    cmd = gs.act(obs_at(pose, rays, center))
    assert cmd[0, 0, 1] > 0  # turns left towards +y (yaw 1.0 -> pi/2)
    assert cmd[0, 0, 0] <= LIMITS.thrust1 + 1e-9  # climbs at thrust 1
    flat, c0 = linear_rays(pose, np.zeros(2), 0.0)
    assert gs.act(obs_at(pose, flat, c0))[0, 0, 0] > LIMITS.thrust1  # sweeping at thrust 2


def test_brw_runs_longer_up_the_gradient():
    def tumbles(rising: bool) -> int:
        brw = BiasedRandomWalkStrategy(mean_run_s=2.0, bias=4.0)
        brw.reset(env_for(open_map(60, 60), 1), np.random.default_rng(1))
        pose = np.array([[[30.0, 30.0, 0.0]]])
        n, last = 0, None
        for k in range(2000):
            c = np.array([[0.1 + (0.01 * k if rising else 0.0)]])
            brw.act(obs_at(pose, center=c))
            if last is not None and brw.heading[0, 0] != last:
                n += 1
            last = brw.heading[0, 0]
            pose[0, 0, 2] = brw.heading[0, 0]
        return n

    up, flat = tumbles(True), tumbles(False)
    assert up < 0.5 * flat  # bias 4: about a quarter of the tumbles


def test_frontier_goes_to_the_nearest_frontier_by_path_not_by_straight_line():
    g = np.zeros((12, 20), dtype=bool)
    g[0, :] = g[-1, :] = g[:, 0] = g[:, -1] = True
    g[1:11, 8] = True  # a wall west of the robot, no gap
    g[1:5, 8] = False  # ... except a gap in the south
    grid = GridMap(g, 1.0)
    fs = FrontierStrategy(dispersion=0.0, homing=False, min_distance=0.0)
    fs.reset(env_for(grid, 1), np.random.default_rng(0))
    cov = np.where(g, 100, 0).astype(np.int8)[None, None]
    cov[0, 0, 8:11, 6:8] = -1  # unvisited just behind the wall (2 m away in a straight line)
    cov[0, 0, 2:4, 15:17] = -1  # unvisited 6 m away, same side
    fs.act(obs_at(np.array([[[10.5, 9.5, 0.0]]]), coverage=cov))
    col = fs.target[0, 0] % 20
    assert col >= 14  # behind the wall is ~12 m by path


def test_pso_pulls_robots_towards_the_best_reading_and_ignores_known_sources():
    grid = open_map(30, 20)
    pso = PsoStrategy(craziness=0.0)
    pso.reset(env_for(grid, 2), np.random.default_rng(3))
    pose = np.array([[[5.0, 5.0, 0.0], [15.0, 5.0, 0.0]]])
    c = np.array([[0.1, 0.6]])
    for _ in range(5):
        pso.act(obs_at(pose, center=c))
    np.testing.assert_allclose(pso.pbest[0, 1], [15.0, 5.0])
    assert pso.pfit[0].argmax() == 1 and pso.swarming.all()
    assert pso.v[0, 0, 0] > 0  # robot 0 accelerates east, towards gbest
    pso2 = PsoStrategy(craziness=0.0)
    pso2.reset(env_for(grid, 2), np.random.default_rng(3))
    pso2.act(obs_at(pose, center=c, known=[[[15.5, 5.0]]]))
    assert pso2.pfit[0, 1] == 0.0  # a reported source is "collected": no fitness there


def test_gso_follows_a_brighter_neighbour_and_adapts_its_radius():
    grid = open_map(30, 20)
    gso = GsoStrategy(sense_range=12.0)
    gso.reset(env_for(grid, 3), np.random.default_rng(2))
    pose = np.array([[[5.0, 5.0, 0.0], [9.0, 5.0, 0.0], [25.0, 15.0, 0.0]]])
    c = np.array([[0.1, 0.8, 0.9]])
    gso.act(obs_at(pose, center=c))
    np.testing.assert_allclose(gso.luc[0], 0.6 * 5.0 + 0.6 * c[0])  # (1-rho) l0 + gamma J
    assert gso.leader[0, 0] == 1  # robot 2 is brighter but out of range
    assert gso.leader[0, 2] == -1  # the brightest has no brighter neighbour
    assert gso.rd[0, 0] == pytest.approx(12.0)  # n_t - |N| > 0 pushes r_d up, capped at r_s


def test_a_robots_numbers_do_not_depend_on_its_batch_mates():
    pose = np.array([[[6.0, 6.0, 0.4], [1.3, 5.0, 3.0]]])  # robot 1 faces the west wall
    rays, center = linear_rays(pose, np.array([0.03, 0.01]), 0.3)
    rays[0, 1, 0] = np.nan  # robot 1 has a ray in the wall: the general fit
    spec = RaySpec(ANGLES, 1.5, 0.01)
    both = gradient_estimate(rays, center, pose[..., 2], spec)
    alone = gradient_estimate(rays[:, :1], center[:, :1], pose[:, :1, 2], spec)
    assert np.array_equal(both[0][:, :1], alone[0]) and np.array_equal(both[1][:, :1], alone[1])
    av = MapAvoider(open_map())
    h = np.array([[4.0, 3.0]])  # robot 0's heading is clear but not wrapped
    assert np.array_equal(av.steer(pose[..., :2], h)[:, :1], av.steer(pose[:, :1, :2], h[:, :1]))


def test_a_worlds_gradient_does_not_depend_on_the_other_worlds_of_the_batch():
    """The headless runner estimates the ray-fan gradient once for every world of a batch
    (SearchObs.gradient): each world's numbers must equal its own estimate, bit for bit,
    whether all, some or none of the robots have every ray."""
    rng = np.random.default_rng(3)
    spec = RaySpec(ANGLES, 1.5, 0.01)
    pose = np.concatenate([rng.uniform(1, 19, (6, 3, 2)), rng.uniform(-3, 3, (6, 3, 1))], -1)
    rays, center = rng.uniform(0.0, 1.0, (6, 3, 5)), rng.uniform(0.0, 1.0, (6, 3))
    rays[1, 0, 2] = rays[2, :, 0] = rays[4, 1, :3] = np.nan  # some, all, most rays in walls
    batch = gradient_estimate(rays, center, pose[..., 2], spec)
    for w in range(6):
        one = gradient_estimate(rays[w:w + 1], center[w:w + 1], pose[w:w + 1, :, 2], spec)
        assert np.array_equal(batch[0][w:w + 1], one[0]) and np.array_equal(batch[1][w:w + 1],
                                                                             one[1])


@pytest.mark.parametrize("name", ["gradient", "frontier", "pso", "gso"])
def test_a_precomputed_gradient_gives_the_same_commands(name):
    """SearchObs.gradient (the runner's shared estimate) changes nothing a climber does."""
    grid = open_map()
    pose = np.array([[[5.0, 5.0, 0.3], [12.0, 6.0, 2.0], [15.0, 8.0, -1.0]]])
    rays, center = linear_rays(pose, np.array([0.03, 0.01]), 0.3)
    rays[0, 2, 1] = np.nan
    plain = obs_at(pose, rays, center)
    shared = plain._replace(gradient=gradient_estimate(rays, center, pose[..., 2],
                                                       RaySpec(ANGLES, 1.5, 0.01)))
    a, b = registry.make(name), registry.make(name)
    assert a.uses_gradient
    for s in (a, b):
        s.reset(env_for(grid, 3), np.random.default_rng(1))
    for k in range(5):
        assert np.array_equal(a.act(plain._replace(t=0.2 * k)), b.act(shared._replace(t=0.2 * k)))
