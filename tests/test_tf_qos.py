"""TF (tf2_msgs built from upstream; map -> odom -> base_link) and sensor QoS for real drivers."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from conftest import spin_until

pytestmark = pytest.mark.ros

#: tf2_msgs/msg/TFMessage of ROS 2 Jazzy as Jazzy systems announce it (rmw_zenoh key
#: expressions ``.../tf2_msgs::msg::dds_::TFMessage_/RIHS01_e369...`` of live Jazzy graphs).
UPSTREAM_TF_HASH = "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"
ROBOTS = ["agent_0", "agent_1", "mdp_agent"]


def _stamp(h) -> int:
    return h.stamp.sec * 1_000_000_000 + h.stamp.nanosec


def _xyyaw(t) -> np.ndarray:
    tr, q = t.translation, t.rotation
    return np.array([tr.x, tr.y, math.atan2(2 * q.w * q.z, 1 - 2 * q.z * q.z)])


def _pose_xyyaw(p) -> np.ndarray:
    q = p.orientation
    return np.array([p.position.x, p.position.y, math.atan2(2 * q.w * q.z, 1 - 2 * q.z * q.z)])


def test_tf2_msgs_has_upstreams_type_hash_on_disk_and_on_the_wire(ros):
    from tf2_msgs.msg import TFMessage

    prefix = next(p for p in os.environ["AMENT_PREFIX_PATH"].split(":")
                  if (Path(p) / "share/tf2_msgs/msg/TFMessage.json").exists())
    desc = json.loads((Path(prefix) / "share/tf2_msgs/msg/TFMessage.json").read_text())
    assert desc["type_hashes"][0] == {"type_name": "tf2_msgs/msg/TFMessage",
                                      "hash_string": UPSTREAM_TF_HASH}
    ros.create_publisher(TFMessage, "/tf", 10)
    (info,) = ros.get_publishers_info_by_topic("/tf")
    assert str(info.topic_type_hash) == UPSTREAM_TF_HASH  # what a recording stores

    from msl_sim.bag.schema import DefinitionSource

    assert DefinitionSource().type_hash("tf2_msgs/msg/TFMessage") == UPSTREAM_TF_HASH


def _collect_tf(ros, store: dict) -> None:
    from tf2_msgs.msg import TFMessage

    from msl_runtime import contract as C
    from msl_runtime.ros_common import qos

    def on_tf(m):
        for t in m.transforms:
            store[(t.header.frame_id, t.child_frame_id, _stamp(t.header))] = _xyyaw(t.transform)

    ros.create_subscription(TFMessage, C.TF.name, on_tf, qos(C.TF.qos))


@pytest.mark.slow
def test_map_odom_base_link_chain_places_robots_at_the_localization_estimate(launch, ros):
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from rclpy.qos import QoSProfile

    from msl_runtime.geometry import compose

    tf: dict = {}
    poses: dict = {}
    _collect_tf(ros, tf)
    for r in ROBOTS:
        ros.create_subscription(PoseWithCovarianceStamped, f"/{r}/pose",
                                lambda m, r=r: poses.__setitem__((r, _stamp(m.header)),
                                                                 _pose_xyyaw(m.pose.pose)),
                                QoSProfile(depth=1000))
    robots = "[" + ",".join(ROBOTS) + "]"
    launch(["localization-node", "--ros-args", "-p", f"robots:={robots}",
            "-p", "use_sim_time:=true"], name="localization")
    sim = launch(["msl-sim", "--ros-args", "-p", "perfect_localization:=false",
                  "-p", "max_ticks:=60", "-p", "write_report:=false",
                  "-p", "start_timeout:=60.0", "-p", "lockstep_timeout:=5.0"], name="sim")
    assert spin_until(ros, lambda: ros.count_publishers("/tf") >= 2, 60)
    spin_until(ros, lambda: False, 1.0)
    launch(["scripted-driver", "--ros-args", "-p", f"robots:={robots}",
            "-p", "use_sim_time:=true"], name="driver")
    assert sim.proc.wait(timeout=300) == 0, sim.output()[-2000:]
    spin_until(ros, lambda: False, 1.0)
    checked = 0
    for r in ROBOTS:
        odom_base = {s: v for (p, c, s), v in tf.items()
                     if (p, c) == (f"{r}/odom", f"{r}/base_link")}
        map_odom = {s: v for (p, c, s), v in tf.items() if (p, c) == ("map", f"{r}/odom")}
        # (the first ticks may pass before this test's /tf subscription has matched)
        assert len(odom_base) >= 20 and len(map_odom) >= 20, (r, len(odom_base), len(map_odom))
        for s, corr in map_odom.items():
            est = compose(corr, odom_base[s])  # map -> odom -> base_link at the same stamp
            np.testing.assert_allclose(est[:2], poses[(r, s)][:2], atol=1e-6)
            assert abs(math.remainder(est[2] - poses[(r, s)][2], math.tau)) < 1e-6
            checked += 1
    assert checked >= 60


@pytest.mark.slow
def test_perfect_localization_tf_chain_is_the_ground_truth(launch, ros):
    from nav_msgs.msg import Odometry
    from rclpy.qos import QoSProfile

    from msl_runtime.geometry import compose

    tf: dict = {}
    truth: dict = {}
    _collect_tf(ros, tf)
    ros.create_subscription(Odometry, "/agent_1/ground_truth",
                            lambda m: truth.__setitem__(_stamp(m.header),
                                                        _pose_xyyaw(m.pose.pose)),
                            QoSProfile(depth=1000))
    sim = launch(["msl-sim", "--ros-args", "-p", "perfect_localization:=true",
                  "-p", "max_ticks:=40", "-p", "write_report:=false",
                  "-p", "start_timeout:=60.0"], name="sim")
    assert spin_until(ros, lambda: ros.count_publishers("/tf") >= 1, 60)
    spin_until(ros, lambda: False, 1.0)
    launch(["scripted-driver", "--ros-args", "-p", "robots:=[agent_0,agent_1,mdp_agent]"],
           name="driver")
    assert sim.proc.wait(timeout=300) == 0, sim.output()[-2000:]
    spin_until(ros, lambda: False, 1.0)
    stamps = sorted(s for (p, c, s) in tf if (p, c) == ("map", "agent_1/odom"))
    assert len(stamps) >= 15
    for s in stamps:
        est = compose(tf[("map", "agent_1/odom", s)], tf[("agent_1/odom", "agent_1/base_link", s)])
        np.testing.assert_allclose(est[:2], truth[s][:2], atol=1e-9)


def _stand_in_driver(ros, reliability):
    """Publishers of a driver with the given reliability (odom, beacons) and the map."""
    from nav_msgs.msg import OccupancyGrid, Odometry
    from rclpy.qos import QoSProfile

    from msl_interfaces.msg import BeaconRanges
    from msl_runtime import contract as C
    from msl_runtime.grid import GridMap
    from msl_runtime.msgconv import grid_to_msg
    from msl_runtime.ros_common import qos

    pub_map = ros.create_publisher(OccupancyGrid, "/map", qos(C.MAP.qos))
    pub_map.publish(grid_to_msg(GridMap(np.zeros((8, 10), dtype=bool), 1.0)))
    sensor = QoSProfile(depth=10, reliability=reliability)
    return (ros.create_publisher(Odometry, "/agent_0/odom", sensor),
            ros.create_publisher(BeaconRanges, "/agent_0/beacons", sensor))


def _readings(k: int):
    from nav_msgs.msg import Odometry

    from msl_interfaces.msg import BeaconRanges
    from msl_runtime.ros_common import to_time_msg

    o = Odometry()
    o.header.stamp = to_time_msg(0.1 * k)
    o.header.frame_id = "agent_0/odom"
    o.pose.pose.orientation.w = 1.0
    b = BeaconRanges()
    b.header.stamp = o.header.stamp
    b.header.frame_id = "map"
    b.beacon_x, b.beacon_y = [0.0, 10.0, 10.0, 0.0], [0.0, 0.0, 8.0, 8.0]
    b.value = [math.dist((4.0, 3.0), xy) for xy in ((0, 0), (10, 0), (10, 8), (0, 8))]
    b.std = [0.1] * 4
    b.max_range = 13.0
    return o, b


@pytest.mark.slow
@pytest.mark.parametrize(("driver", "sensor_qos"), [
    ("best_effort", "best_effort"), ("reliable", "best_effort"), ("reliable", "reliable")])
def test_localization_answers_best_effort_and_reliable_drivers(driver, sensor_qos, launch,
                                                               ros):
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    got: list = []
    ros.create_subscription(PoseWithCovarianceStamped, "/agent_0/pose", got.append,
                            QoSProfile(depth=100))
    pub_o, pub_b = _stand_in_driver(ros, ReliabilityPolicy.BEST_EFFORT if driver ==
                                    "best_effort" else ReliabilityPolicy.RELIABLE)
    loc = launch(["localization-node", "--ros-args", "-p", "robots:=[agent_0]",
                  "-p", f"sensor_qos:={sensor_qos}", "-p", "variant:=standard"],
                 name="localization")
    assert spin_until(ros, lambda: pub_b.get_subscription_count() > 0
                      and "filters (re)started" in loc.output(), 60), loc.output()
    spin_until(ros, lambda: False, 0.5)
    for k in range(20):
        o, b = _readings(k)
        pub_o.publish(o)
        pub_b.publish(b)
        spin_until(ros, lambda k=k: len(got) > k, 5)
    assert len(got) == 20, loc.output()[-2000:]
    assert "incompatible" not in loc.output().lower()


@pytest.mark.slow
def test_a_burst_that_overflows_the_sensor_queue_is_reported(launch, ros):
    from rclpy.qos import ReliabilityPolicy

    pub_o, pub_b = _stand_in_driver(ros, ReliabilityPolicy.BEST_EFFORT)
    loc = launch(["localization-node", "--ros-args", "-p", "robots:=[agent_0]",
                  "-p", "n_particles:=5000", "-p", "variant:=standard"], name="localization")
    assert spin_until(ros, lambda: pub_b.get_subscription_count() > 0
                      and "filters (re)started" in loc.output(), 60), loc.output()
    spin_until(ros, lambda: False, 0.5)
    for k in range(1000):  # far faster than 5000-particle updates: the 100-deep queue overflows
        o, b = _readings(k)
        pub_o.publish(o)
        pub_b.publish(b)
    assert spin_until(ros, lambda: "message(s) lost" in loc.output(), 30), loc.output()[-2000:]
    assert "/agent_0/beacons" in loc.output()
