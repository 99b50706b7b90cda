"""``msl-bag record``: the recorder node (thin rclpy shell around :class:`BagWriter`).

* Discovers topics every ``discovery_period_s`` (wall/steady clock) and
  subscribes to each selected topic as soon as it has a publisher, so topics
  that appear later are picked up.
* Each subscription is raw (CDR bytes, never deserialized), KEEP_LAST with a
  deep queue (``qos_depth``, default 1000) for zero loss in bursts, and
  requests reliability / durability matched to the publishers' offers
  (rosbag2's rule: reliable / transient local when every publisher offers
  it, so a latched ``/map`` published before the recorder started is
  captured). If a publisher appears later whose offer is incompatible with
  the subscription (best effort, or volatile against a transient-local
  request), the subscription is recreated (checked about once a second)
  with the weaker request and volatile, so latched history is not recorded
  twice; messages in flight during the switch may be lost.
* Log time = the node clock when the message is taken (sim time under
  ``--use-sim-time``); publish time = the DDS source timestamp from the
  rclpy ``MessageInfo`` (the publisher's wall clock, as rosbag2), falling
  back to the log time when the middleware gives none; sequence = the
  publication sequence number.
* The callback drains every message already queued on its subscription, so
  the executor's per-wake-up cost is paid once per burst, not per message.
* Chunks are written out at least every ``flush_period_s``; SIGINT / SIGTERM
  (or ``--max-duration``) finish the file (index, summary) and write
  ``metadata.yaml``.
"""

from __future__ import annotations

import importlib
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from msl_sim.bag.errors import BagError
from msl_sim.bag.qos_yaml import QosProfileData, QosTime, request_for_offers
from msl_sim.bag.topics import TopicFilter
from msl_sim.bag.writer import DEFAULT_CHUNK_SIZE, DEFAULT_FLUSH_PERIOD_S, BagWriter


@dataclass
class RecordOptions:
    """Options of ``msl-bag record`` (see ``msl-bag record --help``)."""

    output: Path
    topics: list[str] = field(default_factory=list)
    regex: str | None = None
    exclude: str | None = None
    all_topics: bool = False
    include_hidden: bool = False
    use_sim_time: bool = False
    max_duration_s: float | None = None
    compression: str = "none"
    chunk_size: int = DEFAULT_CHUNK_SIZE
    flush_period_s: float = DEFAULT_FLUSH_PERIOD_S
    discovery_period_s: float = 0.1
    qos_depth: int = 1000
    node_name: str = "msl_bag_recorder"
    overwrite: bool = False

    def validate(self) -> None:
        """Raise :class:`BagError` naming the first bad option."""
        if self.max_duration_s is not None and not self.max_duration_s > 0:
            raise BagError("max_duration: must be > 0 seconds")
        if not self.flush_period_s > 0:
            raise BagError("flush_period: must be > 0 seconds")
        if not self.discovery_period_s > 0:
            raise BagError("discovery_period: must be > 0 seconds")
        if self.qos_depth < 1:
            raise BagError("qos_depth: must be >= 1")


def import_message_type(type_name: str) -> Any:
    """The Python class of ``pkg/msg/Type`` (or ``pkg/srv/Type_Event`` ...)."""
    parts = type_name.split("/")
    if len(parts) < 2:
        raise ImportError(f"invalid type name {type_name!r}")
    module = importlib.import_module(".".join(parts[:-1]))
    return getattr(module, parts[-1])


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


@dataclass
class _Recorded:
    """State of one recorded topic."""

    name: str
    type_name: str
    msg_type: Any
    channel_id: int
    reliable: bool
    transient: bool
    sub: Any = None
    received: int = 0


class RecorderNode(Node):
    """Records the selected topics to one MCAP bag (see module docstring)."""

    def __init__(self, opts: RecordOptions) -> None:
        opts.validate()
        super().__init__(
            opts.node_name,
            parameter_overrides=[Parameter("use_sim_time", value=bool(opts.use_sim_time))],
        )
        self.opts = opts
        self.filter = TopicFilter(
            tuple(opts.topics), opts.regex, opts.exclude, opts.all_topics, opts.include_hidden
        )
        self.writer = BagWriter(
            opts.output,
            compression=opts.compression,
            chunk_size=opts.chunk_size,
            flush_period_s=opts.flush_period_s,
            overwrite=opts.overwrite,
        )
        self.recorded: dict[str, _Recorded] = {}
        self._ignored: set[str] = set()
        self._clock = self.get_clock()
        self.stop_requested = False
        self._passes = 0
        self._t_start = time.monotonic()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(opts.discovery_period_s, self.discover, clock=steady)
        self.create_timer(min(0.1, max(opts.flush_period_s / 2, 0.01)),
                          self.writer.flush_if_due, clock=steady)
        if opts.max_duration_s is not None:
            self.create_timer(0.05, self._check_duration, clock=steady)
        self.get_logger().info(f"recording to {self.writer.path}")
        self.discover()

    # ---------------------------------------------------------------- discovery
    def discover(self) -> None:
        """Subscribe to selected topics that have publishers; adapt QoS to new offers.

        Offers of already recorded topics are re-checked about once a second.
        """
        self._passes += 1
        recheck = self._passes % max(1, round(1.0 / self.opts.discovery_period_s)) == 0
        for name, types in self.get_topic_names_and_types():
            if name in self._ignored:
                continue
            rec = self.recorded.get(name)
            if rec is not None:
                if recheck:
                    self._maybe_downgrade(rec)
                continue
            if not self.filter.matches(name):
                continue
            if len(types) != 1:
                self.get_logger().warning(f"{name}: several types {types}, not recorded")
                self._ignored.add(name)
                continue
            infos = self.get_publishers_info_by_topic(name)
            if not infos:
                continue  # no publisher yet: subscribe when one appears
            self._subscribe(name, types[0], infos)

    def _subscribe(self, name: str, type_name: str, infos: list[Any]) -> None:
        try:
            msg_type = import_message_type(type_name)
        except (ImportError, AttributeError) as exc:
            self.get_logger().warning(f"{name}: cannot import {type_name} ({exc}), not recorded")
            self._ignored.add(name)
            return
        offers = [profile_data(i.qos_profile) for i in infos]
        reliable, transient = request_for_offers(offers)
        type_hash = str(infos[0].topic_type_hash) if infos[0].topic_type_hash else None
        if type_hash is not None and not type_hash.startswith("RIHS"):
            type_hash = None
        cid = self.writer.add_topic(name, type_name, offers, type_hash=type_hash)
        rec = _Recorded(name, type_name, msg_type, cid, reliable, transient)
        self._create_sub(rec)
        self.recorded[name] = rec
        self.get_logger().info(
            f"subscribed to {name} [{type_name}] "
            f"{'reliable' if reliable else 'best_effort'}/"
            f"{'transient_local' if transient else 'volatile'}"
        )

    def _create_sub(self, rec: _Recorded) -> None:
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=self.opts.qos_depth,
            reliability=ReliabilityPolicy.RELIABLE if rec.reliable
            else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if rec.transient
            else DurabilityPolicy.VOLATILE,
        )
        rec.sub = self.create_subscription(
            rec.msg_type, rec.name, self._make_callback(rec), qos, raw=True
        )

    def _maybe_downgrade(self, rec: _Recorded) -> None:
        if not (rec.reliable or rec.transient):
            return
        infos = self.get_publishers_info_by_topic(rec.name)
        if not infos:
            return
        reliable, transient = request_for_offers([profile_data(i.qos_profile) for i in infos])
        if not ((rec.reliable and not reliable) or (rec.transient and not transient)):
            return
        # The new subscription is volatile even if every publisher is still transient
        # local: a new transient-local subscription would receive the latched history
        # again (duplicates in the bag).
        rec.reliable = rec.reliable and reliable
        rec.transient = False
        self.get_logger().warning(
            f"{rec.name}: a publisher offers weaker QoS; re-subscribing "
            f"{'reliable' if rec.reliable else 'best_effort'}/volatile"
        )
        self.destroy_subscription(rec.sub)
        self._create_sub(rec)

    # ----------------------------------------------------------------- messages
    def _make_callback(self, rec: _Recorded) -> Any:
        writer, cid = self.writer, rec.channel_id
        # The node clock's handle (ROS time: sim time under use_sim_time); reading it
        # directly avoids building an rclpy Time per message.
        get_now = self._clock.handle.get_now

        def on_message(data: bytes, info: dict[str, Any]) -> None:
            sub = rec.sub
            n = 0
            while True:
                writer.write(cid, data, get_now().nanoseconds, info.get("source_timestamp") or None,
                             info.get("publication_sequence_number") or 0)
                n += 1
                # Drain what is already queued (cheaper than one executor wake-up each).
                try:
                    with sub.handle:
                        taken = sub.handle.take_message(rec.msg_type, True)
                except Exception:  # subscription destroyed meanwhile
                    taken = None
                if taken is None:
                    break
                data, info = taken
            rec.received += n

        return on_message

    def _check_duration(self) -> None:
        if time.monotonic() - self._t_start >= float(self.opts.max_duration_s or 0):
            self.stop_requested = True

    # -------------------------------------------------------------------- close
    def close(self) -> None:
        """Finish the bag (idempotent) and log a one-line summary."""
        if self.writer.closed:
            return
        meta = self.writer.close()
        print(
            f"[msl-bag] recorded {meta.message_count} messages on {len(meta.topics)} topics "
            f"({meta.duration_ns / 1e9:.2f} s) to {self.writer.bag_dir}",
            file=sys.stderr,
        )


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


def run(opts: RecordOptions, ros_args: list[str] | None = None) -> int:
    """Record until SIGINT / SIGTERM / max duration; returns the exit code."""
    stop = StopFlag()
    stop.install()
    rclpy.init(args=ros_args, signal_handler_options=SignalHandlerOptions.NO)
    node: RecorderNode | None = None
    try:
        node = RecorderNode(opts)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok() and not node.stop_requested and not stop.set:
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        # A second signal must not interrupt writing the index.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if node is not None:
            node.close()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def main(args: list[str] | None = None) -> int:
    """Entry point (``msl-bag record`` is the usual way: see :mod:`msl_sim.bag.cli`)."""
    from msl_sim.bag.cli import main as cli_main

    return cli_main(["record", *(args if args is not None else sys.argv[1:])])
