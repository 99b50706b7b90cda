"""Topic-level tests of the simulator node: real processes on a private domain."""

from __future__ import annotations

import itertools
import math
import time
from pathlib import Path

import pytest
from conftest import spin_until

pytestmark = pytest.mark.ros

DATA = Path(__file__).resolve().parent / "data"
ROBOTS = ["agent_0", "agent_1", "mdp_agent"]


def _sim(launch, *params: str, name: str = "msl-sim"):
    args = ["msl-sim", "--ros-args", "-p", f"scenario:={DATA / 'two_rooms.yaml'}",
            "-p", "write_report:=false"]
    for p in params:
        args += ["-p", p]
    return launch(args, name=name)


def _qos(spec):
    from msl_sim.ros_common import qos

    return qos(spec)


def test_readings_arrive_for_every_robot(launch, ros):
    from nav_msgs.msg import Odometry

    from msl_interfaces.msg import BeaconRanges, GradientReading
    from msl_sim import contract as C

    counts: dict[str, int] = {}

    def counter(key):
        return lambda _m: counts.__setitem__(key, counts.get(key, 0) + 1)

    for r in ROBOTS:
        ros.create_subscription(GradientReading, C.robot_topic(r, C.GRADIENT),
                                counter(f"{r}/gradient"), _qos(C.GRADIENT.qos))
        ros.create_subscription(BeaconRanges, C.robot_topic(r, C.BEACONS),
                                counter(f"{r}/beacons"), _qos(C.BEACONS.qos))
        ros.create_subscription(Odometry, C.robot_topic(r, C.ODOM), counter(f"{r}/odom"),
                                _qos(C.ODOM.qos))
    sim = _sim(launch, "start_timeout:=3.0", "lockstep_timeout:=0.05", "lost_after:=2",
               "max_ticks:=100000")
    want = [f"{r}/{k}" for r in ROBOTS for k in ("gradient", "beacons", "odom")]
    ok = spin_until(ros, lambda: all(counts.get(k, 0) >= 5 for k in want), timeout=30)
    assert ok, f"counts {counts}\n{sim.output()[-2000:]}"


def test_cmd_vel_moves_the_robot_and_lockstep_waits_for_a_slow_robot(launch, ros):
    from geometry_msgs.msg import PoseWithCovarianceStamped, TwistStamped
    from nav_msgs.msg import Odometry

    from msl_sim import contract as C

    truth: list[tuple[float, float, float]] = []  # (t, x, y) of agent_0
    pending: list[PoseWithCovarianceStamped] = []
    pubs = {r: ros.create_publisher(TwistStamped, C.robot_topic(r, C.CMD_VEL),
                                    _qos(C.CMD_VEL.qos)) for r in ROBOTS}

    def on_truth(m):
        truth.append((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9,
                      m.pose.pose.position.x, m.pose.pose.position.y))

    ros.create_subscription(Odometry, C.robot_topic("agent_0", C.GROUND_TRUTH), on_truth,
                            _qos(C.GROUND_TRUTH.qos))

    def on_pose(robot):
        def cb(m):
            if robot == "agent_0":
                pending.append(m)  # answered late, see below
            else:
                out = TwistStamped()
                out.header.stamp = m.header.stamp
                pubs[robot].publish(out)
        return cb

    for r in ROBOTS:
        ros.create_subscription(PoseWithCovarianceStamped, C.robot_topic(r, C.POSE),
                                on_pose(r), _qos(C.POSE.qos))
    _sim(launch, "perfect_localization:=true", "lockstep_timeout:=2.0", "lost_after:=5",
         "start_timeout:=10.0", "max_ticks:=100000")

    # agent_0 answers each pose 0.15 s late (slow robot) with 0.5 m/s forward
    answered = 0
    deadline = time.monotonic() + 40
    while answered < 12 and time.monotonic() < deadline:
        spin_until(ros, lambda: bool(pending), timeout=5)
        if not pending:
            continue
        m = pending.pop(0)
        time.sleep(0.15)
        out = TwistStamped()
        out.header.stamp = m.header.stamp
        out.twist.linear.x = 0.5
        pubs["agent_0"].publish(out)
        answered += 1
    spin_until(ros, lambda: len(truth) >= 12, timeout=10)
    assert answered == 12 and len(truth) >= 12
    # it waited: every tick advanced agent_0 by v·dt = 0.05 m east (no tick skipped)
    xs = [x for _, x, _ in truth[:12]]
    steps = [b - a for a, b in itertools.pairwise(xs)]
    assert all(math.isclose(s, 0.05, abs_tol=1e-6) for s in steps[:10]), steps
    # and it did not run ahead of the slow robot (at most the tick being answered)
    assert len(truth) <= answered + 2, f"sim ran ahead of the slow robot: {len(truth)} ticks"


def test_lockstep_moves_on_past_a_silent_robot(launch, ros):
    from geometry_msgs.msg import PoseWithCovarianceStamped, TwistStamped

    from msl_interfaces.msg import MissionStatus
    from msl_sim import contract as C

    status: list[MissionStatus] = []
    ros.create_subscription(MissionStatus, C.MISSION_STATUS.name, status.append,
                            _qos(C.MISSION_STATUS.qos))
    pubs = {r: ros.create_publisher(TwistStamped, C.robot_topic(r, C.CMD_VEL),
                                    _qos(C.CMD_VEL.qos)) for r in ROBOTS}

    def answer(robot):
        def cb(m):
            out = TwistStamped()
            out.header.stamp = m.header.stamp
            pubs[robot].publish(out)
        return cb

    for r in ("agent_0", "agent_1"):  # mdp_agent stays silent
        ros.create_subscription(PoseWithCovarianceStamped, C.robot_topic(r, C.POSE),
                                answer(r), _qos(C.POSE.qos))
    _sim(launch, "perfect_localization:=true", "lockstep_timeout:=0.3", "lost_after:=3",
         "start_timeout:=2.0", "max_ticks:=100000", "status_every:=5")
    ok = spin_until(ros, lambda: bool(status) and status[-1].tick >= 60, timeout=40)
    assert ok, [s.tick for s in status[-3:]]
    last = status[-1]
    assert list(last.lost_robots) == ["mdp_agent"]
    assert last.state == MissionStatus.STATE_RUNNING


def test_bad_scenario_makes_the_simulator_exit_with_code_2(launch, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((DATA / "two_rooms.yaml").read_text().replace("spread: 3.0", "spread: -1"))
    proc = launch(["msl-sim", "--ros-args", "-p", f"scenario:={bad}"], name="bad-sim")
    assert proc.proc.wait(timeout=30) == 2
    assert "sources[0].spread" in proc.output()


def test_bad_parameter_makes_the_simulator_exit_with_code_2(launch):
    proc = launch(["msl-sim", "--ros-args", "-p", "mode:=warp"], name="bad-param")
    assert proc.proc.wait(timeout=30) == 2
    assert "mode" in proc.output()
