"""The MDP agent never gets stuck: progress watchdog, re-planning around blocked cells,
dropping unreachable targets; fifo and nearest serving orders (agent_sim, no ROS)."""

from __future__ import annotations

import math

import numpy as np
from agent_sim import box_scenario, run_agent

from msl_planner.agent_core import AgentConfig, Target
from msl_planner.mdp import parse_ascii_grid
from msl_planner.targets import Outcome
from msl_planner.watchdog import ProgressWatchdog
from msl_runtime.grid import GridMap

# A wall splits the room; two gaps: north (short way) and south (long way).
AGENT_MAP = """\
######################
#.........#..........#
#.........#..........#
#....................#
#.........#..........#
#.........#..........#
#.........#..........#
#.........#..........#
#.........#..........#
#.........#..........#
#.........#..........#
#....................#
#.........#..........#
######################"""


def _block(text: str, line: int) -> str:
    """The map with the gap on ``line`` (from the top) closed at column 10."""
    rows = text.splitlines()
    rows[line] = rows[line][:10] + "#" + rows[line][11:]
    return "\n".join(rows)


NORTH_GAP = (10, 10)  # (row from the south, col) of the north gap: line 3 from the top
NORTH_BLOCKED = _block(AGENT_MAP, 3)
BOTH_BLOCKED = _block(NORTH_BLOCKED, 11)
SOURCES = [{"x": 16.5, "y": 9.5, "intensity": 1.0, "profile": "gaussian", "spread": 2.0},
           {"x": 4.5, "y": 4.5, "intensity": 0.8, "profile": "gaussian", "spread": 2.0}]


def _agent_map() -> GridMap:
    return GridMap(parse_ascii_grid(AGENT_MAP)["occupied"], 1.0)


def test_watchdog_reports_a_stall_once_per_window_without_progress() -> None:
    wd = ProgressWatchdog(stall_s=5.0, min_progress=0.5)
    assert not wd.update(0.0, 10.0)
    assert not wd.update(3.0, 9.0)  # progress: new window from t = 3
    assert not wd.update(7.9, 8.8)  # only 0.2 m better
    assert wd.update(8.0, 8.8)
    assert not wd.update(9.0, 8.8)  # a new window started at 8.0
    assert wd.update(13.0, 8.8)
    wd.reset()
    assert not wd.update(100.0, math.inf)
    assert wd.update(105.0, math.inf)  # never on a usable cell: also a stall


def test_blocked_gap_the_map_does_not_show_is_planned_around() -> None:
    assert NORTH_BLOCKED != AGENT_MAP
    scn = box_scenario(NORTH_BLOCKED, SOURCES, (4.5, 9.5, 0.0))
    run = run_agent(scn, [Target(16.5, 9.5, "agent_0", 0, 0.5, 0.9, 0.0)], ticks=6000,
                    agent_map=_agent_map(), until_decisions=1)
    assert run.outcomes() == [("agent_0", 0, Outcome.CONFIRMED)]
    assert run.core.total_stalls >= 1  # it got stuck at the north gap first
    assert run.trajectory[:, 1].min() < 3.0  # then went round by the south gap
    assert run.attenuated == [0]


def test_target_behind_blocked_gaps_is_dropped_as_unreachable_and_the_next_served() -> None:
    scn = box_scenario(BOTH_BLOCKED, SOURCES[1:], (4.5, 9.5, 0.0))  # the east is cut off
    reports = [Target(16.5, 9.5, "agent_0", 0, 0.5, 0.9, 0.0),
               Target(4.5, 4.5, "agent_1", 0, 0.5, 0.7, 1.0)]
    cfg = AgentConfig(stall_time=8.0, max_stalls=3)
    run = run_agent(scn, reports, cfg, ticks=12000, agent_map=_agent_map(), until_decisions=2)
    assert run.outcomes() == [("agent_0", 0, Outcome.UNREACHABLE),
                              ("agent_1", 0, Outcome.CONFIRMED)]
    reason = run.decisions[0].reason
    assert reason.startswith("no progress towards (16.50, 9.50) for 8 s, 3 times")
    assert run.core.total_stalls == 3


def test_robot_standing_in_the_gap_is_planned_around_without_dropping_the_target() -> None:
    # agent_0 stands still in the north gap; nothing on any map says so
    scn = box_scenario(AGENT_MAP, SOURCES, (0, 0, 0), search_agents=1,
                       starts=[[10.5, 10.5, 0.0], [4.5, 9.5, 0.0]])
    run = run_agent(scn, [Target(16.5, 9.5, "agent_0", 0, 0.5, 0.9, 0.0)], ticks=6000,
                    until_decisions=1)
    assert run.outcomes() == [("agent_0", 0, Outcome.CONFIRMED)]
    stalls = [text for _, key, text in run.events if key == "stall"]
    assert stalls and all("robot(s) in the way" in s for s in stalls)  # not counted as
    assert run.trajectory[:, 1].min() < 3.0  # stalls towards dropping; round by the south
    assert run.attenuated == [0]


def test_nearest_order_serves_the_closest_pending_report_first_fifo_the_oldest() -> None:
    room = "\n".join(["#" * 22] + ["#" + "." * 20 + "#"] * 14 + ["#" * 22])
    srcs = [{"x": x, "y": y, "intensity": 1.0, "profile": "gaussian", "spread": 1.5}
            for x, y in ((3.5, 9.5), (18.5, 12.5), (3.5, 3.5), (9.5, 3.5))]
    # the agent serves "first" while the other three come in (stamps 0.1, 0.2, 0.3 s)
    reports = [Target(3.5, 9.5, "first", 0, 0.5, 0.9, 0.0),
               Target(18.5, 12.5, "far", 0, 0.5, 0.9, 0.1),
               Target(3.5, 3.5, "near", 0, 0.5, 0.9, 0.2),
               Target(9.5, 3.5, "mid", 0, 0.5, 0.9, 0.3)]
    order = {}
    for name in ("fifo", "nearest"):
        scn = box_scenario(room, srcs, (2.5, 6.5, 0.0))
        run = run_agent(scn, reports, AgentConfig(order=name), ticks=9000, until_decisions=4)
        order[name] = [d.target.report_robot for d in run.decisions]
        assert all(d.outcome is Outcome.CONFIRMED for d in run.decisions)
        assert sorted(run.attenuated) == [0, 1, 2, 3]
    assert order["fifo"] == ["first", "far", "near", "mid"]
    assert order["nearest"] == ["first", "near", "mid", "far"]


def test_stall_backs_up_then_replans_with_the_cells_ahead_blocked() -> None:
    scn = box_scenario(NORTH_BLOCKED, SOURCES, (4.5, 9.5, 0.0))
    cfg = AgentConfig(stall_time=5.0)
    run = run_agent(scn, [Target(16.5, 9.5, "agent_0", 0, 0.5, 0.9, 0.0)], cfg, ticks=260,
                    agent_map=_agent_map())
    core = run.core
    assert core.total_stalls >= 1
    assert NORTH_GAP in core.blocked  # the unknown obstacle in the north gap
    assert core.plan is not None and NORTH_GAP in core.plan.blocked
    assert np.isfinite(core.plan.result.values).any()
