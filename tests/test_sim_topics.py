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
    from msl_runtime.ros_common import qos

    return qos(spec)


def test_readings_arrive_for_every_robot(launch, ros):
    from nav_msgs.msg import Odometry

    from msl_interfaces.msg import BeaconRanges, GradientReading
    from msl_runtime import contract as C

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

    from msl_runtime import contract as C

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
    from msl_runtime import contract as C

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
    # timeout 1 s per tick: without the lost rule 60 ticks would take a minute
    _sim(launch, "perfect_localization:=true", "lockstep_timeout:=1.0", "lost_after:=3",
         "start_timeout:=2.0", "max_ticks:=100000", "status_every:=5")
    t0 = time.monotonic()
    ok = spin_until(ros, lambda: bool(status) and status[-1].tick >= 60, timeout=40)
    assert ok, [s.tick for s in status[-3:]]
    assert time.monotonic() - t0 < 40
    later = [s for s in status if s.tick >= 10]
    assert all("mdp_agent" in s.lost_robots for s in later)
    # the robots that answer are (nearly always) waited for, not lost
    answered_lost = sum("agent_0" in s.lost_robots for s in later)
    assert answered_lost <= len(later) // 4, [list(s.lost_robots) for s in later]
    assert later[-1].state == MissionStatus.STATE_RUNNING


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


def test_confirmations_attenuate_sources_and_end_the_mission_with_a_report(launch, ros, tmp_path):
    import json

    from visualization_msgs.msg import MarkerArray

    from msl_interfaces.msg import MissionStatus, SourceReport
    from msl_runtime import contract as C

    status: list[MissionStatus] = []
    markers: list[MarkerArray] = []
    ros.create_subscription(MissionStatus, C.MISSION_STATUS.name, status.append,
                            _qos(C.MISSION_STATUS.qos))
    ros.create_subscription(MarkerArray, C.SIM_MARKERS.name, markers.append,
                            _qos(C.SIM_MARKERS.qos))
    pub = ros.create_publisher(SourceReport, C.SOURCES_CONFIRMED.name,
                               _qos(C.SOURCES_CONFIRMED.qos))
    out = tmp_path / "run"
    sim = launch(["msl-sim", "--ros-args", "-p", f"scenario:={DATA / 'two_rooms.yaml'}",
                  "-p", f"output_dir:={out}", "-p", "start_timeout:=0.5",
                  # nobody answers: every tick waits 0.05 s, so 300 ticks last ~15 s
                  "-p", "lockstep_timeout:=0.05", "-p", "lost_after:=1000000",
                  "-p", "status_every:=1"], name="sim")
    assert spin_until(ros, lambda: bool(markers) and bool(status), timeout=20)

    def confirm(x, y):
        m = SourceReport()
        m.robot = "mdp_agent"
        m.position.x, m.position.y = x, y
        pub.publish(m)

    confirm(3.5, 3.5)  # no source within 1 m: a false report
    assert spin_until(ros, lambda: status[-1].false_reports == 1, timeout=10)
    confirm(7.3, 2.6)
    assert spin_until(ros, lambda: status[-1].sources_confirmed == 1, timeout=10)
    # the confirmed source's marker turned green
    assert spin_until(ros, lambda: any(
        mk.ns == "sources" and mk.id == 0 and mk.color.g > 0.5 for mk in markers[-1].markers),
        timeout=10)
    confirm(2.5, 1.6)
    assert spin_until(ros, lambda: status[-1].state == MissionStatus.STATE_FINISHED, timeout=10)
    assert status[-1].termination == "all_sources"
    assert sim.proc.wait(timeout=20) == 0
    rep = json.loads((out / "report.json").read_text())
    assert rep["success"] is True and rep["termination"] == "all_sources"
    assert rep["false_reports"] == 1
    assert all(s["confirmed_at_s"] is not None for s in rep["sources"])
    assert rep["sources"][0]["error_m"] == pytest.approx(math.hypot(0.2, 0.1), abs=1e-6)


def test_realtime_mode_steps_at_wall_rate_and_latest_command_wins(launch, ros):
    from geometry_msgs.msg import TwistStamped
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock

    from msl_runtime import contract as C

    clocks: list[float] = []
    truth: list[float] = []
    ros.create_subscription(Clock, C.CLOCK.name,
                            lambda m: clocks.append(m.clock.sec + m.clock.nanosec * 1e-9),
                            _qos(C.CLOCK.qos))
    ros.create_subscription(Odometry, C.robot_topic("agent_0", C.GROUND_TRUTH),
                            lambda m: truth.append(m.pose.pose.position.x),
                            _qos(C.GROUND_TRUTH.qos))
    pub = ros.create_publisher(TwistStamped, C.robot_topic("agent_0", C.CMD_VEL),
                               _qos(C.CMD_VEL.qos))
    launch(["msl-sim", "--ros-args", "-p", f"scenario:={DATA / 'two_rooms.yaml'}",
            "-p", "mode:=realtime", "-p", "write_report:=false", "-p", "start_timeout:=0.0"],
           name="sim-rt")
    assert spin_until(ros, lambda: len(clocks) >= 2, timeout=20)
    t0, n0 = time.monotonic(), len(clocks)
    cmd = TwistStamped()
    cmd.twist.linear.x = 0.5  # unstamped: realtime mode takes the latest command anyway
    end = time.monotonic() + 2.0
    while time.monotonic() < end:
        pub.publish(cmd)
        spin_until(ros, lambda: False, timeout=0.05)
    rate = (len(clocks) - n0) / (time.monotonic() - t0)
    assert 6.0 < rate < 14.0, rate  # dt = 0.1 s at realtime_factor 1: ~10 ticks/s
    assert truth[-1] > truth[0] + 0.3  # moved east under the latest command


def test_malformed_messages_are_dropped_and_sigterm_still_writes_the_report(launch, ros, tmp_path):
    import json
    import signal

    from geometry_msgs.msg import TwistStamped

    from msl_interfaces.msg import MissionStatus, SourceReport
    from msl_runtime import contract as C

    status: list[MissionStatus] = []
    ros.create_subscription(MissionStatus, C.MISSION_STATUS.name, status.append,
                            _qos(C.MISSION_STATUS.qos))
    cmd = ros.create_publisher(TwistStamped, C.robot_topic("agent_0", C.CMD_VEL),
                               _qos(C.CMD_VEL.qos))
    rep = ros.create_publisher(SourceReport, C.SOURCES_REPORTED.name,
                               _qos(C.SOURCES_REPORTED.qos))
    out = tmp_path / "run"
    sim = launch(["msl-sim", "--ros-args", "-p", f"scenario:={DATA / 'two_rooms.yaml'}",
                  "-p", f"output_dir:={out}", "-p", "start_timeout:=0.5",
                  "-p", "lockstep_timeout:=0.05", "-p", "lost_after:=1000000",
                  "-p", "status_every:=1"], name="sim")
    assert spin_until(ros, lambda: bool(status) and status[-1].tick > 2, timeout=20)
    bad = TwistStamped()
    bad.twist.linear.x = float("nan")
    nan_report = SourceReport()
    nan_report.position.x = float("inf")
    for _ in range(50):
        cmd.publish(bad)
        rep.publish(nan_report)
    tick = status[-1].tick
    assert spin_until(ros, lambda: status[-1].tick > tick + 10, timeout=20)
    assert status[-1].reports_received == 0  # the non-finite reports were dropped
    assert sim.proc.poll() is None
    sim.proc.send_signal(signal.SIGTERM)
    assert sim.proc.wait(timeout=20) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["termination"] == "interrupted"
    assert report["ticks"] >= tick + 10
    assert "dropping non-finite cmd_vel" in sim.output()
