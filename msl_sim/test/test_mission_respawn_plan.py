"""What msl-mission's plan gives a respawned search process (fresh report ids) and the
simulator (the report and decision writers to wait for before tick 0).

A restarted search agent (or lawnmower driver) that numbered its reports from 0 again
would reuse the ``(robot, id)`` of its previous life's reports: the mission's report
outcomes and the MDP agent's resume file would take two reports for one.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from msl_sim.mission import _parser
from msl_sim.mission_plan import REPORT_ID_STRIDE, MissionPlan, attach_restores
from msl_sim.scenario import find_scenario, load_scenario


class _Watcher:
    def restore_poses_async(self) -> None:  # pragma: no cover - not called here
        pass

    def write_resume(self, path: Path) -> dict[str, int]:  # pragma: no cover
        return {"decisions": 0, "reports": 0, "next_id": 0}


def _plan(tmp_path: Path, *argv: str) -> MissionPlan:
    path = find_scenario("default_mission")
    args = _parser().parse_args(["default_mission", "--no-record", *argv])
    plan = MissionPlan(load_scenario(path), str(path), args, tmp_path / "m")
    attach_restores(plan, _Watcher())
    return plan


def _value(cmd: list[str], name: str) -> str | None:
    vals = [a.split(":=", 1)[1] for a in cmd if a.startswith(f"{name}:=")]
    return vals[-1] if vals else None


@pytest.mark.parametrize("search", [None, "lawnmower", "pso"])
def test_every_restart_of_a_search_process_numbers_its_reports_past_the_last(tmp_path,
                                                                             search):
    plan = _plan(tmp_path, *(["--search", search] if search else []))
    searchers = [p for p in plan.procs if p.name.startswith("search_")]
    assert searchers
    for p in searchers:
        assert _value(p.cmd, "report_id_base") is None  # first start: ids from 0
        assert p.command is not None
        bases = [int(_value(p.command(k), "report_id_base")) for k in (1, 2, 3)]
        assert bases == [REPORT_ID_STRIDE, 2 * REPORT_ID_STRIDE, 3 * REPORT_ID_STRIDE]
        assert p.command(1)[:len(p.cmd)] == p.cmd  # the same node, same parameters


def test_other_processes_keep_their_restart_commands(tmp_path):
    plan = _plan(tmp_path, "--localization", "pf")
    names = {p.name: p for p in plan.procs}
    assert names["sim"].command is None
    assert names["localization"].command is None and names["localization"].after_start
    assert all(_value(p.cmd, "report_id_base") is None for p in plan.procs)


@pytest.mark.parametrize(("search", "reporters"), [(None, 2), ("lawnmower", 2), ("pso", 1)])
def test_lockstep_simulator_waits_for_every_report_and_decision_writer(tmp_path, search,
                                                                       reporters):
    plan = _plan(tmp_path, *(["--search", search] if search else []))
    sim = next(p for p in plan.procs if p.name == "sim")
    assert _value(sim.cmd, "wait_reporters") == str(reporters)  # default_mission: 2 agents
    assert _value(sim.cmd, "wait_deciders") == "1"  # the MDP agent
    idle = _plan(tmp_path / "idle", "--mdp", "idle")
    sim = next(p for p in idle.procs if p.name == "sim")
    assert _value(sim.cmd, "wait_deciders") == "0"


def test_lockstep_nodes_wait_for_their_tick_s_second_stream_not_a_wall_clock(tmp_path):
    plan = _plan(tmp_path, "--localization", "pf")
    names = {p.name: p for p in plan.procs}
    assert _value(names["mdp_agent"].cmd, "gradient_wait") == "5.0"
    assert _value(names["localization"].cmd, "odom_wait") == "5.0"
    rt = _plan(tmp_path / "rt", "--mode", "realtime")
    assert _value(next(p for p in rt.procs if p.name == "mdp_agent").cmd,
                  "gradient_wait") is None  # realtime: the node's default


@pytest.mark.parametrize(("search", "searchers", "reporters"),
                         [(None, 2, 2), ("pso", 1, 1), ("lawnmower", 2, 2)])
def test_lockstep_controllers_hold_their_first_answer_until_the_team_matched(
        tmp_path, search, searchers, reporters):
    plan = _plan(tmp_path, *(["--search", search] if search else []))
    names = {p.name: p for p in plan.procs}
    for p in (p for p in plan.procs if p.cmd[0] == "search-agent"):
        assert _value(p.cmd, "wait_searchers") == str(searchers)
        assert _value(p.cmd, "wait_deciders") == "1"
    assert _value(names["mdp_agent"].cmd, "wait_searchers") == str(reporters)
    rt = _plan(tmp_path / "rt", "--mode", "realtime")
    assert all(_value(p.cmd, "wait_searchers") is None for p in rt.procs)
