#!/usr/bin/env python3
"""Two-process rclpy round trip: ``pingpong.py echo`` and ``pingpong.py ping N``.

The ping side publishes a ``TwistStamped`` on ``/bench/ping``, waits (with
``spin_once``) for the echo on ``/bench/pong`` and prints round trips per
second. Reliable QoS, depth 10 — the same as the lockstep ``cmd_vel`` path.
"""

from __future__ import annotations

import sys
import time

import rclpy
from geometry_msgs.msg import TwistStamped
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy


def main() -> int:
    role = sys.argv[1]
    rclpy.init()
    node = rclpy.create_node(f"bench_{role}")
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    try:
        if role == "echo":
            pub = node.create_publisher(TwistStamped, "/bench/pong", qos)
            node.create_subscription(TwistStamped, "/bench/ping", pub.publish, qos)
            ex.spin()
            return 0
        n = int(sys.argv[2])
        pub = node.create_publisher(TwistStamped, "/bench/ping", qos)
        got = [0]
        node.create_subscription(TwistStamped, "/bench/pong",
                                 lambda _m: got.__setitem__(0, got[0] + 1), qos)
        while node.count_subscribers("/bench/ping") == 0 or \
                node.count_publishers("/bench/pong") == 0:
            ex.spin_once(timeout_sec=0.05)
        time.sleep(0.5)
        msg = TwistStamped()
        # warm-up
        for i in range(50):
            want = got[0] + 1
            pub.publish(msg)
            while got[0] < want:
                ex.spin_once(timeout_sec=1.0)
            _ = i
        t0 = time.perf_counter()
        for _ in range(n):
            want = got[0] + 1
            pub.publish(msg)
            while got[0] < want:
                ex.spin_once(timeout_sec=1.0)
        dt = time.perf_counter() - t0
        print(n / dt)
        return 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
