"""Test publisher for the bag tests: several message types, a latched topic, a late topic.

Publishes on the topic contract's types:

* ``/map`` (nav_msgs/OccupancyGrid, latched: reliable + transient local,
  depth 1) once, right at start-up -- before any recorder exists;
* ``/agent_0/odom`` (nav_msgs/Odometry), ``/agent_0/beacons``
  (msl_interfaces/BeaconRanges, a custom message with NaN for a missed ping)
  and ``/agent_0/gradient`` (msl_interfaces/GradientReading), ``--count``
  messages each at ``--rate`` Hz;
* after ``--late-after`` seconds a topic that did not exist before,
  ``/agent_1/odom``, ``--late-count`` messages.

Every message's ``header.frame_id`` is ``seq:<i>`` (its index on its topic),
so a test can check that nothing is missing in between. With
``--wait-subscribers`` a topic is only published once it has a subscriber
(the recorder), so "zero loss" is well defined. ``--forever`` publishes the
periodic topics until stopped (a ``progress`` line every second). Progress
is printed as JSON lines on stdout: ``{"event": "started", ...}``,
``{"event": "late_started"}``,
``{"event": "done", "published": {topic: count}}``; with ``--hold`` the
process then stays up (the latched /map stays available) until SIGINT.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import time

import rclpy
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions

from msl_interfaces.msg import BeaconRanges, GradientReading
from msl_runtime import contract
from msl_runtime.ros_common import qos, to_time_msg


def emit(event: str, **kw: object) -> None:
    """One JSON progress line on stdout."""
    print(json.dumps({"event": event, **kw}), flush=True)


def make_map() -> OccupancyGrid:
    """A 4x3 map with one obstacle."""
    m = OccupancyGrid()
    m.header.frame_id = contract.MAP_FRAME
    m.info.resolution = 1.0
    m.info.width, m.info.height = 4, 3
    m.data = [0] * 12
    m.data[5] = 100
    return m


def make(kind: str, i: int, t: float) -> object:
    """Message number ``i`` of a periodic topic."""
    stamp = to_time_msg(t)
    if kind == "odom":
        msg = Odometry()
        msg.header.frame_id = f"seq:{i}"
        msg.header.stamp = stamp
        msg.child_frame_id = "agent_0/base_link"
        msg.pose.pose.position.x = 0.1 * i
        msg.pose.pose.orientation.w = 1.0
        return msg
    if kind == "beacons":
        msg = BeaconRanges()
        msg.header.frame_id = f"seq:{i}"
        msg.header.stamp = stamp
        msg.model = BeaconRanges.MODEL_RANGE
        msg.beacon_ids = ["b0", "b1", "b2"]
        msg.beacon_x = [0.0, 10.0, 0.0]
        msg.beacon_y = [0.0, 0.0, 10.0]
        msg.value = [1.0 + i, math.nan, 2.5]
        msg.std = [0.1, 0.1, 0.1]
        msg.max_range = 50.0
        return msg
    msg = GradientReading()
    msg.header.frame_id = f"seq:{i}"
    msg.header.stamp = stamp
    msg.ray_angles = [math.radians(a) for a in (-90.0, -45.0, 0.0, 45.0, 90.0)]
    msg.ray_length = 1.0
    msg.concentration = [0.1 * i, 0.2, math.nan, 0.4, 0.5]
    msg.obstacle = [False, False, True, False, False]
    msg.center_concentration = 0.3
    return msg


def wait_subscribed(node: object, pubs: list[object], n: int, timeout: float) -> bool:
    """Wait until every publisher in ``pubs`` has ``n`` subscribers."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if all(p.get_subscription_count() >= n for p in pubs):
            return True
        rclpy.spin_once(node, timeout_sec=0.02)
    return False


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rate", type=float, default=100.0, help="Hz per periodic topic")
    ap.add_argument("--count", type=int, default=200, help="messages per periodic topic")
    ap.add_argument("--late-after", type=float, default=1.0, help="seconds; <0: no late topic")
    ap.add_argument("--late-count", type=int, default=50)
    ap.add_argument("--wait-subscribers", type=int, default=0,
                    help="publish a topic only once it has this many subscribers")
    ap.add_argument("--wait-timeout", type=float, default=20.0)
    ap.add_argument("--forever", action="store_true", help="publish until stopped")
    ap.add_argument("--hold", action="store_true", help="stay up after publishing")
    args = ap.parse_args()

    # SIGINT raises KeyboardInterrupt (even when started from a shell that ignores it).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("bag_test_publisher")
    try:
        map_pub = node.create_publisher(OccupancyGrid, contract.MAP.name, qos(contract.MAP.qos))
        map_pub.publish(make_map())
        kinds = {"odom": (Odometry, "/agent_0/odom", contract.ODOM.qos),
                 "beacons": (BeaconRanges, "/agent_0/beacons", contract.BEACONS.qos),
                 "gradient": (GradientReading, "/agent_0/gradient", contract.GRADIENT.qos)}
        pubs = {k: node.create_publisher(t, name, qos(q)) for k, (t, name, q) in kinds.items()}
        if args.wait_subscribers and not wait_subscribed(
                node, list(pubs.values()), args.wait_subscribers, args.wait_timeout):
            emit("error", reason="no subscriber")
            return 1
        counts = {kinds[k][1]: 0 for k in kinds}
        counts[contract.MAP.name] = 1
        emit("started", t=time.time())
        late_pub = None
        late_name = "/agent_1/odom"
        late_i = 0
        t0 = time.monotonic()
        period = 1.0 / args.rate
        i = 0
        tick = 0
        while args.forever or i < args.count or (late_pub is not None and late_i < args.late_count):
            now = time.monotonic()
            if args.late_after >= 0 and late_pub is None and now - t0 >= args.late_after:
                late_pub = node.create_publisher(Odometry, late_name, qos(contract.ODOM.qos))
                counts[late_name] = 0
                if args.wait_subscribers and not wait_subscribed(
                        node, [late_pub], args.wait_subscribers, args.wait_timeout):
                    emit("error", reason="no subscriber on the late topic")
                    return 1
                emit("late_started", t=time.time())
            if args.forever or i < args.count:
                for k, pub in pubs.items():
                    pub.publish(make(k, i, time.time()))
                    counts[kinds[k][1]] += 1
                i += 1
            if late_pub is not None and (args.forever or late_i < args.late_count):
                late_pub.publish(make("odom", late_i, time.time()))
                counts[late_name] += 1
                late_i += 1
            if args.forever and tick % max(1, round(args.rate)) == 0:
                emit("progress", published=counts, t=time.time())
            tick += 1  # sleep to the next tick of the fixed schedule (no drift)
            time.sleep(max(0.0, min(t0 + tick * period - time.monotonic(), period)))
        # Let reliable subscribers acknowledge everything before reporting.
        for pub in [*pubs.values(), late_pub, map_pub]:
            if pub is not None:
                pub.wait_for_all_acked(Duration(seconds=5.0))
        emit("done", published=counts, t=time.time())
        while args.hold and rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
