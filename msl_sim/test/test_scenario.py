"""Scenario loading, defaults and every kind of rejection (msl_sim.scenario, msl-scenario)."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from msl_sim.errors import EXIT_INVALID_INPUT, ScenarioError
from msl_sim.scenario import (
    find_scenario,
    list_scenarios,
    load_scenario,
    parse_scenario,
    spread_poses,
)
from msl_sim.scenario_cli import main as cli_main

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"
SHIPPED = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))

# 10 x 6 m, a wall with a gap; north row first.
MAP = """\
##########
#....#...#
#....#...#
#........#
#....#...#
##########
"""


def base() -> dict:
    """A small valid scenario as the YAML loader would return it."""
    return {
        "name": "t",
        "world": {"resolution": 1.0, "map": MAP},
        "sources": [{"x": 7.5, "y": 3.5, "intensity": 1.0, "profile": "gaussian", "spread": 2.0}],
        "robots": {"search_agents": 1, "mdp_agent": True, "start": [2.5, 2.5, 0.0]},
    }


def reject(data: dict) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data, "x.yaml")
    return info.value


def with_(path: str, value, data: dict | None = None) -> dict:
    """Copy of ``data`` (default base()) with a dotted path set (``sources.0.spread``)."""
    d = copy.deepcopy(data if data is not None else base())
    keys = path.split(".")
    cur = d
    for k in keys[:-1]:
        k2 = int(k) if k.isdigit() else k
        if isinstance(k2, str) and k2 not in cur:
            cur[k2] = {}
        cur = cur[k2]
    last = keys[-1]
    cur[int(last) if last.isdigit() else last] = value
    return d


# ------------------------------------------------------------------ valid input and defaults


def test_minimal_scenario_gets_design_defaults():
    scn = parse_scenario({"name": "m", "world": {"map": "...\n...\n...\n"}, "sources": [
        {"x": 0.5, "y": 0.5}]})
    assert scn.seed == 0
    assert scn.world.resolution == 1.0
    assert scn.sources[0].intensity == 1.0
    assert scn.sources[0].profile == "gaussian"
    assert scn.sources[0].spread == 3.0
    assert scn.beacons.positions == ((0, 0), (3, 0), (3, 3), (0, 3))
    assert scn.beacons.model == "range" and scn.beacons.noise_std == 0.2
    assert scn.beacons.outlier_prob == 0.0 and scn.beacons.miss_prob == 0.0
    assert scn.current.tide == "none" and scn.current.direction_deg == 0.0
    assert scn.robots.search_agents == 2 and scn.robots.mdp_agent is True
    assert scn.robots.start == (1.5, 1.5, 0.0)  # centre of the map
    assert scn.robots.thrust1 == 0.5 and scn.robots.thrust2 == 1.5
    assert scn.robots.turn_step == 0.1 and scn.robots.radius == 0.2
    assert scn.robots.odom_noise == (0.05, 0.02)
    assert scn.sensors.ray_angles_deg == (-90, -45, 0, 45, 90)
    assert scn.sensors.ray_length == 1.5 and scn.sensors.noise_std == 0.01
    m = scn.mission
    assert (m.dt, m.max_time, m.confirm_radius, m.attenuation, m.coverage_goal) == (
        0.1, 600.0, 1.0, 0.1, 0.95)
    assert (m.lockstep_timeout, m.lost_after) == (2.0, 10)


def test_grid_row_zero_is_the_southern_most_line():
    d = with_("world.map", "#..\n...\n")
    d["sources"] = [{"x": 2.5, "y": 1.5}]
    d["robots"]["start"] = [0.5, 0.5, 0.0]
    scn = parse_scenario(d)
    grid = scn.world.grid
    assert grid.shape == (2, 3)
    assert grid[1, 0] and not grid[0, 0]  # first text line = top row = row 1
    assert not grid.flags.writeable


def test_robot_names_are_agents_then_mdp_agent():
    scn = parse_scenario(with_("robots.search_agents", 3))
    assert scn.robot_names() == ["agent_0", "agent_1", "agent_2", "mdp_agent"]
    scn = parse_scenario(with_("robots.mdp_agent", False))
    assert scn.robot_names() == ["agent_0"]


def test_shared_start_is_spread_on_free_cells_two_radii_apart():
    scn = parse_scenario(with_("robots.search_agents", 4))
    poses = scn.start_poses()
    assert poses.shape == (5, 3)
    assert tuple(poses[0]) == (2.5, 2.5, 0.0)
    d = np.hypot(*(poses[:, None, :2] - poses[None, :, :2]).transpose(2, 0, 1))
    assert np.all(d[~np.eye(5, dtype=bool)] >= 2 * scn.robots.radius)
    grid = scn.world.grid
    assert not np.any(grid[poses[:, 1].astype(int), poses[:, 0].astype(int)])
    np.testing.assert_array_equal(poses, scn.start_poses())  # deterministic


def test_spread_fails_when_region_is_too_small():
    grid = np.array([[True, False, True]])
    with pytest.raises(ValueError):
        spread_poses(grid, 1.0, (1.5, 0.5, 0.0), 2, 0.4)


def test_explicit_starts_are_used_in_robot_order():
    d = with_("robots.starts", [[2.5, 2.5, 0.0], [3.5, 1.5, 1.0]])
    del d["robots"]["start"]
    scn = parse_scenario(d)
    np.testing.assert_array_equal(scn.start_poses(), [[2.5, 2.5, 0.0], [3.5, 1.5, 1.0]])


def test_summary_names_size_sources_beacons_robots_model_tide():
    s = parse_scenario(base()).summary()
    for part in ("t:", "10x6 cells", "1 sources", "4 beacons", "range", "2 robots", "tide none"):
        assert part in s


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_scenario_validates(name):
    scn = load_scenario(SCENARIO_DIR / f"{name}.yaml")
    assert scn.name == name
    assert scn.world.rows <= 40 and scn.world.cols <= 60


def test_all_required_scenarios_are_shipped():
    required = {"fig515_geodesic", "open_two_gaussian", "walls_30x20", "tide_world",
                "maze_three", "default_mission"}
    assert required <= set(SHIPPED)
    assert required <= set(list_scenarios())


def test_find_scenario_resolves_names_and_paths(tmp_path):
    assert find_scenario("walls_30x20").name == "walls_30x20.yaml"
    assert find_scenario("walls_30x20.yaml").name == "walls_30x20.yaml"
    f = tmp_path / "mine.yaml"
    f.write_text(yaml.safe_dump(base()))
    assert find_scenario(str(f)) == f
    with pytest.raises(ScenarioError) as info:
        find_scenario("no_such_world")
    assert info.value.field == "file"


def test_walls_30x20_has_four_corner_beacons_and_range_model():
    scn = load_scenario(SCENARIO_DIR / "walls_30x20.yaml")
    assert (scn.world.cols, scn.world.rows) == (30, 20)
    assert scn.beacons.positions == ((0, 0), (30, 0), (30, 20), (0, 20))
    assert scn.beacons.model == "range"


# ------------------------------------------------------------------ rejections, one per kind


@pytest.mark.parametrize(
    ("data", "field"),
    [
        (with_("colour", "red"), "colour"),
        (with_("world.resolutoin", 1.0), "world.resolutoin"),
        (with_("sources.0.strength", 1.0), "sources[0].strength"),
        (with_("robots.speed", 1.0), "robots.speed"),
        (with_("mission.foo", 1), "mission.foo"),
    ],
)
def test_unknown_key_is_rejected_at_any_level(data, field):
    err = reject(data)
    assert err.field == field
    assert "unknown key" in err.message


def test_unknown_key_suggests_the_close_match():
    assert "did you mean 'resolution'" in reject(with_("world.resolutoin", 1.0)).message


@pytest.mark.parametrize(
    ("path", "value", "field"),
    [
        ("world.resolution", True, "world.resolution"),  # bool is not a number
        ("world.resolution", "1.0", "world.resolution"),
        ("sources.0.x", None, "sources[0].x"),
        ("seed", 1.5, "seed"),
        ("seed", True, "seed"),
        ("robots.search_agents", 2.0, "robots.search_agents"),
        ("robots.mdp_agent", "yes", "robots.mdp_agent"),
        ("robots.start", [2.5, False, 0.0], "robots.start[1]"),
        ("world.map", ["#..", "..."], "world.map"),
        ("sources", {"x": 1}, "sources"),
        ("mission", [1, 2], "mission"),
        ("name", 5, "name"),
    ],
)
def test_wrong_type_is_rejected(path, value, field):
    err = reject(with_(path, value))
    assert err.field == field


def test_ragged_map_is_rejected():
    err = reject(with_("world.map", "####\n#..\n####\n"))
    assert err.field == "world.map" and "ragged" in err.message


@pytest.mark.parametrize("text", ["", "\n\n", "   \n"])
def test_empty_map_is_rejected(text):
    err = reject(with_("world.map", text))
    assert err.field == "world.map" and "empty" in err.message


def test_unknown_map_character_is_rejected_with_its_position():
    err = reject(with_("world.map", "....\n..x.\n....\n"))
    assert err.field == "world.map"
    assert "'x'" in err.message and "line 2, column 3" in err.message


def test_source_in_obstacle_is_rejected():
    err = reject(with_("sources.0.x", 5.5))  # column 5 is the wall (y = 3.5 is row 3)
    assert err.field == "sources[0]" and "obstacle" in err.message


def test_source_outside_map_is_rejected():
    err = reject(with_("sources.0.y", 6.0))  # the map covers y in [0, 6)
    assert err.field == "sources[0]" and "outside the map" in err.message


def test_start_in_obstacle_is_rejected():
    err = reject(with_("robots.start", [0.5, 0.5, 0.0]))
    assert err.field == "robots.start" and "obstacle" in err.message


def test_start_outside_map_is_rejected():
    err = reject(with_("robots.start", [-1.0, 2.5, 0.0]))
    assert err.field == "robots.start" and "outside the map" in err.message


def test_unreachable_source_is_rejected_on_the_start_naming_the_source():
    closed = "##########\n#....#...#\n#....#...#\n#....#...#\n#....#...#\n##########\n"
    err = reject(with_("world.map", closed))
    assert err.field == "robots.start"
    assert "sources[0]" in err.message and "not reachable" in err.message


def test_diagonal_gap_does_not_connect_regions():
    d = base()
    d["sources"] = [{"x": 1.5, "y": 0.5}]
    d["robots"] = {"search_agents": 1, "mdp_agent": False, "start": [0.5, 1.5, 0.0]}
    d["world"]["map"] = "..\n#.\n"  # start (0, 1) and source (1, 0) joined through (1, 1)
    parse_scenario(d)
    d["world"]["map"] = ".#\n#.\n"  # they touch only at a corner: 4-connectivity separates them
    err = reject(d)
    assert err.field == "robots.start" and "sources[0]" in err.message


def test_default_start_in_obstacle_asks_for_robots_start():
    d = base()
    del d["robots"]["start"]
    d["world"]["map"] = "#####\n#.#.#\n#####\n"  # centre (2.5, 1.5) is a wall
    d["sources"] = [{"x": 1.5, "y": 1.5}]
    err = reject(d)
    assert err.field == "robots.start" and "robots.start" in err.message


@pytest.mark.parametrize(
    ("path", "value", "field"),
    [
        ("world.resolution", 0.0, "world.resolution"),
        ("world.resolution", -1.0, "world.resolution"),
        ("sources.0.spread", 0, "sources[0].spread"),
        ("sources.0.intensity", -0.5, "sources[0].intensity"),
        ("mission.dt", 0.0, "mission.dt"),
        ("mission.max_time", -1, "mission.max_time"),
        ("mission.confirm_radius", 0, "mission.confirm_radius"),
        ("mission.lockstep_timeout", 0, "mission.lockstep_timeout"),
        ("mission.lost_after", 0, "mission.lost_after"),
        ("robots.thrust1", 0, "robots.thrust1"),
        ("robots.turn_step", -0.1, "robots.turn_step"),
        ("robots.radius", 0, "robots.radius"),
        ("sensors.ray_length", 0, "sensors.ray_length"),
    ],
)
def test_non_positive_value_is_rejected(path, value, field):
    err = reject(with_(path, value))
    assert err.field == field
    assert "> 0" in err.message or ">= 1" in err.message


@pytest.mark.parametrize(
    ("path", "value", "field"),
    [
        ("beacons.noise_std", -0.1, "beacons.noise_std"),
        ("beacons.outlier_prob", 1.5, "beacons.outlier_prob"),
        ("beacons.miss_prob", -0.01, "beacons.miss_prob"),
        ("mission.attenuation", 2.0, "mission.attenuation"),
        ("mission.coverage_goal", 1.2, "mission.coverage_goal"),
        ("robots.odom_noise", [0.1, -0.1], "robots.odom_noise[1]"),
        ("robots.odom_noise", [0.1], "robots.odom_noise"),
        ("seed", -1, "seed"),
        ("beacons.reference", 4, "beacons.reference"),
    ],
)
def test_out_of_range_value_is_rejected(path, value, field):
    assert reject(with_(path, value)).field == field


@pytest.mark.parametrize("positions", [[], [[0, 0]], [[0, 0], [10, 0]]])
def test_fewer_than_three_beacons_is_rejected(positions):
    err = reject(with_("beacons.positions", positions))
    assert err.field == "beacons.positions" and "three" in err.message


def test_duplicate_beacon_is_rejected():
    err = reject(with_("beacons.positions", [[0, 0], [10, 0], [0, 0]]))
    assert err.field == "beacons.positions[2]"


@pytest.mark.parametrize(
    ("path", "value", "field", "word"),
    [
        ("sources.0.profile", "cauchy", "sources[0].profile", "profile"),
        ("current.tide", "spring", "current.tide", "tide"),
        ("beacons.model", "sonar", "beacons.model", "model"),
    ],
)
def test_unknown_profile_tide_or_model_is_rejected(path, value, field, word):
    err = reject(with_(path, value))
    assert err.field == field and word in err.message and "expected one of" in err.message


@pytest.mark.parametrize(
    ("path", "value", "field"),
    [
        ("world.resolution", math.nan, "world.resolution"),
        ("sources.0.x", math.inf, "sources[0].x"),
        ("current.direction_deg", -math.inf, "current.direction_deg"),
        ("robots.start", [2.5, math.nan, 0.0], "robots.start[1]"),
        ("beacons.positions", [[0, 0], [10, 0], [10, math.inf]], "beacons.positions[2][1]"),
        ("sensors.ray_angles_deg", [0.0, math.nan], "sensors.ray_angles_deg[1]"),
    ],
)
def test_nan_or_infinity_anywhere_is_rejected(path, value, field):
    err = reject(with_(path, value))
    assert err.field == field and "finite" in err.message


def test_nan_in_yaml_file_is_rejected(tmp_path):
    f = tmp_path / "nan.yaml"
    f.write_text(yaml.safe_dump(base()).replace("spread: 2.0", "spread: .nan"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    assert info.value.field == "sources[0].spread" and info.value.origin == str(f)


def test_no_sources_is_rejected():
    assert reject(with_("sources", [])).field == "sources"
    d = base()
    del d["sources"]
    assert reject(d).field == "sources"


def test_missing_name_or_map_is_rejected():
    d = base()
    del d["name"]
    assert reject(d).field == "name"
    d = base()
    del d["world"]["map"]
    assert reject(d).field == "world.map"


def test_starts_with_wrong_count_or_colliding_robots_are_rejected():
    d = base()
    del d["robots"]["start"]
    d["robots"]["starts"] = [[2.5, 2.5, 0.0]]
    assert reject(d).field == "robots.starts"
    d["robots"]["starts"] = [[2.5, 2.5, 0.0], [2.6, 2.5, 0.0]]
    assert reject(d).field == "robots.starts[1]"
    d["robots"]["start"] = [2.5, 2.5, 0.0]
    assert reject(d).field == "robots.starts"  # start and starts together


def test_empty_team_is_rejected():
    d = with_("robots.search_agents", 0)
    d["robots"]["mdp_agent"] = False
    assert reject(d).field == "robots.search_agents"


def test_non_mapping_document_is_rejected():
    assert reject(["a", "b"]).field == "(root)"  # type: ignore[arg-type]


def test_invalid_yaml_and_missing_file_name_the_file(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("name: [unclosed\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    assert info.value.field == "file" and "invalid YAML" in info.value.message
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path / "missing.yaml")
    assert info.value.field == "file"


def test_scenarios_are_frozen():
    scn = parse_scenario(base())
    with pytest.raises(AttributeError):
        scn.seed = 3  # type: ignore[misc]


# ------------------------------------------------------------------ msl-scenario check


def test_cli_check_prints_one_summary_per_valid_file(capsys):
    assert cli_main(["check", "walls_30x20", str(SCENARIO_DIR / "maze_three.yaml")]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 2
    assert out[0].startswith("walls_30x20: OK walls_30x20: 30x20 cells")


def test_cli_check_reports_the_error_and_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(with_("sources.0.spread", -1.0)))
    assert cli_main(["check", "walls_30x20", str(bad)]) == EXIT_INVALID_INPUT
    cap = capsys.readouterr()
    assert cap.err.strip() == f"{bad}: sources[0].spread: must be > 0, got -1.0"
    assert "walls_30x20: OK" in cap.out
