"""BatchSim over worlds whose maps differ (multi-map mode) and its WorldStack."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from msl_sim.batch import BatchSim
from msl_sim.scenario import Scenario, parse_scenario
from msl_sim.scenario.generate import generate_scenario
from msl_sim.world import World
from msl_sim.world_stack import WorldStack


def team(scn: Scenario, n_search: int = 2) -> Scenario:
    """The scenario with ``n_search`` search agents (like benchmark.runner.with_team)."""
    return replace(scn, robots=replace(scn.robots, search_agents=n_search, starts=None))


def noiseless(scn: Scenario) -> Scenario:
    """The scenario with every odometry, sensor and beacon noise set to zero."""
    return replace(
        scn,
        robots=replace(scn.robots, odom_noise=(0.0, 0.0)),
        sensors=replace(scn.sensors, noise_std=0.0),
        beacons=replace(scn.beacons, noise_std=0.0, outlier_prob=0.0, miss_prob=0.0),
    )


@pytest.fixture(scope="module")
def rooms() -> list[World]:
    """Noise-free generated rooms worlds 0..2 with 2 search agents (+ the MDP agent):
    different map shapes, 3 / 4 / 2 sources, geodesic plumes among them."""
    return [World(noiseless(team(generate_scenario("rooms", s)))) for s in range(3)]


def random_cmds(rng: np.random.Generator, n_ticks: int, W: int, R: int) -> np.ndarray:
    """(n_ticks, W, R, 2) commands that turn a lot and drive into walls."""
    v = rng.uniform(-0.5, 2.0, (n_ticks, W, R))
    om = rng.uniform(-1.5, 1.5, (n_ticks, W, R))
    return np.stack([v, om], axis=-1)


def small_world(map_text: str, sources, beacons: dict, resolution: float = 1.0,
                starts=((1.5, 1.5, 0.0), (2.5, 2.5, 0.0))) -> World:
    """A noise-free hand-made world with two search agents."""
    data = {
        "name": "m",
        "world": {"map": map_text, "resolution": resolution},
        "sources": [dict(s) for s in sources],
        "beacons": {"noise_std": 0.0, **beacons},
        "robots": {"search_agents": 2, "mdp_agent": False,
                   "starts": [list(p) for p in starts], "odom_noise": [0.0, 0.0]},
        "sensors": {"noise_std": 0.0},
        "mission": {"dt": 0.1},
    }
    return World(parse_scenario(data))


# ------------------------------------------------------------------ motion and sensing


def test_multi_map_batch_moves_every_world_exactly_like_its_own_single_world_batch(rooms):
    A, B, _ = rooms
    worlds = [A, B, A]
    multi = BatchSim(worlds, 3, None, np.random.default_rng(0))
    singles = [BatchSim(wd, 1, None, np.random.default_rng(0)) for wd in worlds]
    assert multi.multi and multi.world is A and multi.worlds == (A, B, A)
    cmds = random_cmds(np.random.default_rng(1), 300, 3, multi.n_robots)
    n_aborted = 0
    for c in cmds:
        res = multi.step(c)
        g = multi.sense_gradient()
        for w, s in enumerate(singles):
            rs = s.step(c[w])
            gs = s.sense_gradient()
            np.testing.assert_array_equal(res.moved[w], rs.moved[0])
            np.testing.assert_array_equal(res.odom_delta[w], rs.odom_delta[0])
            np.testing.assert_array_equal(g.concentration[w], gs.concentration[0])
            np.testing.assert_array_equal(g.obstacle[w], gs.obstacle[0])
            np.testing.assert_array_equal(g.center[w], gs.center[0])
        n_aborted += int(np.count_nonzero(~res.moved))
    for w, s in enumerate(singles):
        np.testing.assert_array_equal(multi.pose[w], s.pose[0])
        np.testing.assert_array_equal(multi.odom[w], s.odom[0])
    assert n_aborted > 50  # the walls were hit: the per-world maps mattered


def test_multi_map_start_poses_are_each_worlds_own(rooms):
    A, B, C = rooms
    sim = BatchSim([C, A, B], 3, None, np.random.default_rng(0))
    for w, wd in enumerate(sim.worlds):
        np.testing.assert_array_equal(sim.pose[w], wd.start_poses(sim.n_robots))
    assert C.rows < A.rows and C.cols < A.cols
    far = np.array([[A.width - 0.5, A.height - 0.5, 0.0]] * sim.n_robots)
    with pytest.raises(ValueError, match="free cell"):
        sim.reset(far)  # off world C's map: in its padding


def test_a_sequence_of_one_repeated_world_runs_bit_identically_to_that_world():
    wd = World(team(generate_scenario("rooms", 0)))  # with its noise
    a = BatchSim(wd, 4, None, np.random.default_rng(7))
    b = BatchSim([wd] * 4, 4, None, np.random.default_rng(7))
    assert not b.multi and b.worlds == (wd,) * 4
    assert b.stack.grids.shape == (1, wd.rows, wd.cols) and not b.stack.map_index.any()
    for c in random_cmds(np.random.default_rng(2), 50, 4, a.n_robots):
        a.step(c)
        b.step(c)
        ga, gb = a.sense_gradient(), b.sense_gradient()
        np.testing.assert_array_equal(ga.concentration, gb.concentration)
        np.testing.assert_array_equal(a.sense_beacons(), b.sense_beacons())
    np.testing.assert_array_equal(a.pose, b.pose)
    np.testing.assert_array_equal(a.odom, b.odom)


def test_noisy_multi_map_runs_are_reproducible_for_a_seed():
    worlds = [World(team(generate_scenario("rooms", s))) for s in (0, 1)]
    runs = []
    for _ in range(2):
        sim = BatchSim(worlds * 2, 4, None, np.random.default_rng(3))
        out = []
        for c in random_cmds(np.random.default_rng(4), 30, 4, sim.n_robots):
            sim.step(c)
            out.append(sim.sense_gradient().center)
            out.append(sim.sense_beacons())
        runs.append((sim.pose.copy(), out))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    for x, y in zip(runs[0][1], runs[1][1], strict=True):
        np.testing.assert_array_equal(x, y)


# ------------------------------------------------------------------ map queries


def test_stack_pads_maps_with_obstacles_at_the_top_and_right(rooms):
    A, B, C = rooms
    st = WorldStack([A, B, A, C])
    rows_p, cols_p = max(A.rows, B.rows, C.rows), max(A.cols, B.cols, C.cols)
    assert st.grids.shape == (3, rows_p, cols_p)
    np.testing.assert_array_equal(st.map_index, [0, 1, 0, 2])
    for m, wd in ((0, A), (1, B), (2, C)):
        np.testing.assert_array_equal(st.grids[m, : wd.rows, : wd.cols], wd.grid)
        assert st.grids[m, wd.rows :].all() and st.grids[m, :, wd.cols :].all()


def test_stack_is_free_and_segments_equal_each_worlds_own_on_its_map_and_block_elsewhere(rooms):
    st = WorldStack(rooms)
    rng = np.random.default_rng(5)
    span = np.array([st.width_p, st.height_p])
    p = rng.uniform(-0.05, 1.05, (3, 4000, 2)) * span
    q = p + rng.normal(0.0, 1.5, p.shape)
    free = st.is_free(p)
    blocked = st.segment_blocked(p, q)
    cells = st.cell_of(p)
    for w, wd in enumerate(rooms):
        on = wd.on_map(p[w])
        np.testing.assert_array_equal(free[w], wd.is_free(p[w]))
        np.testing.assert_array_equal(cells[w][on], wd.cell_of(p[w])[on])
        both = on & wd.on_map(q[w])
        np.testing.assert_array_equal(blocked[w][both], wd.segment_blocked(p[w], q[w])[both])
        in_pad = (p[w] < span).all(axis=-1) & (p[w] >= 0).all(axis=-1) & ~on
        assert in_pad.any() and not free[w][in_pad].any()
        # leaving the own map into the padding is blocked
        q_pad = (q[w] < span).all(-1) & (q[w] > 0).all(-1)
        leave = on & wd.is_free(p[w]) & ~wd.on_map(q[w]) & q_pad
        assert leave.any() and blocked[w][leave].all()


def test_cell_of_with_a_non_power_of_two_resolution_matches_each_world():
    # 0.7 m cells: x / res rounds. Below 5 * 0.7 m, x / 0.7 can round up to 5 (World keeps
    # the last column); at exactly 3 * 0.7 m or 6 * 0.7 m it can round down (World: off the map)
    starts = ((0.35, 0.35, 0.0), (1.05, 0.35, 0.0))
    src = [{"x": 0.5, "y": 0.5}]
    a = small_world("\n".join(["." * 5] * 3) + "\n", src, {}, 0.7, starts)
    b = small_world("\n".join(["." * 6] * 5) + "\n", src, {}, 0.7, starts)
    st = WorldStack([a, b])
    edges = [e for wd in (a, b) for e in (wd.width, wd.height)]
    xs = np.concatenate([np.linspace(0, 4.2, 4001), edges, np.nextafter(edges, 0)])
    pts = np.stack([np.stack([xs, np.full_like(xs, 0.5)], -1)] * 2)
    ys = np.stack([np.stack([np.full_like(xs, 0.1), xs], -1)] * 2)
    for pt in (pts, ys):
        cells = st.cell_of(pt)
        for w, wd in enumerate((a, b)):
            on = wd.on_map(pt[w])
            np.testing.assert_array_equal(cells[w][on], wd.cell_of(pt[w])[on])
            np.testing.assert_array_equal(st.is_free(pt)[w], wd.is_free(pt[w]))


# ------------------------------------------------------------------ sources


def test_concentration_of_every_world_equals_its_worlds_own_including_geodesic(rooms):
    A, B, C = rooms
    worlds = [A, B, C, B]
    assert "geodesic" in B.source_profile
    st = WorldStack(worlds)
    rng = np.random.default_rng(6)
    pts = rng.uniform(-2.0, 1.05 * max(wd.width for wd in worlds), (4, 30, 7, 2))
    gains = np.where(rng.random((4, st.s_max)) < 0.5, 0.25, 1.0)
    got = st.concentration(pts, gains)
    assert got.shape == (4, 30, 7)
    for w, wd in enumerate(worlds):
        n = wd.n_sources
        want = wd.concentration(pts[w : w + 1], gains[w : w + 1, :n])[0]
        np.testing.assert_array_equal(got[w], want)
    for i in range(st.s_max):
        geo = np.array([i < wd.n_sources and wd.source_profile[i] == "geodesic" for wd in worlds])
        if geo.any():
            d = st.geodesic_distance(i, pts)
            for w in np.flatnonzero(geo):
                np.testing.assert_array_equal(d[w], worlds[w].geodesic_distance(i, pts[w]))


def test_padded_source_slots_add_nothing_and_never_confirm(rooms):
    A, B, C = rooms  # 3, 4 and 2 sources
    sim = BatchSim([C, B], 2, None, np.random.default_rng(0))
    assert sim.gains.shape == sim.confirmed.shape == (2, 4)
    np.testing.assert_array_equal(sim.source_mask, [[1, 1, 0, 0], [1, 1, 1, 1]])
    pts = np.random.default_rng(0).uniform(0, 30, (2, 50, 2))
    g1 = sim.stack.concentration(pts, np.array([[1, 1, 5, 9], [1, 1, 1, 1.0]]))
    g2 = sim.stack.concentration(pts, np.array([[1, 1, 0, 0], [1, 1, 1, 1.0]]))
    np.testing.assert_array_equal(g1, g2)
    # the padded slots' placeholder position (0, 0) and B's extra sources do not confirm in C
    for xy in [(0.0, 0.0), *B.source_xy[C.n_sources :]]:
        if np.min(np.hypot(*(C.source_xy - xy).T)) > C.scenario.mission.confirm_radius:
            assert sim.confirm(0, np.array(xy)) == -1
    for i, xy in enumerate(C.source_xy):
        assert sim.confirm(0, xy) == i
    assert sim.confirm(0, C.source_xy[0]) == -1  # already confirmed
    assert sim.confirmed[0].tolist() == [True, True, False, False]
    assert not sim.confirmed[1].any()


def test_confirm_uses_the_worlds_own_sources_radius_and_attenuation(rooms):
    A, B, _ = rooms
    B2 = World(replace(B.scenario, mission=replace(B.scenario.mission, attenuation=0.5,
                                                     confirm_radius=0.2)))
    sim = BatchSim([A, B2, B], 3, None, np.random.default_rng(0))
    xy = B.source_xy[3]
    if np.min(np.hypot(*(A.source_xy - xy).T)) > A.scenario.mission.confirm_radius:
        assert sim.confirm(0, xy) == -1
    assert sim.confirm(1, xy + np.array([0.3, 0.0])) == -1  # outside B2's 0.2 m radius
    assert sim.confirm(2, xy + np.array([0.3, 0.0])) == 3  # inside B's own radius
    assert sim.gains[2, 3] == B.scenario.mission.attenuation
    assert sim.confirm(1, xy + np.array([0.1, 0.0])) == 3
    assert sim.gains[1, 3] == 0.5
    assert not sim.confirmed[0].any()


# ------------------------------------------------------------------ beacons and current


def test_sense_beacons_pads_missing_beacon_slots_with_nan_and_matches_each_world():
    m = "\n".join(["." * 10] * 8) + "\n"
    src = [{"x": 8.5, "y": 6.5}]
    a = small_world(m, src, {"positions": [[0, 0], [10, 0], [5, 8]]})
    b = small_world(m[:-12] + "\n", src, {"positions": [[0, 0], [10, 0], [10, 7], [0, 7]]})
    sim = BatchSim([a, b, a], 3, None, np.random.default_rng(0))
    singles = [BatchSim(wd, 1, None, np.random.default_rng(0)) for wd in (a, b, a)]
    z = sim.sense_beacons()
    assert z.shape == (3, 2, 4)
    assert np.isnan(z[[0, 2], :, 3]).all() and not np.isnan(z[:, :, :3]).any()
    assert not np.isnan(z[1]).any()
    for w, s in enumerate(singles):
        n = s.world.beacon_xy.shape[0]
        np.testing.assert_array_equal(z[w, :, :n], s.sense_beacons()[0])


def test_tdoa_beacons_use_each_worlds_reference_and_noise():
    m = "\n".join(["." * 10] * 8) + "\n"
    src = [{"x": 8.5, "y": 6.5}]
    pos = [[0, 0], [10, 0], [10, 8], [0, 8]]
    a = small_world(m, src, {"positions": pos[:3], "model": "tdoa", "reference": 0})
    b = small_world(m, src, {"positions": pos, "model": "tdoa", "reference": 2,
                             "noise_std": 0.1, "outlier_prob": 0.2, "miss_prob": 0.1})
    sim = BatchSim([a, b], 2, None, np.random.default_rng(0))
    z = np.stack([sim.sense_beacons() for _ in range(300)])  # (T, W, R, B)
    assert z.shape == (300, 2, 2, 4)
    assert np.isnan(z[:, 0, :, 3]).all()
    d = np.hypot(*(sim.pose[0, :, None, :2] - np.array(pos[:3], float)).transpose(2, 0, 1))
    np.testing.assert_allclose(z[:, 0, :, :3], np.broadcast_to(d - d[:, :1], (300, 2, 3)),
                               atol=1e-12)  # world a: noise-free, reference 0
    zb = z[:, 1]
    ok = ~np.isnan(zb[..., 2])
    assert np.all(zb[..., 2][ok] == 0.0)  # world b: its reference is beacon 2
    assert 0.05 < np.mean(np.isnan(zb[..., 0])) < 0.35  # its own misses (own or reference)
    db = np.hypot(*(sim.pose[1, :, None, :2] - np.array(pos, float)).transpose(2, 0, 1))
    err = (zb - (db - db[:, 2:3]))[..., [0, 1, 3]]
    err = err[np.isfinite(err)]
    assert 0.1 < np.mean(np.abs(err) > 0.5) < 0.3  # its own outliers
    # and NaN patterns: a missed reference ping blanks the whole reading of that robot
    assert np.all(np.isnan(zb[~ok]))


def test_current_and_tide_are_per_world():
    rivers = [World(team(generate_scenario("river", s))) for s in (1, 2, 5, 0)]
    tides = [wd.tide for wd in rivers]
    assert tides == ["medium", "low", "low", "random"]
    sim = BatchSim(rivers, 4, None, np.random.default_rng(0))
    for _ in range(20):
        cur = sim.current
        assert cur.shape == (4, 2)
        for w, wd in enumerate(rivers[:3]):
            np.testing.assert_allclose(cur[w], wd.tide_speeds[wd.tide] * wd.current_dir)
        speed = np.hypot(*cur[3])
        assert np.isclose(speed, [0.0, 0.25, 0.5, 0.75]).any()
        np.testing.assert_allclose(cur[3], speed * rivers[3].current_dir)
        res = sim.step(np.zeros((sim.n_robots, 2)))
        np.testing.assert_array_equal(res.current, cur)


# ------------------------------------------------------------------ construction


@pytest.mark.parametrize(
    ("field", "change"),
    [
        ("dt", lambda s: replace(s, mission=replace(s.mission, dt=0.1))),
        ("radius", lambda s: replace(s, robots=replace(s.robots, radius=0.3))),
        ("thrust1", lambda s: replace(s, robots=replace(s.robots, thrust1=0.4))),
        ("ray_length", lambda s: replace(s, sensors=replace(s.sensors, ray_length=2.0))),
        ("ray_angles", lambda s: replace(s, sensors=replace(s.sensors, ray_angles_deg=(0.0,)))),
        ("sensors.noise_std", lambda s: replace(s, sensors=replace(s.sensors, noise_std=0.5))),
        ("robots.odom_noise", lambda s: replace(s, robots=replace(s.robots, odom_noise=(0.1, 0)))),
        ("beacons.model", lambda s: replace(s, beacons=replace(s.beacons, model="tdoa"))),
    ],
)
def test_worlds_that_differ_in_a_shared_parameter_are_refused_by_name(rooms, field, change):
    other = World(change(rooms[1].scenario))
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        BatchSim([rooms[0], other], 2, None, np.random.default_rng(0))


def test_worlds_of_different_resolutions_are_refused_by_name():
    m = "\n".join(["." * 10] * 8) + "\n"
    src = [{"x": 3.5, "y": 3.5}]
    a = small_world(m, src, {})
    b = small_world(m, src, {}, 0.5)
    with pytest.raises(ValueError, match="resolution"):
        BatchSim([a, b], 2, None, np.random.default_rng(0))


def test_robot_counts_must_agree_unless_n_robots_is_given(rooms):
    A, B, _ = rooms
    B3 = World(team(B.scenario, 3))
    with pytest.raises(ValueError, match="robot counts"):
        BatchSim([A, B3], 2)
    sim = BatchSim([A, B3], 2, 3, np.random.default_rng(0))
    assert sim.pose.shape == (2, 3, 3)
    with pytest.raises(ValueError, match="2 worlds for n_worlds = 3"):
        BatchSim([A, B3], 3, 3)
    assert BatchSim([A, B], None, None, np.random.default_rng(0)).n_worlds == 2
