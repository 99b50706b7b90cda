"""The localization node's start gate (``wait_pose_readers``): its first pose waits until
``/<robot>/pose`` matched that many readers, and then reaches every one of them.

Without it a reader that matched late (msl-mission's niced recorder under load) missed
the first poses. The test holds the second reader back itself, so the gate cannot open
before the test lets it (the match timeout is far longer than the test): nothing here
depends on the machine's speed; every wait is on what crosses the topics or the log.
"""

from __future__ import annotations

import re

import pytest
from conftest import spin_until

pytestmark = pytest.mark.ros


def _qos(spec):
    from msl_runtime.ros_common import qos

    return qos(spec)


def _stamp_s(m) -> float:
    return int(m.header.stamp.sec) + int(m.header.stamp.nanosec) * 1e-9


def _gated_node(launch, ros, readers: int, timeout_s: float, sink: list):
    """A localization node for agent_0 whose pose waits for ``readers`` readers (at most
    ``timeout_s`` wall s), with its map received; the test's pose reader appends to
    ``sink``. Returns (beacon publisher, node process, pose topic)."""
    import numpy as np
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from nav_msgs.msg import OccupancyGrid

    from msl_interfaces.msg import BeaconRanges
    from msl_runtime import contract as C
    from msl_runtime.grid import GridMap
    from msl_runtime.msgconv import grid_to_msg

    topic = C.robot_topic("agent_0", C.POSE)
    ros.create_subscription(PoseWithCovarianceStamped, topic, sink.append, _qos(C.POSE.qos))
    pub_b = ros.create_publisher(BeaconRanges, C.robot_topic("agent_0", C.BEACONS),
                                 _qos(C.BEACONS.qos))
    pub_map = ros.create_publisher(OccupancyGrid, C.MAP.name, _qos(C.MAP.qos))
    loc = launch(["localization-node", "--ros-args", "-p", "robots:=[agent_0]",
                  "-p", "odom_wait:=0.0", "-p", "sensor_qos:=reliable",
                  "-p", f"wait_pose_readers:=[{readers}]", "-p", f"match_timeout:={timeout_s}"],
                 name="localization")
    assert spin_until(ros, lambda: pub_b.get_subscription_count() > 0
                      and ros.count_publishers(topic) > 0, timeout=90), loc.output()
    pub_map.publish(grid_to_msg(GridMap(np.zeros((8, 10), dtype=bool), 1.0)))
    assert spin_until(ros, lambda: "filters (re)started" in loc.output(), timeout=60), \
        loc.output()
    return pub_b, loc, topic


def test_first_pose_is_held_until_every_reader_matched_then_reaches_them_all(launch, ros):
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from test_localization import _beacons, _ranges

    from msl_runtime import contract as C

    first: list[PoseWithCovarianceStamped] = []
    late: list[PoseWithCovarianceStamped] = []
    pub_b, loc, topic = _gated_node(launch, ros, 2, 3600.0, first)

    pub_b.publish(_beacons(_ranges(2.0, 6.0), 0.0))  # tick 0
    assert spin_until(ros, lambda: "holding the pose of t = 0.000 s" in loc.output(),
                      timeout=60), loc.output()
    assert re.search(r"readers of /agent_0/pose: [01]/2", loc.output()), loc.output()
    pub_b.publish(_beacons(_ranges(2.0, 6.0), 0.0))  # tick 0 re-sent: its answer is held
    spin_until(ros, lambda: bool(first), timeout=1.0)
    assert first == [], "a pose went out before the second reader matched"

    ros.create_subscription(PoseWithCovarianceStamped, topic, late.append, _qos(C.POSE.qos))
    assert spin_until(ros, lambda: first and late, timeout=90), loc.output()
    assert [_stamp_s(m) for m in late] == [0.0]  # the held pose, once, to the late reader
    assert [_stamp_s(m) for m in first] == [0.0]
    assert "matched after" in loc.output()

    pub_b.publish(_beacons(_ranges(2.0, 6.0), 0.0))  # re-sent after the gate opened: answered
    pub_b.publish(_beacons(_ranges(2.1, 6.0), 0.1))  # the next tick
    assert spin_until(ros, lambda: len(late) >= 3 and len(first) >= 3, timeout=60), \
        loc.output()
    assert [_stamp_s(m) for m in late] == [0.0, 0.0, 0.1]
    assert [_stamp_s(m) for m in first] == [0.0, 0.0, 0.1]
    assert loc.proc.poll() is None


def test_without_its_readers_the_first_pose_goes_out_after_the_match_timeout(launch, ros):
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from test_localization import _beacons, _ranges

    got: list[PoseWithCovarianceStamped] = []
    pub_b, loc, _ = _gated_node(launch, ros, 5, 0.5, got)
    pub_b.publish(_beacons(_ranges(2.0, 6.0), 0.0))
    assert spin_until(ros, lambda: bool(got), timeout=60), loc.output()
    assert [_stamp_s(m) for m in got] == [0.0]
    out = loc.output()  # the warning names what was missing
    assert "without every team match" in out and re.search(r"/agent_0/pose: [01]/5", out)
