"""The static world: geometry helpers, source profiles, geodesic field, segment test."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from msl_sim.scenario import load_scenario, parse_scenario
from msl_sim.world import World

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"

OPEN = "\n".join(["." * 10] * 10) + "\n"


def world_with(map_text: str = OPEN, sources=None, start=(0.5, 0.5, 0.0), **extra) -> World:
    data = {
        "name": "w",
        "world": {"resolution": extra.pop("resolution", 1.0), "map": map_text},
        "sources": sources or [{"x": 5.5, "y": 5.5}],
        "robots": {"search_agents": 1, "mdp_agent": False, "start": list(start)},
    }
    data.update(extra)
    return World(parse_scenario(data))


def one(world: World, x: float, y: float, gains=None) -> float:
    return float(world.concentration(np.array([[[x, y]]]), gains)[0, 0])


# ------------------------------------------------------------------ geometry


def test_cell_of_maps_points_to_col_row_and_off_map_to_minus_one():
    w = world_with(resolution=0.5, sources=[{"x": 2.5, "y": 2.5}])  # 5 x 5 m
    got = w.cell_of(np.array([[0.0, 0.0], [0.74, 0.26], [4.99, 4.99], [5.0, 1.0], [-0.01, 1.0],
                              [1.0, np.nan]]))
    np.testing.assert_array_equal(got, [[0, 0], [1, 0], [9, 9], [-1, -1], [-1, -1], [-1, -1]])


def test_is_free_is_false_in_obstacles_and_off_the_map():
    w = world_with("...\n.#.\n...\n", sources=[{"x": 0.5, "y": 0.5}])
    pts = np.array([[1.5, 1.5], [0.5, 1.5], [3.0, 1.0], [1.0, 1.0], [0.999, 0.999]])
    np.testing.assert_array_equal(w.is_free(pts), [False, True, False, False, True])


def test_grid_row_zero_is_south_and_world_is_immutable():
    w = world_with("#..\n...\n", sources=[{"x": 2.5, "y": 0.5}])
    assert w.grid[1, 0] and not w.grid[0, 0]
    assert (w.width, w.height) == (3.0, 2.0)
    with pytest.raises(AttributeError):
        w.resolution = 2.0
    with pytest.raises(ValueError):
        w.grid[0, 0] = True


def test_reachable_mask_excludes_enclosed_pockets():
    text = "......\n.###..\n.#.#..\n.###..\n......\n"
    w = world_with(text, sources=[{"x": 5.5, "y": 0.5}])
    assert w.free_mask[2, 2] and not w.reachable_mask[2, 2]
    assert w.reachable_mask.sum() == w.free_mask.sum() - 1


def test_beacon_max_range_is_the_map_diagonal_for_corner_beacons():
    w = world_with()
    np.testing.assert_allclose(w.beacon_xy, [[0, 0], [10, 0], [10, 10], [0, 10]])
    assert w.beacon_max_range == pytest.approx(math.hypot(10, 10))


def test_current_direction_is_a_unit_vector_ccw_from_east():
    w = world_with(current={"direction_deg": -90, "tide": "low"})
    np.testing.assert_allclose(w.current_dir, [0.0, -1.0], atol=1e-15)
    assert w.tide_speeds == {"none": 0.0, "low": 0.25, "medium": 0.5, "high": 0.75}


# ------------------------------------------------------------------ segment test


def test_segment_through_a_corner_between_two_diagonal_obstacles_is_blocked():
    # rows from the south: "...", "#..", ".#." -> obstacles (0, 1) and (1, 2) touch at (1, 2)
    w = world_with(".#.\n#..\n...\n", sources=[{"x": 2.5, "y": 0.5}], start=(0.5, 0.5, 0.0))
    assert w.grid[1, 0] and w.grid[2, 1]
    p = np.array([0.8, 2.2])  # free cell (0, 2)
    q = np.array([1.2, 1.8])  # free cell (1, 1); the segment passes exactly through (1, 2)
    assert w.is_free(p) and w.is_free(q)
    assert w.segment_blocked(p, q)
    assert not w.segment_blocked(q, np.array([1.8, 1.2]))


def test_segment_clipping_an_obstacle_corner_is_blocked():
    w = world_with("...\n.#.\n...\n", sources=[{"x": 0.5, "y": 0.5}])
    p, q = np.array([0.7, 1.5]), np.array([1.5, 0.7])  # both free; passes (1.1, 1.1)
    assert w.is_free(p) and w.is_free(q)
    assert w.segment_blocked(p, q)
    q_clear = np.array([1.5, 0.1])  # crosses x = 1 at y = 0.975, below the obstacle
    assert not w.segment_blocked(p, q_clear)


def test_segment_leaving_an_obstacle_edge_is_not_blocked_but_zero_length_never_is():
    w = world_with("...\n.#.\n...\n", sources=[{"x": 0.5, "y": 0.5}])
    p = np.array([1.5, 2.0])  # on the top edge of obstacle (1, 1), in free cell (1, 2)
    assert not w.segment_blocked(p, np.array([1.5, 2.1]))  # moving away
    assert w.segment_blocked(p, np.array([1.6, 2.0]))  # sliding along the edge touches it
    assert not w.segment_blocked(p, p)


def test_segment_blocked_is_vectorised():
    w = world_with("...\n.#.\n...\n", sources=[{"x": 0.5, "y": 0.5}])
    p = np.array([[0.5, 1.5], [0.5, 0.5], [0.5, 2.5]])
    q = np.array([[2.5, 1.5], [2.5, 0.5], [2.5, 2.5]])
    np.testing.assert_array_equal(w.segment_blocked(p, q), [True, False, False])


# ------------------------------------------------------------------ source profiles


@pytest.mark.parametrize(
    ("profile", "expected"),
    [
        ("gaussian", 2.0 * math.exp(-(2.0**2) / (2 * 2.0**2))),  # d = 2, s = 2
        ("inverse_square", 2.0 / (1.0 + (2.0 / 2.0) ** 2)),
        ("exponential", 2.0 * math.exp(-2.0 / 2.0)),
        ("geodesic", 2.0 * math.exp(-2.0 / 2.0)),  # open space, straight along a grid line
    ],
)
def test_profile_value_matches_hand_computation(profile, expected):
    w = world_with(sources=[{"x": 5.5, "y": 5.5, "intensity": 2.0, "profile": profile,
                             "spread": 2.0}])
    assert one(w, 7.5, 5.5) == pytest.approx(expected, rel=1e-12)
    assert one(w, 5.5, 5.5) == pytest.approx(2.0, rel=1e-12)  # peak = intensity


def test_geodesic_in_the_source_cell_is_exactly_euclidean():
    w = world_with(sources=[{"x": 5.3, "y": 5.6, "profile": "geodesic", "spread": 1.0}])
    p = np.array([[5.9, 5.1], [5.0, 5.99]])
    d = w.geodesic_distance(0, p)
    np.testing.assert_allclose(d, np.hypot(p[:, 0] - 5.3, p[:, 1] - 5.6), rtol=1e-12)


def test_geodesic_in_open_space_is_close_to_but_not_below_euclidean():
    w = world_with(sources=[{"x": 5.3, "y": 4.6, "profile": "geodesic"}])
    rng = np.random.default_rng(0)
    p = rng.uniform(0, 10, (5000, 2))
    ratio = w.geodesic_distance(0, p) / np.hypot(p[:, 0] - 5.3, p[:, 1] - 4.6)
    assert ratio.min() >= 1.0 - 1e-12
    far = np.hypot(p[:, 0] - 5.3, p[:, 1] - 4.6) > 3.0
    assert ratio[far].max() < 1.03  # 16-direction graph: at most 2.7 % long


def test_geodesic_around_a_wall_is_lower_than_euclidean_would_be():
    # A wall between source and query: the signal must go around it.
    text = ".....\n.###.\n.....\n"
    src = {"x": 2.5, "y": 0.5, "profile": "geodesic", "spread": 2.0}
    w_geo = world_with(text, sources=[src])
    w_euc = world_with(text, sources=[{**src, "profile": "exponential"}])
    d = float(w_geo.geodesic_distance(0, np.array([2.5, 2.5])))
    # the true shortest path hugs the wall's corners: 2·|(1.5, 0.5)| + 1 = 4.16 m
    assert 3.6 < d <= 2 * math.hypot(1.5, 0.5) + 1 + 1e-9
    assert one(w_geo, 2.5, 2.5) == pytest.approx(math.exp(-d / 2.0))
    assert one(w_geo, 2.5, 2.5) < 0.5 * one(w_euc, 2.5, 2.5)  # Euclidean: exp(-2/2)


def test_geodesic_is_zero_in_obstacles_unreachable_pockets_and_off_map():
    text = "......\n.###..\n.#.#..\n.###..\n......\n"
    w = world_with(text, sources=[{"x": 5.5, "y": 0.5, "profile": "geodesic"}])
    vals = w.concentration(np.array([[[2.5, 2.5], [1.5, 1.5], [-1.0, 0.5], [5.5, 0.5]]]))
    np.testing.assert_array_equal(vals[0, :3], [0.0, 0.0, 0.0])
    assert vals[0, 3] == pytest.approx(1.0)


def test_geodesic_does_not_leak_through_a_diagonal_pinch():
    # rows from the south: "....", ".#..", "..#." -> obstacles (1, 1) and (2, 2) meet at
    # vertex (2, 2); free cells (1, 2) and (2, 1) touch only there.
    pinch = "..#.\n.#..\n....\n"
    w = world_with(pinch, sources=[{"x": 3.5, "y": 2.5, "profile": "geodesic"}],
                   start=(0.5, 0.5, 0.0))
    q = np.array([1.5, 2.4])  # cell (1, 2), 2.0 m from the source in a straight line
    d = float(w.geodesic_distance(0, q))
    # the only way round passes below obstacle (1, 1): s -> (2, 1) -> (1, 1) -> (1, 2) -> q,
    # 2.12 + 1 + 1 + 0.64 = 4.76 m
    assert d == pytest.approx(2.1213 + 2.0 + math.hypot(0.5, 0.4), rel=0.05)


def test_geodesic_bends_around_a_single_obstacle_corner():
    # One obstacle (1, 1) in a 3 x 3 map; from (0.5, 0.5) to (2.5, 2.5) the straight line
    # (2.83 m) crosses it; the shortest path bends at corner (1, 2) or (2, 1):
    # |(0.5, 1.5)| + |(1.5, 0.5)| = 3.162 m. The interpolated detour lands in between,
    # within 5 % of the true path.
    w = world_with("...\n.#.\n...\n", sources=[{"x": 0.5, "y": 0.5, "profile": "geodesic"}])
    d = float(w.geodesic_distance(0, np.array([2.5, 2.5])))
    true = 2 * math.hypot(0.5, 1.5)
    assert 1.05 * math.hypot(2, 2) < d <= true + 1e-9
    assert d == pytest.approx(true, rel=0.05)


def test_geodesic_field_is_continuous_across_cell_borders():
    w = World(load_scenario(SCENARIO_DIR / "fig515_geodesic.yaml"))
    rng = np.random.default_rng(1)
    p = rng.uniform([0, 0], [w.width, w.height], (50000, 2))
    u = rng.normal(size=p.shape)
    q = p + 1e-4 * u / np.linalg.norm(u, axis=1, keepdims=True)
    ok = w.is_free(p) & w.is_free(q) & ~w.segment_blocked(p, q)
    for i in range(2):
        dp, dq = w.geodesic_distance(i, p[ok]), w.geodesic_distance(i, q[ok])
        assert np.max(np.abs(dp - dq)) < 1e-4 * 2.0  # Lipschitz-like, no jumps at borders


def test_intensities_add_and_gains_attenuate_per_world():
    srcs = [{"x": 2.5, "y": 2.5, "intensity": 1.0, "profile": "exponential", "spread": 1.0},
            {"x": 7.5, "y": 2.5, "intensity": 0.5, "profile": "gaussian", "spread": 2.0}]
    w = world_with(sources=srcs)
    x = np.array([4.5, 2.5])
    e1 = 1.0 * math.exp(-2.0)
    e2 = 0.5 * math.exp(-9.0 / 8.0)
    xy = np.broadcast_to(x, (2, 3, 2))  # W = 2 worlds, 3 points each
    gains = np.array([[1.0, 1.0], [0.1, 1.0]])
    c = w.concentration(xy, gains)
    assert c.shape == (2, 3)
    np.testing.assert_allclose(c[0], e1 + e2)
    np.testing.assert_allclose(c[1], 0.1 * e1 + e2)


def test_concentration_accepts_any_point_shape_and_checks_gains():
    w = world_with()
    xy = np.zeros((4, 2, 5, 2)) + 5.5
    assert w.concentration(xy).shape == (4, 2, 5)
    with pytest.raises(ValueError):
        w.concentration(xy, np.ones((3, 1)))


@pytest.mark.parametrize("name", ["fig515_geodesic", "maze_three", "walls_30x20"])
def test_shipped_geodesic_worlds_peak_at_their_sources(name):
    w = World(load_scenario(SCENARIO_DIR / f"{name}.yaml"))
    for i, prof in enumerate(w.source_profile):
        if prof != "geodesic":
            continue
        s = w.source_xy[i]
        ring = s + 0.3 * np.stack([np.cos(np.arange(8)), np.sin(np.arange(8))], axis=-1)
        assert np.all(w.profile_value(i, ring) < w.profile_value(i, s[None])[0])
