"""The headless runner reproduces the ROS graph: one scenario and seed through both.

The ROS half runs ``msl-mission --search NAME`` (the search-agent node and the
MDP agent as processes, lockstep) and compares its report.json with
:func:`msl_agents.benchmark.runner.run_mission` on the same scenario and seed.
They are expected to be *exactly* equal (a scratch merge of the node, mission
and bench branches gave bit-identical poses and commands for every tick for
lawnmower, random_walk and frontier): the same termination and tick count,
the same reports, confirmations and their stamps. It is skipped while
``msl-mission`` has no ``--search`` option or the ``search-agent`` entry point
is not installed. The scenario's long lockstep timeout keeps a loaded
machine from closing a tick early (which would make the graph's run differ).
The runner half (always run) checks the runner is deterministic and writes
every key of the simulator's report.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from msl_agents.benchmark.runner import run_mission
from msl_sim.scenario import load_scenario

SCENARIO = Path(__file__).resolve().parent / "data" / "agreement_room.yaml"
SEED = 5
STRATEGY = "lawnmower"
#: the deterministic sweep and a strategy that draws per-robot random numbers
AGREEMENT = ("lawnmower", "random_walk")


def _mission_supports_search() -> bool:
    if shutil.which("msl-mission") is None or shutil.which("search-agent") is None:
        return False
    out = subprocess.run(["msl-mission", "--help"], capture_output=True, text=True, timeout=60)
    return "--search" in out.stdout


def test_runner_half_is_deterministic_and_reports_the_simulator_keys():
    scn = load_scenario(SCENARIO)
    a, b = run_mission(scn, SEED, STRATEGY), run_mission(scn, SEED, STRATEGY)
    for k in ("wall_time_s", "ticks_per_s"):
        a.pop(k), b.pop(k)
    assert a == b
    assert a["ticks"] > 0 and a["sim_time_s"] <= scn.mission.max_time + 1e-9
    from msl_sim.referee import Referee
    from msl_sim.world import World

    sim_keys = Referee(World(scn), scn.robot_names(), 1.0, 0.95, 10.0).report("x", 0, 1.0)
    assert set(sim_keys) - {"wall_time_s", "ticks_per_s"} <= set(a)


@pytest.mark.slow
@pytest.mark.ros
@pytest.mark.skipif(not _mission_supports_search(),
                    reason="msl-mission --search / search-agent not installed yet")
@pytest.mark.parametrize("strategy", AGREEMENT)
def test_runner_reproduces_the_ros_graph_report(ros_env, tmp_path, strategy):
    out = tmp_path / "m"
    proc = subprocess.run(["msl-mission", str(SCENARIO), "-o", str(out), "--no-record",
                           "--seed", str(SEED), "--search", strategy],
                          env=ros_env, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    ros = json.loads((out / "report.json").read_text())
    assert ros.get("lockstep_timeouts", 0) == 0, "a tick closed early: not reproducible"
    head = run_mission(load_scenario(SCENARIO), SEED, strategy)
    for key in ("termination", "ticks", "sources_confirmed", "false_reports",
                "false_confirmations", "reports_received"):
        assert ros[key] == head[key], key
    for s_ros, s_head in zip(ros["sources"], head["sources"], strict=True):
        for key in ("reported_at_s", "confirmed_at_s", "error_m"):
            assert s_ros[key] == pytest.approx(s_head[key], abs=1e-9) \
                if s_ros[key] is not None else s_head[key] is None, key
