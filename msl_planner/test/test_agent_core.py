"""Unit tests of the MDP agent's driving (msl_planner.agent_core), no ROS graph.

A kinematic simulation of the simulator's rules (no field): these tests turn the
sensor check off (``verify=False``); tests/test_mdp_agent_verify.py and
test_agent_verify.py check it with the simulator's field.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from msl_planner.agent_core import (
    AgentConfig,
    MdpAgentCore,
    Target,
    TargetQueue,
    check_report,
    twist_towards,
)
from msl_planner.errors import ParameterError
from msl_planner.mdp import parse_ascii_grid
from msl_planner.targets import OfferResult, Outcome
from msl_runtime import params as P
from msl_runtime.grid import GridMap

CONFIG = Path(__file__).resolve().parents[1] / "config" / "mdp_agent.yaml"

# 12 x 8 m, 1 m cells; a wall splits the room, open only at the northern end.
WALL_WORLD = """
............
.....#......
.....#......
.....#......
.....#......
.....#......
.....#......
.....#......
"""


def _grid(text: str = WALL_WORLD, res: float = 1.0) -> GridMap:
    return GridMap(parse_ascii_grid(text)["occupied"], res)


def _drive(core: MdpAgentCore, grid: GridMap, pose: tuple[float, float, float], ticks: int,
           dt: float = 0.1):
    """Unicycle simulation like the simulator's: a translation ending in an obstacle is
    aborted. Returns the trajectory (T, 3), the outputs and the commands."""
    x, y, yaw = pose
    traj, outs = [], []
    for k in range(ticks):
        out = core.step(x, y, yaw, k * dt)
        outs.append(out)
        yaw = math.atan2(math.sin(yaw + out.w * dt), math.cos(yaw + out.w * dt))
        nx, ny = x + out.v * math.cos(yaw) * dt, y + out.v * math.sin(yaw) * dt
        cell = grid.cell_at(nx, ny)
        if cell is not None and not grid.grid[cell[1], cell[0]]:
            x, y = nx, ny
        traj.append((x, y, yaw))
    return np.asarray(traj), outs


def _core(**kw) -> MdpAgentCore:
    kw.setdefault("verify", False)
    kw.setdefault("return_home", False)
    core = MdpAgentCore(AgentConfig(**kw))
    core.set_map(_grid())
    return core


def test_report_drives_the_robot_around_the_wall_confirms_once_then_idles() -> None:
    core = _core()
    grid = core.grid
    assert core.offer_report(Target(9.5, 1.5, "agent_0", 3)) == (OfferResult.QUEUED, "")
    traj, outs = _drive(core, grid, (1.5, 1.5, 0.0), 1500)
    confirmed = [(k, o.confirmed) for k, o in enumerate(outs) if o.confirmed is not None]
    assert len(confirmed) == 1
    k, target = confirmed[0]
    assert (target.report_robot, target.report_id) == ("agent_0", 3)
    assert math.hypot(traj[k - 1, 0] - 9.5, traj[k - 1, 1] - 1.5) <= 1.0 + 0.2
    # it went round the northern end of the wall (the only opening)
    assert traj[:k, 1].max() > 7.0
    # never inside an obstacle
    cells = grid.cell_of(traj[:, :2])
    assert not grid.grid[cells[:, 1], cells[:, 0]].any()
    # then idles with zero commands, still answering every tick
    idle = outs[k + 1:]
    assert idle and all(o.v == 0.0 and o.w == 0.0 and o.mode == "idle" for o in idle)


def test_idle_agent_returns_to_where_it_started_then_stands_still() -> None:
    core = _core(return_home=True)
    core.offer_report(Target(9.5, 1.5, "agent_0", 3))
    traj, outs = _drive(core, core.grid, (1.5, 1.5, 0.0), 2500)
    k = next(i for i, o in enumerate(outs) if o.confirmed is not None)
    assert any(o.mode == "home" for o in outs[k:])
    assert math.hypot(traj[-1, 0] - 1.5, traj[-1, 1] - 1.5) <= 1.0  # back at the start
    assert outs[-1].mode == "idle" and (outs[-1].v, outs[-1].w) == (0.0, 0.0)


def test_commands_stay_within_speed_and_turn_limits() -> None:
    core = _core(thrust1=0.4, thrust2_factor=3.0, turn_step=0.05, dt=0.1)
    core.offer_report(Target(9.5, 1.5))
    _, outs = _drive(core, core.grid, (1.5, 1.5, math.pi), 1500)
    v = np.array([o.v for o in outs])
    w = np.array([o.w for o in outs])
    assert (v >= 0).all() and v.max() <= 1.2 + 1e-12
    assert np.abs(w).max() <= 0.5 + 1e-12
    assert v.max() > 0.4  # thrust 2 on the long straight stretches
    assert any(o.confirmed for o in outs)


def test_thrust2_can_be_disabled() -> None:
    core = _core(use_thrust2=False)
    core.offer_report(Target(9.5, 1.5))
    _, outs = _drive(core, core.grid, (1.5, 1.5, 0.0), 1500)
    assert max(o.v for o in outs) <= 0.5 + 1e-12
    assert any(o.confirmed for o in outs)


def test_two_reports_are_served_in_arrival_order() -> None:
    core = _core()
    # the second report is much closer to the robot: still served second
    core.offer_report(Target(9.5, 6.5, "agent_0", 0))
    core.offer_report(Target(2.5, 2.5, "agent_1", 0))
    _, outs = _drive(core, core.grid, (1.5, 1.5, 0.0), 3000)
    order = [o.confirmed.report_robot for o in outs if o.confirmed is not None]
    assert order == ["agent_0", "agent_1"]


def test_report_inside_a_wall_or_off_the_map_is_ignored() -> None:
    core = _core()
    assert core.offer_report(Target(5.5, 3.5)) == (OfferResult.INVALID, "inside an obstacle")
    assert core.offer_report(Target(-1.0, 3.5)) == (OfferResult.INVALID, "outside the map")
    assert core.offer_report(Target(float("nan"), 3.5)) == (OfferResult.INVALID,
                                                            "non-finite position")
    assert len(core.queue) == 0
    _, outs = _drive(core, core.grid, (1.5, 1.5, 0.0), 20)
    assert all(o.v == 0 and o.w == 0 and o.confirmed is None for o in outs)


def test_duplicate_reports_are_merged_with_queued_current_and_confirmed_targets() -> None:
    q = TargetQueue(radius=1.0)
    dup = OfferResult.DUPLICATE
    assert q.offer(Target(2.0, 2.0, "a", 0)) == (OfferResult.QUEUED, "")
    assert q.offer(Target(2.5, 2.5, "b", 0)) == (dup, "duplicate of a queued target")
    assert q.offer(Target(4.0, 2.0, "c", 0))[0] is OfferResult.QUEUED
    assert q.next().report_robot == "a"
    assert q.offer(Target(2.3, 1.8, "d", 0)) == (dup, "duplicate of the target being served")
    q.confirm_current()
    assert q.offer(Target(1.6, 2.2, "e", 0)) == (dup, "duplicate of a confirmed source")
    assert q.next().report_robot == "c"
    q.close_current(Outcome.REJECTED)
    assert q.offer(Target(4.5, 2.5, "g", 0)) == (dup, "duplicate of a rejected report")
    # 1.8 m from a and c: a new source
    assert q.offer(Target(3.0, 3.5, "f", 0))[0] is OfferResult.QUEUED
    assert len(q) == 1


def test_check_report_without_map_only_rejects_non_finite() -> None:
    assert check_report(None, 1e6, -3.0) is None
    assert check_report(None, math.inf, 0.0) == "non-finite position"


def test_report_queued_before_the_map_is_checked_when_served() -> None:
    core = MdpAgentCore(AgentConfig())
    assert core.offer_report(Target(5.5, 3.5))[0] is OfferResult.QUEUED  # no map: cannot tell
    assert core.step(1.5, 1.5, 0.0, 0.0).v == 0.0  # no map: idle
    core.set_map(_grid())
    out = core.step(1.5, 1.5, 0.0, 0.1)
    assert out.mode == "idle" and len(core.queue) == 0
    assert [(d.outcome, d.reason) for d in out.decisions] == [
        (Outcome.REJECTED, "goal inside an obstacle")]


def test_unreachable_target_is_abandoned_and_the_next_one_served() -> None:
    grid = _grid("""
        ..........
        ......###.
        ......#.#.
        ......###.
        ..........
    """)
    core = MdpAgentCore(AgentConfig(verify=False, return_home=False))
    core.set_map(grid)
    core.offer_report(Target(7.5, 2.5, "agent_0", 0))  # enclosed cell
    core.offer_report(Target(2.5, 3.5, "agent_1", 0))
    _, outs = _drive(core, grid, (0.5, 0.5, 0.0), 600)
    assert [o.confirmed.report_robot for o in outs if o.confirmed] == ["agent_1"]
    assert [t.report_robot for t in core.queue.abandoned] == ["agent_0"]
    dropped = [d for o in outs for d in o.decisions if d.outcome is Outcome.UNREACHABLE]
    assert [(d.target.report_robot, d.reason) for d in dropped] == [
        ("agent_0", "no path from the robot's position on the map")]


def test_map_change_triggers_a_replan_and_an_unchanged_map_does_not() -> None:
    core = _core()
    core.offer_report(Target(9.5, 1.5))
    core.step(1.5, 1.5, 0.0, 0.0)
    assert core.replans == 1
    assert not core.set_map(_grid())  # same content
    core.step(1.5, 1.5, 0.0, 0.1)
    assert core.replans == 1
    opened = _grid(WALL_WORLD.replace(".....#......\n", "............\n", 1))
    assert core.set_map(opened)
    core.step(1.5, 1.5, 0.0, 0.2)
    assert core.replans == 2


def test_plan_path_starts_at_the_robot_cell_and_ends_at_the_target() -> None:
    core = _core()
    core.offer_report(Target(9.5, 1.5))
    out = core.step(1.5, 1.5, 0.0, 0.0)
    assert out.path is not None
    np.testing.assert_allclose(out.path[0], (1.5, 1.5))
    np.testing.assert_allclose(out.path[-1], (9.5, 1.5))
    assert out.path[:, 1].max() == pytest.approx(7.5)  # over the top of the wall
    assert core.step(1.52, 1.5, 0.0, 0.1).path is None  # same cell: unchanged


def test_pose_inside_an_obstacle_recovers_towards_the_nearest_usable_cell() -> None:
    core = _core()
    core.offer_report(Target(9.5, 1.5))
    out = core.step(5.5, 3.2, 0.0, 0.0)  # inside the wall (a bad estimate)
    assert out.mode == "recover"
    assert out.v != 0.0 or out.w != 0.0


def test_non_finite_pose_is_answered_with_a_zero_command() -> None:
    core = _core()
    core.offer_report(Target(9.5, 1.5))
    out = core.step(float("nan"), 1.0, 0.0, 0.0)
    assert (out.v, out.w) == (0.0, 0.0)
    assert out.events and out.events[0][1] == "bad_pose"


def test_qmdp_picks_the_move_with_the_best_mean_q_over_the_particles() -> None:
    core = _core(action_selection="qmdp", particles_max_age=0.5)
    core.offer_report(Target(9.5, 1.5))
    core.step(1.5, 1.5, 0.0, 0.0)
    plan = core.plan
    rng = np.random.default_rng(0)
    cloud = np.column_stack([rng.normal(3.5, 0.4, 200), rng.normal(4.5, 0.4, 200)])
    core.set_particles(cloud, t=1.0)
    a = core._qmdp_action(plan, t=1.2)
    cells = plan.grid.cell_of(cloud)[:, ::-1]  # (row, col)
    states = plan.mdp.state_index[cells[:, 0], cells[:, 1]]
    states = states[states >= 0]
    expected = int(np.argmax(plan.q[:, states].mean(axis=1)))
    assert a == expected
    # its heading is towards the opening in the north (N, NE or NW)
    assert plan.mdp.moves[a][1] == 1
    assert core._qmdp_action(plan, t=2.0) == -1  # stale cloud: falls back to the policy


def test_qmdp_robot_still_reaches_the_target_with_a_tight_cloud() -> None:
    core = _core(action_selection="qmdp")
    core.offer_report(Target(9.5, 1.5))
    grid = core.grid
    x, y, yaw = 1.5, 1.5, 0.0
    rng = np.random.default_rng(1)
    done = False
    for k in range(2500):
        core.set_particles(np.column_stack([rng.normal(x, 0.15, 100),
                                            rng.normal(y, 0.15, 100)]), t=k * 0.1)
        out = core.step(x, y, yaw, k * 0.1)
        if out.confirmed is not None:
            done = True
            break
        yaw += out.w * 0.1
        nx, ny = x + out.v * math.cos(yaw) * 0.1, y + out.v * math.sin(yaw) * 0.1
        cell = grid.cell_at(nx, ny)
        if cell is not None and not grid.grid[cell[1], cell[0]]:
            x, y = nx, ny
    assert done


def test_twist_turns_in_place_for_large_heading_errors() -> None:
    cfg = AgentConfig()
    v, w = twist_towards((0.0, 0.0, 0.0), (-1.0, 0.0), cfg)
    assert v == 0.0 and abs(w) == pytest.approx(cfg.max_turn_rate)
    v, w = twist_towards((0.0, 0.0, 0.0), (1.0, 0.1), cfg)
    assert 0.0 < v <= cfg.thrust1 and 0.0 < w <= cfg.max_turn_rate
    v, _ = twist_towards((0.0, 0.0, 0.0), (1.0, 0.0), cfg, boost=True)
    assert v == pytest.approx(cfg.thrust2)
    assert twist_towards((1.0, 1.0, 0.0), (1.0, 1.0), cfg) == (0.0, 0.0)


@pytest.mark.parametrize(
    ("kw", "field"),
    [({"confirm_radius": 0.0}, "confirm_radius"), ({"connectivity": 6}, "connectivity"),
     ({"action_selection": "pomdp"}, "action_selection"), ({"p_intended": 0.0}, "p_intended"),
     ({"thrust2_factor": 0.5}, "thrust2_factor"), ({"boost_distance": -1.0}, "boost_distance")],
)
def test_bad_parameters_name_the_field(kw: dict, field: str) -> None:
    with pytest.raises(ParameterError) as err:
        AgentConfig(**kw).validate()
    assert err.value.field == field


def test_shipped_yaml_mirrors_the_config_defaults() -> None:
    shipped = yaml.safe_load(CONFIG.read_text())
    assert shipped["/**"] == P.yaml_defaults(AgentConfig, "x")["x"]
    assert P.load_param_file(CONFIG, AgentConfig, "mdp_agent") == AgentConfig()


def test_parameter_file_with_unknown_key_is_rejected(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    confirm_radiu: 1.0\n")
    with pytest.raises(ParameterError) as err:
        P.load_param_file(bad, AgentConfig, "mdp_agent")
    assert err.value.field == "confirm_radiu"
