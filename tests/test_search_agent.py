"""Topic-level tests of the search-agent node with the real simulator (lockstep).

* every tick is decided once (a re-sent first tick gets the same command), stamped
  with its reading, the robots drive, and the same seed gives the same commands;
* one team-coupled process (PSO) answers every tick of each of its robots;
* a source is reported on /sources/reported (frame map, status REPORTED, the
  reading's stamp) and the referee scores it;
* bad parameters and policy files exit with code 2 naming the field.

The three-agent kill test and the malformed-input test are in
``test_search_agent_team.py`` and ``test_search_agent_input.py``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import spin_until

pytestmark = [pytest.mark.ros, pytest.mark.slow]

ROOM = """\
name: agent_room
seed: 3
world:
  resolution: 1.0
  map: |
    ############
    #..........#
    #..........#
    #..........#
    #..........#
    #..........#
    ############
sources:
  - {x: 8.5, y: 3.5, intensity: 1.0, profile: gaussian, spread: 2.0}
robots:
  search_agents: N_AGENTS
  mdp_agent: false
  start: [3.5, 3.5, 0.0]
mission:
  dt: 0.1
  max_time: 60.0
"""


def write_scenario(tmp_path: Path, n_agents: int, text: str = ROOM) -> Path:
    """A scenario file with ``n_agents`` search agents."""
    p = tmp_path / f"scenario_{n_agents}.yaml"
    p.write_text(text.replace("N_AGENTS", str(n_agents)))
    return p


def write_policy(tmp_path: Path, spec: str = "frontier", seed: int = 0) -> Path:
    """A valid policy file with random weights (the node's behaviour, not its skill)."""
    from msl_agents.enn.inputs import get_spec
    from msl_agents.enn.net import Arch
    from msl_agents.enn.policy import Policy, save_policy

    sp = get_spec(spec)
    arch = Arch(sp.n_inputs)
    w = np.random.default_rng(seed).uniform(-1, 1, arch.n_params)
    return save_policy(Policy(arch, sp, w, training={"seed": seed}, project_version="test"),
                       tmp_path / f"policy_{spec}_{seed}.json")


def agent_cmd(robot: str, team_size: int, *params: str) -> list[str]:
    """The search-agent command line msl-mission uses (TEAM.md contract)."""
    cmd = ["search-agent", "--ros-args", "-r", f"__ns:=/{robot}", "-p", f"team_size:={team_size}",
           "-p", "sensor_qos:=reliable", "-p", "use_sim_time:=true"]
    for p in params:
        cmd += ["-p", p]
    return cmd


def sim_cmd(scenario: Path, out: Path, *params: str) -> list[str]:
    """The simulator in lockstep with perfect localization, writing its report to ``out``."""
    cmd = ["msl-sim", "--ros-args", "-p", f"scenario:={scenario}",
           "-p", "perfect_localization:=true", "-p", f"output_dir:={out}",
           "-p", "start_timeout:=60.0"]
    for p in params:
        cmd += ["-p", p]
    return cmd


class Probe:
    """Records gradient stamps, commands and ground truth of some robots, and reports.

    It reads every per-robot topic of the simulator, so that the simulator (run with
    ``wait_subscribers:=1``) starts only once the probe is matched: nothing is missed.
    """

    def __init__(self, ros: object, robots: list[str]) -> None:
        from geometry_msgs.msg import PoseWithCovarianceStamped, TwistStamped
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock

        from msl_interfaces.msg import BeaconRanges, GradientReading, SourceReport
        from msl_runtime import contract as C
        from msl_runtime.ros_common import qos, stamp_ns

        self.grad: dict[str, list[int]] = {r: [] for r in robots}
        self.cmd: dict[str, list[tuple[int, float, float]]] = {r: [] for r in robots}
        self.truth: dict[str, list[tuple[float, float]]] = {r: [] for r in robots}
        self.reports: list[object] = []
        deep = qos(C.SENSOR_SUB_RELIABLE)
        for r in robots:
            ros.create_subscription(GradientReading, C.robot_topic(r, C.GRADIENT),
                                    lambda m, r=r: self.grad[r].append(stamp_ns(m.header.stamp)),
                                    deep)
            ros.create_subscription(
                TwistStamped, C.robot_topic(r, C.CMD_VEL),
                lambda m, r=r: self.cmd[r].append((stamp_ns(m.header.stamp), m.twist.linear.x,
                                                   m.twist.angular.z)), deep)
            ros.create_subscription(
                Odometry, C.robot_topic(r, C.GROUND_TRUTH),
                lambda m, r=r: self.truth[r].append((m.pose.pose.position.x,
                                                     m.pose.pose.position.y)), deep)
            for typ, spec in ((Odometry, C.ODOM), (BeaconRanges, C.BEACONS),
                              (PoseWithCovarianceStamped, C.POSE)):
                ros.create_subscription(typ, C.robot_topic(r, spec), lambda _m: None, deep)
        ros.create_subscription(Clock, C.CLOCK.name, lambda _m: None, qos(C.CLOCK.qos))
        ros.create_subscription(SourceReport, C.SOURCES_REPORTED.name, self.reports.append,
                                qos(C.SOURCES_REPORTED.qos))
        self.ros, self.robots = ros, robots

    def wait_for_agents(self, timeout: float = 60.0) -> bool:
        """Spin until the probe is matched with every robot's cmd_vel publisher."""
        from msl_runtime import contract as C

        def matched() -> bool:
            return all(self.ros.count_publishers(C.robot_topic(r, C.CMD_VEL)) >= 1
                       for r in self.robots)

        ok = spin_until(self.ros, matched, timeout=timeout)
        spin_until(self.ros, lambda: False, timeout=1.0)  # the agents' side of the match
        return ok


def run_mission(launch, ros, tmp_path: Path, name: str, agents: list[list[str]],
                scenario: Path, ticks: int, robots: list[str]) -> tuple[Probe, dict]:
    """Start the agents and the simulator, wait for the mission to end; (probe, report)."""
    probe = Probe(ros, robots)
    procs = [launch(cmd, name=f"{name}-agent{i}") for i, cmd in enumerate(agents)]
    assert probe.wait_for_agents(), [p.output()[-2000:] for p in procs]
    out = tmp_path / name
    sim = launch(sim_cmd(scenario, out, f"max_ticks:={ticks}", "wait_subscribers:=1"),
                 name=f"{name}-sim")
    assert spin_until(ros, lambda: sim.proc.poll() is not None, timeout=240), sim.output()[-3000:]
    spin_until(ros, lambda: False, timeout=1.0)  # the last commands
    assert sim.proc.returncode == 0, sim.output()[-3000:]
    for p in procs:
        assert p.proc.poll() is None, f"an agent died:\n{p.output()[-3000:]}"
        assert p.stop() == 0, p.output()[-3000:]
    return probe, json.loads((out / "report.json").read_text())


def check_every_tick_answered_once(probe: Probe, robot: str, ticks: int) -> None:
    """Commands carry reading stamps, one decision each, none missing after the first."""
    from msl_runtime import contract as C

    publishers = probe.ros.count_publishers(C.robot_topic(robot, C.CMD_VEL))
    assert publishers <= 1, f"{publishers} publishers of {robot}'s cmd_vel on this domain"
    first_cmd: dict[int, tuple[float, float]] = {}
    for s, v, w in probe.cmd[robot]:  # a repeat (first-tick handshake) is the same command
        assert first_cmd.setdefault(s, (v, w)) == (v, w), f"{robot} answered a tick twice"
    stamps = sorted(first_cmd)
    grads = sorted(set(probe.grad[robot]))
    assert set(stamps) <= set(grads), f"{robot} answered stamps it never read"
    assert len(grads) == ticks  # the probe saw every tick
    first = min(stamps)
    assert first <= grads[2], f"{robot} started late"  # tick 0 may precede its match
    assert stamps == [g for g in grads if g >= first], f"{robot} skipped ticks"


def test_agents_answer_every_tick_with_its_stamp_drive_and_repeat_with_the_seed(
        launch, ros, tmp_path):
    scenario = write_scenario(tmp_path, 2)
    policy = write_policy(tmp_path)
    robots = ["agent_0", "agent_1"]
    agents = [agent_cmd("agent_0", 2, "strategy:=brw", "seed:=5"),
              agent_cmd("agent_1", 2, f"policy:={policy}", "seed:=5")]
    runs = []
    for k in range(2):
        probe, rep = run_mission(launch, ros, tmp_path, f"run{k}", agents, scenario, 150, robots)
        assert rep["ticks"] == 150 and rep["lost_robots"] == [], rep
        for r in robots:
            check_every_tick_answered_once(probe, r, 150)
        xy = np.array(probe.truth["agent_0"])
        assert np.hypot(*np.diff(xy, axis=0).T).sum() > 2.0, "the brw robot did not drive"
        runs.append({r: sorted(set(probe.cmd[r])) for r in robots})
    for r in robots:  # same seed, same commands (ENN: also the merged coverage copies)
        assert runs[0][r] == runs[1][r], f"{r}'s commands differ between two runs"


def test_one_team_coupled_process_answers_every_robots_ticks(launch, ros, tmp_path):
    scenario = write_scenario(tmp_path, 2)
    robots = ["agent_0", "agent_1"]
    cmd = ["search-agent", "--ros-args", "-p", "robots:=[agent_0,agent_1]", "-p", "strategy:=pso",
           "-p", "seed:=3", "-p", "sensor_qos:=reliable", "-p", "use_sim_time:=true"]
    probe, rep = run_mission(launch, ros, tmp_path, "team", [cmd], scenario, 120, robots)
    assert rep["ticks"] == 120 and rep["lost_robots"] == [], rep
    for r in robots:
        check_every_tick_answered_once(probe, r, 120)
        xy = np.array(probe.truth[r])
        assert np.hypot(*np.diff(xy, axis=0).T).sum() > 1.0, f"{r} did not drive"


def test_a_found_source_is_reported_and_scored(launch, ros, tmp_path):
    from msl_interfaces.msg import SourceReport
    from msl_runtime.ros_common import stamp_ns

    scenario = write_scenario(tmp_path, 1)
    probe, rep = run_mission(launch, ros, tmp_path, "report",
                             [agent_cmd("agent_0", 1, "strategy:=gradient")], scenario, 200,
                             ["agent_0"])
    assert probe.reports, "no report"
    m = probe.reports[0]
    assert m.status == SourceReport.STATUS_REPORTED and m.header.frame_id == "map"
    assert m.robot == "agent_0" and m.id == 0
    assert stamp_ns(m.header.stamp) in set(probe.grad["agent_0"])
    assert np.hypot(m.position.x - 8.5, m.position.y - 3.5) < 1.0
    assert rep["false_reports"] == 0
    assert rep["sources"][0]["reported_at_s"] is not None


@pytest.mark.parametrize("params, field", [
    (["strategy:=spiral"], "strategy"),
    (["team_size:=2", "team_index:=5"], "team_size"),
    (["thrust1:=-1.0"], "thrust1"),
    (["sensor_qos:=fast"], "sensor_qos"),
    (["strategy:=pso", "team_size:=3"], "robots"),
])
def test_bad_parameters_exit_2_naming_the_field(launch, params, field):
    cmd = ["search-agent", "--ros-args", "-r", "__ns:=/agent_0"]
    for p in params:
        cmd += ["-p", p]
    proc = launch(cmd, name="bad")
    assert proc.proc.wait(timeout=60) == 2, proc.output()
    assert f"{field}:" in proc.output()


@pytest.mark.parametrize("edit, field", [
    (lambda d: d.pop("weights"), "weights"),
    (lambda d: d["weights"].append(0.5), "weights"),
    (lambda d: d["input_spec"].update(name="sonar"), "input_spec"),
    (lambda d: d.update(format_version=9), "format_version"),
    (None, "file"),
])
def test_bad_policy_file_exits_2_naming_the_field(launch, tmp_path, edit, field):
    path = write_policy(tmp_path)
    if edit is None:
        path.write_text("{not json")
    else:
        doc = json.loads(path.read_text())
        edit(doc)
        path.write_text(json.dumps(doc))
    proc = launch(["search-agent", "--ros-args", "-r", "__ns:=/agent_0", "-p",
                   f"policy:={path}"], name="badpolicy")
    assert proc.proc.wait(timeout=60) == 2, proc.output()
    assert f"{field}:" in proc.output()


def test_unknown_key_in_a_parameter_file_exits_2(launch, tmp_path):
    p = tmp_path / "agent.yaml"
    p.write_text("/**:\n  ros__parameters:\n    strategy: brw\n    sped: 1.0\n")
    proc = launch(["search-agent", "--ros-args", "--params-file", str(p)], name="badfile")
    assert proc.proc.wait(timeout=60) == 2, proc.output()
    assert "sped:" in proc.output()


def test_runs_in_a_node_container_and_exits_2_there_too(launch, tmp_path):
    import yaml

    spec = tmp_path / "container.yaml"
    cls = "msl_agents.search_agent.node:SearchAgentNode"
    spec.write_text(yaml.safe_dump({"nodes": [
        {"class": cls, "args": ["--ros-args", "-r", "__ns:=/agent_0", "-p", "team_size:=2",
                                "-p", "strategy:=brw"]},
        {"class": cls, "args": ["--ros-args", "-r", "__ns:=/agent_1", "-p", "team_size:=2",
                                "-p", "strategy:=spiral"]}]}))
    proc = launch(["msl-container", str(spec)], name="container")
    assert proc.proc.wait(timeout=60) == 2, proc.output()
    assert "strategy:" in proc.output()
