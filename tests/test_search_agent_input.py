"""The search-agent node's inputs, driven tick by tick from the test (no simulator).

The test plays the simulator and the localization node: it publishes ``/map``, then
per tick a gradient reading and a pose estimate with the same stamp, and waits for
the ``cmd_vel`` of that stamp. Checked on the topics:

* gradient first or pose first, each tick is decided once; an older tick is not
  answered again, a re-sent reading of the last tick gets the same command again;
* malformed gradients, poses, coverage maps and source messages are dropped with a
  throttled warning and the node keeps answering;
* a peer's coverage map stamped s is merged exactly at the tick s + COVERAGE_LAG_S,
  and the copy is republished only when it changed, at most every COVERAGE_PERIOD_S;
* a map published before the agent started reaches it (transient local).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import spin_until

pytestmark = [pytest.mark.ros, pytest.mark.slow]

MAP = ["############",
       "#..........#",
       "#..........#",
       "#..........#",
       "#..........#",
       "#..........#",
       "############"]
DT = 0.1
LATCHED_CELL = (5, 1)  # (row, col) marked by a peer before the agent started


class FakeWorld:
    """Publishes what the simulator would and records the agent's answers."""

    def __init__(self, ros: object) -> None:
        from geometry_msgs.msg import PoseWithCovarianceStamped, TwistStamped
        from nav_msgs.msg import OccupancyGrid

        from msl_interfaces.msg import GradientReading, SourceReport
        from msl_runtime import contract as C
        from msl_runtime.grid import GridMap
        from msl_runtime.msgconv import grid_to_msg
        from msl_runtime.ros_common import qos

        self.ros = ros
        obstacles = np.array([[c == "#" for c in row] for row in reversed(MAP)])
        self.grid = GridMap(obstacles, 1.0)
        self.pub_map = ros.create_publisher(OccupancyGrid, C.MAP.name, qos(C.MAP.qos))
        self.pub_cov = ros.create_publisher(OccupancyGrid, C.COVERAGE_MAP.name,
                                            qos(C.COVERAGE_MAP.qos))
        self.pub_rep = ros.create_publisher(SourceReport, C.SOURCES_REPORTED.name,
                                            qos(C.SOURCES_REPORTED.qos))
        self.pub_grad = ros.create_publisher(GradientReading, "/agent_0/gradient",
                                             qos(C.GRADIENT.qos))
        self.pub_pose = ros.create_publisher(PoseWithCovarianceStamped, "/agent_0/pose",
                                             qos(C.POSE.qos))
        self.cmds: list[int] = []
        self.values: list[tuple[int, float, float]] = []
        self.maps: dict[int, np.ndarray] = {}
        self.sent_maps: set[int] = set()  # stamps of the maps the test published
        ros.create_subscription(TwistStamped, "/agent_0/cmd_vel",
                                self._on_cmd,
                                qos(C.SENSOR_SUB_RELIABLE))
        ros.create_subscription(OccupancyGrid, C.COVERAGE_MAP.name, self._on_map,
                                qos(C.QosSpec(C.Reliability.RELIABLE,
                                              C.Durability.TRANSIENT_LOCAL, 100)))
        self.pub_map.publish(grid_to_msg(self.grid))
        self._grid_to_msg = grid_to_msg
        # a peer's map from before the agent started: it must come through transient local
        early = np.where(self.grid.grid, 100, -1).astype(np.int8)
        early[LATCHED_CELL] = 0
        self.coverage(0.0, early)

    def _on_cmd(self, msg: object) -> None:
        from msl_runtime.ros_common import stamp_ns

        self.cmds.append(stamp_ns(msg.header.stamp))
        self.values.append((self.cmds[-1], msg.twist.linear.x, msg.twist.angular.z))

    def _on_map(self, msg: object) -> None:
        from msl_runtime.msgconv import msg_to_values
        from msl_runtime.ros_common import stamp_ns

        try:
            self.maps[stamp_ns(msg.header.stamp)] = msg_to_values(msg).copy()
        except ValueError:  # the malformed maps the test sends itself
            pass

    def matched(self) -> bool:
        """True when the agent reads every topic the test publishes and publishes cmd_vel."""
        pubs = (self.pub_map, self.pub_cov, self.pub_rep, self.pub_grad, self.pub_pose)
        return all(p.get_subscription_count() >= 1 for p in pubs) and \
            self.ros.count_publishers("/agent_0/cmd_vel") >= 1

    @staticmethod
    def stamp(k: int) -> object:
        from msl_runtime.ros_common import to_time_msg

        return to_time_msg(k * DT)

    def gradient(self, k: int, n_rays: int = 5, angles: int = 5, **over: float) -> None:
        from msl_interfaces.msg import GradientReading

        g = GradientReading()
        g.header.stamp = self.stamp(k)
        g.header.frame_id = "agent_0/base_link"
        g.ray_angles = [math.radians(a) for a in (-90.0, -45.0, 0.0, 45.0, 90.0)][:angles]
        g.ray_length = over.get("ray_length", 1.5)
        g.concentration = [0.02] * n_rays
        g.obstacle = [False] * n_rays
        g.center_concentration = over.get("center", 0.02)
        g.noise_std = 0.01
        self.pub_grad.publish(g)

    def pose(self, k: int, x: float = 3.5, y: float = 3.5, frame: str = "map") -> None:
        from geometry_msgs.msg import PoseWithCovarianceStamped

        from msl_runtime.msgconv import set_pose

        p = PoseWithCovarianceStamped()
        p.header.stamp = self.stamp(k)
        p.header.frame_id = frame
        set_pose(p.pose.pose, x, y, 0.0)
        self.pub_pose.publish(p)

    def coverage(self, stamp_s: float, values: np.ndarray, width: int | None = None) -> None:
        from msl_runtime.ros_common import to_time_msg

        msg = self._grid_to_msg(self.grid, values)
        msg.header.stamp = to_time_msg(stamp_s)
        self.sent_maps.add(round(stamp_s * 1e9))
        if width is not None:
            msg.info.width = width
        self.pub_cov.publish(msg)

    def report(self, x: float, y: float, status: int = 0, frame: str = "map") -> None:
        from msl_interfaces.msg import SourceReport

        r = SourceReport()
        r.header.stamp = self.stamp(1)
        r.header.frame_id = frame
        r.status = status
        r.robot = "agent_7"
        r.position.x, r.position.y = x, y
        self.pub_rep.publish(r)

    def wait_cmd(self, k: int, timeout: float = 30.0) -> bool:
        """Spin until the command stamped tick ``k`` arrived."""
        want = round(k * DT * 1e9)
        return spin_until(self.ros, lambda: want in self.cmds, timeout=timeout)

    def ns(self, k: int) -> int:
        return round(k * DT * 1e9)


@pytest.fixture
def world_and_agent(launch, ros):
    world = FakeWorld(ros)
    agent = launch(["search-agent", "--ros-args", "-r", "__ns:=/agent_0", "-p", "team_size:=1",
                    "-p", "strategy:=lawnmower", "-p", "sensor_qos:=reliable"], name="agent")
    assert spin_until(ros, world.matched, timeout=60), agent.output()
    spin_until(ros, lambda: False, timeout=1.0)
    return world, agent


def test_each_tick_is_answered_once_and_malformed_input_is_dropped(world_and_agent):
    from msl_runtime.msgconv import msg_to_values

    w, agent = world_and_agent
    w.gradient(1)
    w.pose(1)
    assert w.wait_cmd(1), agent.output()
    w.pose(2)  # the pose first this time
    w.gradient(2)
    assert w.wait_cmd(2), agent.output()
    # malformed input, all stamped like tick 3
    for _ in range(20):
        w.gradient(3, n_rays=4)  # 5 ray angles, 4 values
    w.gradient(3, ray_length=-1.0)
    w.gradient(3, center=math.inf)
    w.pose(3, x=math.nan)
    w.pose(3, frame="agent_0/odom")
    values = msg_to_values(w._grid_to_msg(w.grid)).copy()
    w.coverage(0.1, values, width=5)  # data does not match width × height
    bad = np.where(w.grid.grid, 100, -1).astype(np.int8)
    bad[2, 2] = 55
    w.coverage(0.1, bad)
    w.report(math.nan, 1.0)
    w.report(3.0, 3.0, status=2)  # a rejection on the reports topic
    w.report(3.0, 3.0, frame="odom")
    w.gradient(3)
    w.pose(3)
    assert w.wait_cmd(3), agent.output()
    # an older tick is not answered again; a re-sent reading of the last answered tick
    # (the simulator's first-tick handshake) gets the same command again; then tick 4
    w.gradient(2)
    w.pose(2)
    w.gradient(3)
    w.pose(3)
    w.gradient(4)
    w.pose(4)
    assert w.wait_cmd(4), agent.output()
    spin_until(w.ros, lambda: False, timeout=0.5)
    assert w.cmds == [w.ns(k) for k in (1, 2, 3, 3, 3, 4)]
    assert w.values[3] == w.values[2] and w.values[4] == w.values[2]
    assert agent.proc.poll() is None, agent.output()
    log = agent.output()
    for what in ("malformed gradient", "malformed pose", "malformed /coverage_map",
                 "malformed source"):
        assert what in log, f"no warning for {what}:\n{log}"
    assert log.count("malformed gradient") <= 2, log  # throttled


def test_peer_map_is_merged_exactly_at_the_lag_and_republished_when_changed(world_and_agent):
    from msl_runtime import contract as C

    w, agent = world_and_agent
    base = np.where(w.grid.grid, 100, -1).astype(np.int8)
    x_cell, y_cell = (1, 10), (5, 10)  # (row, col), far from the robot at (3.5, 3.5)
    a = base.copy()
    a[x_cell] = 0
    b = base.copy()
    b[y_cell] = 0
    lag = C.COVERAGE_LAG_S
    w.coverage(1.1 - lag, a)  # due exactly at tick 11 (1.1 s)
    w.coverage(1.1 - lag + 0.01, b)  # due just after: tick 12
    for k in range(1, 23):
        w.gradient(k)
        w.pose(k)
        assert w.wait_cmd(k), agent.output()
    assert spin_until(w.ros, lambda: w.ns(21) in w.maps, timeout=10), sorted(w.maps)
    own = {s: m for s, m in w.maps.items() if s not in w.sent_maps}  # the agent's
    # published at the first tick, then when changed, at most every COVERAGE_PERIOD_S
    assert sorted(own) == [w.ns(1), w.ns(11), w.ns(21)], sorted(own)
    first, second, third = (own[w.ns(k)] for k in (1, 11, 21))
    assert first[x_cell] == -1 and first[y_cell] == -1 and first[LATCHED_CELL] == -1
    assert first[3, 3] == 0  # its own cell
    assert second[x_cell] == 0 and second[y_cell] == -1 and second[LATCHED_CELL] == 0
    assert third[x_cell] == 0 and third[y_cell] == 0
