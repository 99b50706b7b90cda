"""What the recorder and the player nodes share: signals, message types, QoS conversion, run.

The bag tools' rclpy layer below :mod:`msl_sim.bag.recorder_node` and
:mod:`msl_sim.bag.player_node` (which import only this, never each other or
the command line in :mod:`msl_sim.bag.cli`).
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable
from typing import Any

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from msl_runtime.msgtypes import import_message_type
from msl_sim.bag.qos_yaml import QosProfileData, QosTime

__all__ = ["StopFlag", "import_message_type", "profile_data", "qos_profile", "run_node"]


class StopFlag:
    """Set by SIGINT / SIGTERM (our handlers replace rclpy's, so shutdown stays orderly)."""

    def __init__(self) -> None:
        self.set = False
        self.signal: int | None = None

    def install(self) -> None:
        """Handle SIGINT and SIGTERM by setting the flag."""

        def handler(signum: int, _frame: object) -> None:
            self.set = True
            self.signal = signum

        signal.signal(signal.SIGINT, handler)
        signal.signal(signal.SIGTERM, handler)


_REL = {
    ReliabilityPolicy.RELIABLE: "reliable",
    ReliabilityPolicy.BEST_EFFORT: "best_effort",
    ReliabilityPolicy.SYSTEM_DEFAULT: "system_default",
}
_DUR = {
    DurabilityPolicy.TRANSIENT_LOCAL: "transient_local",
    DurabilityPolicy.VOLATILE: "volatile",
    DurabilityPolicy.SYSTEM_DEFAULT: "system_default",
}
_HIST = {
    HistoryPolicy.KEEP_LAST: "keep_last",
    HistoryPolicy.KEEP_ALL: "keep_all",
    HistoryPolicy.SYSTEM_DEFAULT: "system_default",
}


def _qtime(d: Any) -> QosTime:
    return QosTime.from_ns(int(d.nanoseconds))


def profile_data(q: QoSProfile) -> QosProfileData:
    """An rclpy ``QoSProfile`` (from discovery) as rosbag2's profile data."""
    return QosProfileData(
        history=_HIST.get(q.history, "unknown"),
        depth=int(q.depth),
        reliability=_REL.get(q.reliability, "unknown"),
        durability=_DUR.get(q.durability, "unknown"),
        deadline=_qtime(q.deadline),
        lifespan=_qtime(q.lifespan),
        liveliness={1: "automatic", 3: "manual_by_topic", 0: "system_default"}.get(
            int(q.liveliness), "unknown"),
        liveliness_lease_duration=_qtime(q.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(q.avoid_ros_namespace_conventions),
    )


def qos_profile(p: QosProfileData) -> QoSProfile:
    """Profile data as an rclpy ``QoSProfile`` (KEEP_LAST)."""
    q = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=max(1, p.depth),
        reliability=ReliabilityPolicy.BEST_EFFORT if p.reliability == "best_effort"
        else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if p.durability == "transient_local"
        else DurabilityPolicy.VOLATILE,
    )
    if not p.lifespan.is_infinite:
        q.lifespan = Duration(nanoseconds=p.lifespan.to_ns())
    return q


def run_node(make_node: Callable[[StopFlag], Any], body: Callable[[Any], None],
             ros_args: list[str] | None, finish: Callable[[Any], None]) -> int:
    """Run a bag-tool node: signals to a :class:`StopFlag`, rclpy without its handlers.

    ``make_node(stop)`` builds the node, ``body(node)`` runs until done or
    ``stop.set``; ``finish(node)`` always runs (a second signal is ignored
    meanwhile), then the node is destroyed and rclpy shut down. Returns 0.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    stop = StopFlag()
    stop.install()
    rclpy.init(args=ros_args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = make_node(stop)
        body(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if node is not None:
            finish(node)
            node.destroy_node()
        rclpy.try_shutdown()
        sys.stderr.flush()
    return 0
