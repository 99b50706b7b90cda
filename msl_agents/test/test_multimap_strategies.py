"""Strategies driving worlds whose maps differ (SearchEnv.grid as a tuple of GridMaps).

Every world of a multi-map batch must act exactly as it would in a batch where every
world has its map: the batch is compared, tick after tick on the same observations,
with single-map reference instances (generated scenarios, simulated with one BatchSim
per world, coverage padded per the padding convention of msl_agents.search.maps).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from msl_agents.coverage import mark_points, new_coverage
from msl_agents.search import registry
from msl_agents.search.base import RaySpec, RobotLimits, SearchEnv, SearchObs
from msl_agents.search.detector import PeakFitDetector
from msl_agents.search.enn import EnnStrategy
from msl_agents.search.escape import StallEscape
from msl_agents.search.maps import MapStack, pad_coverage
from msl_agents.search.motion import MapAvoider
from msl_agents.search.nav import NavGrid, NavStack, make_nav
from msl_runtime.grid import GridMap
from msl_sim.batch import BatchSim
from msl_sim.scenario.generate import generate_scenario
from msl_sim.world import World

R = 2  # robots per world
TICKS = 240
#: strategies that draw no random numbers: a batch equals W = 1 instances too
DETERMINISTIC = ("frontier", "lawnmower", "gradient", "enn_bare")


def _fit(cov: np.ndarray, rows: int, cols: int) -> np.ndarray:
    """Coverage (R, r, c) cropped / padded with obstacles to (R, rows, cols)."""
    cov = cov[:, :rows, :cols]
    return pad_coverage(cov, rows, cols)


def _strategy(name: str):
    if name == "enn_bare":
        return EnnStrategy(escape=None)
    return registry.make(name)


def _names() -> list[str]:
    out = [n for n in registry.names() if registry.unusable(n) is None]
    if "enn" in out:
        out.append("enn_bare")
    return out


class _Worlds:
    """One BatchSim per world (maps A, B, A), observations and coverage kept here."""

    def __init__(self) -> None:
        self.worlds = [World(generate_scenario("rooms", s)) for s in (0, 1)]
        self.order = (0, 1, 0)  # world w uses self.worlds[order[w]]
        self.grids = tuple(self.worlds[i].grid_map for i in self.order)
        self.sims = [BatchSim(self.worlds[i], 1, R, np.random.default_rng(10 + w))
                     for w, i in enumerate(self.order)]
        self.cov = [np.broadcast_to(new_coverage(self.worlds[i].grid), (R, *g.grid.shape)).copy()
                    for i, g in zip(self.order, self.grids, strict=True)]
        self.stack = MapStack(self.grids, len(self.order))
        wd = self.worlds[0]
        dt = wd.scenario.mission.dt
        self.limits = RobotLimits(wd.thrust1, wd.thrust2, wd.max_omega, dt, wd.radius)
        self.rays = RaySpec(np.asarray(wd.ray_angles), wd.ray_length,
                            wd.scenario.sensors.noise_std)
        self.t = 0.0

    def env(self, grid, n_worlds: int | None = None) -> SearchEnv:
        n = len(self.order) if n_worlds is None else n_worlds
        return SearchEnv(grid, self.limits, self.rays, n, R, tuple(range(R)), R)

    def observe(self, tick: int) -> tuple[SearchObs, list[np.ndarray]]:
        """The batch observation (coverage padded) and each world's own coverage."""
        pose, rays, obst, centre = [], [], [], []
        for sim, cov in zip(self.sims, self.cov, strict=True):
            g = sim.sense_gradient()
            pose.append(sim.pose[0].copy())
            rays.append(g.concentration[0])
            obst.append(g.obstacle[0])
            centre.append(g.center[0])
            ang = sim.pose[0, :, 2:3] + sim.world.ray_angles
            ends = sim.pose[0, :, None, :2] + sim.world.ray_length * np.stack(
                [np.cos(ang), np.sin(ang)], -1)
            pts = np.concatenate([sim.pose[0, :, None, :2], ends], axis=1).reshape(1, -1, 2)
            pts = np.broadcast_to(pts, (R, *pts.shape[1:]))
            mark_points(cov, pts, sim.world.resolution)
        W = len(self.sims)
        known = np.full((W, 1, 2), np.nan)
        if tick > 120:  # a reported source: exercises the known-source paths
            for w, sim in enumerate(self.sims):
                known[w, 0] = sim.world.source_xy[0]
        cov = np.stack([pad_coverage(c, self.stack.rows_p, self.stack.cols_p) for c in self.cov])
        obs = SearchObs(self.t, np.stack(pose), np.stack(rays), np.stack(obst), np.stack(centre),
                        cov, known, np.ones((W, R), dtype=bool))
        return obs, self.cov

    def step(self, cmd: np.ndarray) -> None:
        for w, sim in enumerate(self.sims):
            sim.step(cmd[w][None])
        self.t += self.limits.dt


def _ref_obs(obs: SearchObs, own: list[np.ndarray], grid: GridMap, worlds: list[int]
             ) -> SearchObs:
    """``obs`` for a single-map instance on ``grid`` serving ``worlds``: the worlds' own
    coverage fitted to that map's shape (only the worlds using ``grid`` are compared)."""
    cov = np.stack([_fit(own[w], grid.rows, grid.cols) for w in worlds])
    return SearchObs(obs.t, obs.pose[worlds], obs.rays[worlds], obs.ray_obstacle[worlds],
                     obs.center[worlds], cov, obs.known_sources[worlds], obs.active[worlds])


@pytest.mark.parametrize("name", _names())
def test_a_multi_map_batch_commands_each_world_as_a_batch_on_its_own_map(name):
    """Batch (A, B, A) vs single-map references: W = 1 instances per world for the
    deterministic strategies, else instances on A and on B with the same W and seed (the
    same random streams; a W-world lawnmower on one map would order every world's lanes
    from world 0's start, the multi-map one from the first world using each map)."""
    ws = _Worlds()
    rng_seed = 5
    batch = _strategy(name)
    batch.reset(ws.env(ws.grids), np.random.default_rng(rng_seed))
    maps = ws.worlds[0].grid_map, ws.worlds[1].grid_map
    refs = []
    for g in maps if name not in DETERMINISTIC else ():
        s = _strategy(name)
        s.reset(ws.env(g), np.random.default_rng(rng_seed))
        refs.append(s)
    # deterministic strategies: one W = 1 instance per world, too
    singles = []
    if name in DETERMINISTIC:
        for i in ws.order:
            s = _strategy(name)
            s.reset(ws.env(maps[i], 1), np.random.default_rng(rng_seed))
            singles.append(s)
    W = len(ws.order)
    for tick in range(TICKS):
        obs, own = ws.observe(tick)
        cmd = batch.act(obs)
        assert cmd.shape == (W, R, 2) and np.all(np.isfinite(cmd))
        for m, ref in enumerate(refs):
            g = maps[m]
            rc = ref.act(_ref_obs(obs, own, g, list(range(W))))
            for w in range(W):
                if ws.order[w] == m:
                    np.testing.assert_array_equal(cmd[w], rc[w], err_msg=f"{name} tick {tick}")
        for w, s in enumerate(singles):
            sc = s.act(_ref_obs(obs, own, maps[ws.order[w]], [w]))
            np.testing.assert_array_equal(cmd[w], sc[0], err_msg=f"{name} W=1 tick {tick}")
        ws.step(cmd)


def test_the_detector_reports_in_a_multi_map_batch_what_single_map_detectors_do():
    ws = _Worlds()
    maps = ws.worlds[0].grid_map, ws.worlds[1].grid_map
    det = PeakFitDetector()
    det.reset(ws.env(ws.grids), np.random.default_rng(0))
    refs = [PeakFitDetector() for _ in ws.order]
    for w, d in enumerate(refs):
        d.reset(ws.env(maps[ws.order[w]], 1), np.random.default_rng(0))
    drive = registry.make("gradient")
    drive.reset(ws.env(ws.grids), np.random.default_rng(0))
    for tick in range(TICKS):
        obs, own = ws.observe(tick)
        got = det.update(obs)
        want = []
        for w, d in enumerate(refs):
            want += [x._replace(world=w) for x in d.update(
                _ref_obs(obs, own, maps[ws.order[w]], [w]))]
        assert sorted(got) == sorted(want)
        ws.step(drive.act(obs))


# ------------------------------------------------------------------ per-world map use


def _two_boxes() -> tuple[GridMap, GridMap]:
    """A: an open 20 x 12 box; B: an open 16 x 14 box with a wall at column 8 (x 8-9 m)."""
    a = np.zeros((12, 20), dtype=bool)
    a[0, :] = a[-1, :] = a[:, 0] = a[:, -1] = True
    b = np.zeros((14, 16), dtype=bool)
    b[0, :] = b[-1, :] = b[:, 0] = b[:, -1] = True
    b[:, 8] = True
    return GridMap(a, 1.0), GridMap(b, 1.0)


def _box_env(grid, n_worlds: int = 2) -> SearchEnv:
    limits = RobotLimits(0.5, 1.5, 1.0, 0.2, 0.2)
    rays = RaySpec(np.radians([-90.0, -45.0, 0.0, 45.0, 90.0]), 1.5, 0.01)
    return SearchEnv(grid, limits, rays, n_worlds, 1, (0,), 1)


def test_map_stack_pads_at_the_top_and_right_and_rejects_mixed_geometry():
    a, b = _two_boxes()
    st = MapStack((a, b, a), 3)
    assert st.n_maps == 2 and st.world_map.tolist() == [0, 1, 0]
    assert (st.rows_p, st.cols_p) == (14, 20)
    assert not st.free[0, 12:].any() and not st.free[1, :, 16:].any()  # padding: obstacles
    np.testing.assert_array_equal(st.free[1, :14, :16], ~b.grid)
    assert MapStack((a, a), 2).single and MapStack(a, 4).single
    with pytest.raises(ValueError, match="3 maps for 2 worlds"):
        MapStack((a, b, a), 2)
    with pytest.raises(ValueError, match="resolution and origin"):
        MapStack((a, GridMap(b.grid, 0.5)), 2)
    with pytest.raises(ValueError, match="resolution and origin"):
        MapStack((a, GridMap(b.grid, 1.0, (1.0, 0.0))), 2)
    xy = np.array([[[8.5, 5.5], [17.5, 5.5], [-1.0, 5.0]]] * 2)
    np.testing.assert_array_equal(st.is_free(xy, np.array([0, 1])),
                                  [[True, True, False], [False, False, False]])


def test_map_avoider_turns_away_from_a_wall_only_in_the_world_whose_map_has_it():
    a, b = _two_boxes()
    av = MapAvoider((a, b))
    xy = np.array([[[7.3, 6.0]], [[7.3, 6.0]]])  # both 0.7 m west of B's wall
    east = np.zeros((2, 1))
    clear = av.clear(xy, east)
    assert clear[0, 0] and not clear[1, 0]
    out = av.steer(xy, east)
    assert out[0, 0] == 0.0 and abs(out[1, 0]) >= math.radians(60)
    assert MapAvoider(b).clear(xy[1:], out[1:]).all()
    # a flattened subset of worlds names its worlds
    sub = av.steer(xy[1:, 0], east[1:, 0], worlds=np.array([1]))
    assert sub[0] == out[1, 0]


@pytest.mark.parametrize("name", ["random_walk", "brw"])
def test_random_walks_commit_to_headings_clear_in_their_own_map(name):
    """Facing a wall 0.7 m ahead that only world 1's map has: world 1's run heading is bent
    clear of it (on its own map), world 0 may keep any heading (nothing ahead)."""
    a, b = _two_boxes()
    env = _box_env((a, b))
    own = MapAvoider(b)
    bent = 0
    for seed in range(16):
        s = registry.make(name)
        s.reset(env, np.random.default_rng(seed))
        pose = np.array([[[7.3, 6.0, 0.0]], [[7.3, 6.0, 0.0]]])
        cov = np.stack([pad_coverage(new_coverage(g.grid)[None], 14, 20) for g in (a, b)])
        obs = SearchObs(0.0, pose, np.zeros((2, 1, 5)), np.zeros((2, 1, 5), bool),
                        np.zeros((2, 1)), cov, np.zeros((2, 0, 2)), np.ones((2, 1), bool))
        for _ in range(2):
            cmd = s.act(obs)
            assert cmd.shape == (2, 1, 2) and np.all(np.isfinite(cmd))
        assert own.clear(pose[1:, :, :2], s.heading[1:])[0, 0]
        bent += not MapAvoider(a).clear(pose[1:, :, :2], s.heading[1:])[0, 0] or \
            abs(s.heading[1, 0]) > 1.0
    assert bent  # not vacuous: some draws pointed into the wall and were bent


def test_stall_escape_picks_headings_clear_in_each_world_s_own_map():
    a, b = _two_boxes()
    env = _box_env((a, b, b), 3)
    esc = StallEscape()
    esc.reset(env, np.random.default_rng(3))
    pose = np.array([[[7.3, 6.0, 0.0]]] * 3)
    cmd = np.zeros((3, 1, 2))
    cmd[..., 0] = 1.5
    active = np.array([[True], [True], [False]])
    for _ in range(30):  # commanded forward, never moving: stalled
        out = esc.filter(pose, active, cmd)
    assert esc.escapes[0, 0] > 0 and esc.escapes[1, 0] > 0 and esc.escapes[2, 0] == 0
    for w, g in ((0, a), (1, b)):
        assert MapAvoider(g).clear(pose[w, :, :2], esc.heading[w])[0]
    assert np.all(np.isfinite(out))


def test_nav_stack_routes_each_world_on_its_own_map_with_local_cells():
    a, b = _two_boxes()
    assert isinstance(make_nav(a), NavGrid) and isinstance(make_nav((a, a), 2), NavGrid)
    nav = make_nav((a, b), 2)
    assert isinstance(nav, NavStack) and nav.n == a.rows * a.cols
    xy = np.array([[[3.5, 2.5]], [[3.5, 2.5]]])
    cell = nav.cell_index(xy)
    assert cell[0, 0] == 2 * 20 + 3 and cell[1, 0] == 2 * 16 + 3
    off = nav.cell_index(np.array([[[17.5, 2.5]], [[17.5, 2.5]]]))
    assert off[0, 0] >= 0 and off[1, 0] == -1  # x = 17.5 m is off B
    # towards (12.5, 6.5) in each map: A goes straight east, B has no way through its wall
    fields = np.full((2, 1, nav.n + 1), np.inf, dtype=np.float32)
    for w in range(2):
        nw = nav.for_world(w)
        goal = int(nw.cell_index(np.array([12.5, 6.5])))
        row = nw.fields(np.array([goal]))[0]
        fields[w, 0, : row.size] = row
    start = nav.cell_index(np.array([[[5.5, 6.5]], [[5.5, 6.5]]]))
    nd = fields[np.arange(2)[:, None], 0, nav.neighbours(start)[:, 0]][:, None]
    nc = nav.next_cell(start, nd, fields[np.arange(2)[:, None], 0, start])
    assert nav.for_world(0).centres[nc[0, 0]][0] == 6.5  # one cell east
    assert nc[1, 0] == start[1, 0]  # unreachable: stay
