"""The headless runner reproduces the ROS graph: one scenario and seed through both.

The ROS half runs ``msl-mission --search NAME`` (the search-agent node and the
MDP agent as processes, lockstep) and compares its report.json with
:func:`msl_agents.benchmark.runner.run_mission` on the same scenario and seed:
the confirmed sources, their confirmation times (within two ticks), the
reports and false reports. It is skipped while ``msl-mission`` has no
``--search`` option or the ``search-agent`` entry point is not installed.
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
def test_runner_reproduces_the_ros_graph_report(ros_env, tmp_path):
    out = tmp_path / "m"
    proc = subprocess.run(["msl-mission", str(SCENARIO), "-o", str(out), "--no-record",
                           "--seed", str(SEED), "--search", STRATEGY],
                          env=ros_env, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    ros = json.loads((out / "report.json").read_text())
    head = run_mission(load_scenario(SCENARIO), SEED, STRATEGY)
    dt = load_scenario(SCENARIO).mission.dt
    assert ros["sources_confirmed"] == head["sources_confirmed"]
    assert ros["false_reports"] == head["false_reports"]
    assert ros["reports_received"] == head["reports_received"]
    for s_ros, s_head in zip(ros["sources"], head["sources"], strict=True):
        for key in ("reported_at_s", "confirmed_at_s"):
            if s_ros[key] is None or s_head[key] is None:
                assert s_ros[key] == s_head[key], key
            else:
                assert abs(s_ros[key] - s_head[key]) <= 2 * dt + 1e-9, key
    assert ros["termination"] == head["termination"]
