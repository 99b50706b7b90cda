"""How many readers msl-mission's localization node waits for on each ``/<robot>/pose``
before its first pose (``wait_pose_readers``, lockstep only).

A reader that matches after the first poses went out misses them: the niced recorder
lost the poses of ticks 0 and 0.1 s of every robot under load. The count is every
subscription of the topic in the mission (too high costs the node's match_timeout):
the simulator's referee, the robot's controller, the MDP agent's peer subscriptions,
the recorder and msl-mission's own watcher (respawn / watch).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from msl_sim.mission import _parser
from msl_sim.mission_plan import MissionPlan
from msl_sim.scenario import find_scenario, load_scenario

ROBOTS = ["agent_0", "agent_1", "mdp_agent"]  # default_mission: 2 search agents + the MDP


def _plan(tmp_path: Path, *argv: str) -> MissionPlan:
    path = find_scenario("default_mission")
    args = _parser().parse_args(["default_mission", "--localization", "pf", *argv])
    return MissionPlan(load_scenario(path), str(path), args, tmp_path / "m")


def _value(cmd: list[str], name: str) -> str | None:
    vals = [a.split(":=", 1)[1] for a in cmd if a.startswith(f"{name}:=")]
    return vals[-1] if vals else None


def _wait(plan: MissionPlan) -> list[int] | None:
    loc = next(p for p in plan.procs if p.name == "localization")
    v = _value(loc.cmd, "wait_pose_readers")
    return None if v is None else [int(x) for x in v.strip("[]").split(",")]


def test_the_plan_localizes_the_scenario_s_robots_in_this_order(tmp_path):
    plan = _plan(tmp_path)
    loc = next(p for p in plan.procs if p.name == "localization")
    assert _value(loc.cmd, "robots") == "[" + ",".join(ROBOTS) + "]"


@pytest.mark.parametrize("search", [None, "lawnmower", "pso"])  # per robot / team-coupled
def test_every_pose_waits_for_the_referee_its_controller_the_mdp_peers_recorder_and_watcher(
        tmp_path, search):
    plan = _plan(tmp_path, *(["--search", search] if search else []))
    # agent_k: simulator + search process + the MDP agent's peer subscription + recorder
    # + watcher; mdp_agent: simulator + MDP agent + recorder + watcher
    assert _wait(plan) == [5, 5, 4]


def test_without_recorder_or_watcher_those_readers_are_not_waited_for(tmp_path):
    assert _wait(_plan(tmp_path / "a", "--no-record")) == [4, 4, 3]
    # the watcher runs with respawn or watch: only both off remove it
    assert _wait(_plan(tmp_path / "b", "--no-record", "--no-respawn")) == [4, 4, 3]
    assert _wait(_plan(tmp_path / "c", "--no-record", "--no-respawn", "--no-watch")) == \
        [3, 3, 2]


def test_an_idle_mdp_agent_has_no_peer_subscriptions(tmp_path):
    # the idle scripted driver reads only its own pose
    assert _wait(_plan(tmp_path, "--mdp", "idle", "--no-record")) == [3, 3, 3]


def test_a_recorder_that_does_not_record_the_poses_is_not_waited_for(tmp_path):
    plan = _plan(tmp_path, "--record-args", "--exclude /pose$")
    assert _wait(plan) == [4, 4, 3]
    plan = _plan(tmp_path / "b", "--record-args", "--compression zstd")
    assert _wait(plan) == [5, 5, 4]


def test_realtime_missions_do_not_wait(tmp_path):
    assert _wait(_plan(tmp_path, "--mode", "realtime")) is None


def test_the_single_process_container_and_every_restart_get_the_same_count(tmp_path):
    plan = _plan(tmp_path, "--single-process", "--no-record")
    (loc,) = [p for p in plan.contained if p.name == "localization"]
    assert _value(loc.cmd, "wait_pose_readers") == "[4,4,3]"
    plan = _plan(tmp_path / "r", "--no-record")
    loc = next(p for p in plan.procs if p.name == "localization")
    assert loc.command is None  # a respawn runs loc.cmd again: the readers are all there
