"""Topic-level tests of the MDP agent (mdp-agent) with the simulator (msl-sim).

Real processes on a private ROS domain: the simulator in lockstep mode, the MDP
agent in ``/mdp_agent``; the test publishes ``/sources/reported`` and watches
``/sources/confirmed``, ``/mdp_agent/cmd_vel``, ``/mdp_agent/plan`` and (as a
test may) ``/mdp_agent/ground_truth``.

World (12 × 7 m, 1 m cells): a wall at x ∈ [5, 6) from y = 1 to 5 splits the
room; the only way from the west side to the east side is over its northern
end (y ∈ [5, 6)). The robot starts at (2.5, 1.5) on the west side. The two
eastern sources are 3 m apart with narrow plumes (spread 1.2 m): wider ones would
merge into one peak between them, which the agent's sensor check cannot split
(docs/planner.md, "Limits").
"""

from __future__ import annotations

import math
import shutil
import time
from pathlib import Path

import pytest
from conftest import spin_until

pytestmark = [pytest.mark.ros, pytest.mark.slow]

SCENARIO = """\
name: mdp_wall
seed: 1
world:
  resolution: 1.0
  map: |
    ############
    #..........#
    #....#.....#
    #....#.....#
    #....#.....#
    #....#.....#
    ############
sources:
  - {x: 8.5, y: 1.5, intensity: 1.0, profile: gaussian, spread: 1.2}
  - {x: 8.5, y: 4.5, intensity: 0.8, profile: gaussian, spread: 1.2}
  - {x: 1.5, y: 4.5, intensity: 0.5, profile: gaussian, spread: 2.0}
  - {x: 10.5, y: 5.5, intensity: 0.3, profile: gaussian, spread: 2.0}  # never reported
beacons:
  noise_std: 0.1
robots:
  search_agents: 0
  mdp_agent: true
  start: [2.5, 1.5, 0.0]
mission:
  dt: 0.1
  max_time: 900.0
  confirm_radius: 1.0
"""
START = (2.5, 1.5)


def _in_wall(x: float, y: float) -> bool:
    return 5.0 <= x < 6.0 and 1.0 <= y < 5.0


class Probe:
    """Subscriptions and the report publisher of the test node."""

    def __init__(self, ros: object) -> None:
        from geometry_msgs.msg import PoseWithCovarianceStamped, TwistStamped
        from nav_msgs.msg import Odometry, Path

        from msl_interfaces.msg import SourceReport
        from msl_runtime import contract as C
        from msl_runtime.ros_common import qos, stamp_ns

        self.ros = ros
        self.confirmed: list = []
        self.rejected: list = []
        self.cmds: list[tuple[int, float, float]] = []  # (stamp ns, v, w)
        self.pose_stamps: list[int] = []
        self.truth: list[tuple[float, float]] = []
        self.plans: list[list[tuple[float, float]]] = []
        robot = C.MDP_AGENT
        ros.create_subscription(SourceReport, C.SOURCES_CONFIRMED.name, self.confirmed.append,
                                qos(C.SOURCES_CONFIRMED.qos))
        ros.create_subscription(SourceReport, C.SOURCES_REJECTED.name, self.rejected.append,
                                qos(C.SOURCES_REJECTED.qos))
        ros.create_subscription(
            TwistStamped, C.robot_topic(robot, C.CMD_VEL),
            lambda m: self.cmds.append((stamp_ns(m.header.stamp), m.twist.linear.x,
                                        m.twist.angular.z)), qos(C.CMD_VEL.qos))
        ros.create_subscription(
            PoseWithCovarianceStamped, C.robot_topic(robot, C.POSE),
            lambda m: self.pose_stamps.append(stamp_ns(m.header.stamp)), qos(C.POSE.qos))
        ros.create_subscription(
            Odometry, C.robot_topic(robot, C.GROUND_TRUTH),
            lambda m: self.truth.append((m.pose.pose.position.x, m.pose.pose.position.y)),
            qos(C.GROUND_TRUTH.qos))
        ros.create_subscription(
            Path, C.robot_topic(robot, C.PLAN),
            lambda m: self.plans.append([(p.pose.position.x, p.pose.position.y)
                                         for p in m.poses]), qos(C.PLAN.qos))
        self.pub = ros.create_publisher(SourceReport, C.SOURCES_REPORTED.name,
                                        qos(C.SOURCES_REPORTED.qos))
        self._msg = SourceReport

    def report(self, x: float, y: float, robot: str = "agent_0", rid: int = 0,
               stamp_s: float = 0.0) -> None:
        from msl_runtime.ros_common import to_time_msg

        m = self._msg()
        m.header.frame_id = "map"
        m.header.stamp = to_time_msg(stamp_s)
        m.robot, m.id = robot, rid
        m.position.x, m.position.y = float(x), float(y)
        m.position_std = 0.3
        m.concentration = 0.9
        self.pub.publish(m)

    def spin(self, predicate, timeout: float) -> bool:
        return spin_until(self.ros, predicate, timeout)


def _start(launch, ros, tmp_path: Path, perfect: bool = True) -> tuple[Probe, object, object]:
    if not (shutil.which("msl-sim") and shutil.which("mdp-agent")):
        pytest.skip("msl-sim or mdp-agent is not installed")
    scn = tmp_path / "mdp_wall.yaml"
    scn.write_text(SCENARIO)
    probe = Probe(ros)
    # return_home off: these tests watch the agent stand still once it is done
    agent = launch(["mdp-agent", "--ros-args", "-r", "__ns:=/mdp_agent",
                    "-p", "use_sim_time:=true", "-p", "return_home:=false"], name="mdp-agent")
    if not perfect:
        launch(["localization-node", "--ros-args", "-p", "robots:=[mdp_agent]",
                "-p", "use_sim_time:=true"], name="localization")
    sim = launch(["msl-sim", "--ros-args", "-p", f"scenario:={scn}",
                  "-p", f"perfect_localization:={'true' if perfect else 'false'}",
                  "-p", "write_report:=false", "-p", "start_timeout:=20.0"], name="msl-sim")
    ok = probe.spin(lambda: len(probe.cmds) >= 10 and probe.pub.get_subscription_count() >= 2,
                    timeout=60)
    assert ok, f"agent not answering: {len(probe.cmds)} cmds\n{agent.output()[-2000:]}\n" \
               f"{sim.output()[-2000:]}"
    return probe, agent, sim


def test_report_makes_the_robot_drive_around_the_wall_confirm_once_and_go_idle(
        launch, ros, tmp_path):
    probe, agent, sim = _start(launch, ros, tmp_path)
    assert all(v == 0.0 and w == 0.0 for _, v, w in probe.cmds)  # idle before any report
    probe.report(8.5, 1.5, robot="agent_1", rid=4)
    ok = probe.spin(lambda: probe.confirmed, timeout=120)
    assert ok, f"no confirmation\n{agent.output()[-3000:]}"
    n_cmds = len(probe.cmds)
    probe.spin(lambda: len(probe.cmds) >= n_cmds + 40, timeout=30)  # keep answering
    assert len(probe.confirmed) == 1
    c = probe.confirmed[0]
    assert (c.robot, c.report_robot, c.report_id) == ("mdp_agent", "agent_1", 4)
    # confirmed at the peak its own sensor found (the source is at the report)
    assert c.status == c.STATUS_CONFIRMED
    assert math.hypot(c.position.x - 8.5, c.position.y - 1.5) < 0.35
    # drove around the northern end of the wall, never through it
    assert max(y for _, y in probe.truth) > 5.0
    assert not any(_in_wall(x, y) for x, y in probe.truth)
    assert any(math.hypot(x - 8.5, y - 1.5) <= 1.0 + 0.2 for x, y in probe.truth)
    # moved, then idles with zero commands while still answering every tick
    assert any(v > 0 for _, v, _ in probe.cmds[:n_cmds])
    after = probe.cmds[n_cmds + 1:]
    assert len(after) >= 30 and all(v == 0.0 and w == 0.0 for _, v, w in after)
    # every pose was answered with a command carrying its stamp (lockstep). The sim
    # starts once the agent's cmd_vel publisher exists; the probe's own subscription
    # may match it a few hundred ticks later, so count from the first command seen.
    answered = {s for s, _, _ in probe.cmds}
    first = probe.cmds[0][0]
    seen = [s for s in probe.pose_stamps[:-3] if s >= first]
    missing = [s for s in seen if s not in answered]
    assert len(seen) >= len(after) and not missing, \
        f"{len(missing)} of {len(seen)} poses since {first} ns unanswered"
    # the plan went over the wall's top and an empty plan followed the arrival
    driving = [p for p in probe.plans if p]
    assert driving and max(y for _, y in driving[0]) > 5.0
    assert driving[0][-1] == (8.5, 1.5)
    assert probe.plans[-1] == []


def test_two_reports_are_served_in_arrival_order(launch, ros, tmp_path):
    probe, agent, _ = _start(launch, ros, tmp_path)
    # east of the wall, found first (stamp 0.0 s); ties would go by robot name
    probe.report(8.5, 4.5, robot="agent_1", rid=0, stamp_s=0.0)
    time.sleep(0.05)
    probe.report(1.5, 4.5, robot="agent_0", rid=0, stamp_s=0.1)  # west, close: second
    ok = probe.spin(lambda: len(probe.confirmed) >= 2, timeout=180)
    assert ok, f"{len(probe.confirmed)} confirmations\n{agent.output()[-3000:]}"
    assert [c.report_robot for c in probe.confirmed] == ["agent_1", "agent_0"]
    assert [c.id for c in probe.confirmed] == [0, 1]


def test_reports_in_a_wall_duplicates_and_malformed_ones_are_ignored(launch, ros, tmp_path):
    probe, agent, _ = _start(launch, ros, tmp_path)
    probe.report(5.5, 2.5, rid=0)  # inside the wall
    probe.report(-3.0, 2.5, rid=1)  # outside the map
    probe.report(float("nan"), 2.5, rid=2)  # malformed
    n = len(probe.cmds)
    probe.spin(lambda: len(probe.cmds) >= n + 50, timeout=30)
    assert not probe.confirmed
    assert all(math.hypot(x - START[0], y - START[1]) < 1e-6 for x, y in probe.truth)
    assert all(v == 0.0 and w == 0.0 for _, v, w in probe.cmds)
    log = agent.output()
    assert "inside an obstacle" in log and "outside the map" in log
    # the two with a position are rejected on /sources/rejected, with the reason
    probe.spin(lambda: len(probe.rejected) >= 2, timeout=30)
    rejected = 2  # SourceReport.STATUS_REJECTED
    assert [(r.report_id, r.status, r.reason) for r in probe.rejected] == [
        (0, rejected, "inside an obstacle"), (1, rejected, "outside the map")]
    # the node keeps running: a valid report and its duplicate give one confirmation
    probe.report(1.5, 4.5, robot="agent_1", rid=7, stamp_s=0.0)
    probe.report(1.9, 4.2, robot="agent_0", rid=8, stamp_s=0.1)
    assert probe.spin(lambda: probe.confirmed, timeout=120), agent.output()[-3000:]
    n = len(probe.cmds)
    probe.spin(lambda: len(probe.cmds) >= n + 30, timeout=30)
    assert [(c.report_robot, c.report_id) for c in probe.confirmed] == [("agent_1", 7)]
    assert agent.proc.poll() is None


def test_drive_succeeds_with_the_localization_node(launch, ros, tmp_path):
    if not shutil.which("localization-node"):
        pytest.skip("localization-node is not installed")
    probe, agent, _ = _start(launch, ros, tmp_path, perfect=False)
    probe.report(8.5, 1.5, robot="agent_0", rid=0)
    ok = probe.spin(lambda: probe.confirmed, timeout=180)
    assert ok, f"no confirmation\n{agent.output()[-3000:]}"
    assert any(math.hypot(x - 8.5, y - 1.5) <= 1.5 for x, y in probe.truth)
    assert max(y for _, y in probe.truth) > 5.0
