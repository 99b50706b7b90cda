"""Options of ``msl-bag record`` and ``msl-bag play`` (plain data, validated; no rclpy)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from msl_sim.bag.errors import BagError
from msl_sim.bag.topics import absolute
from msl_sim.bag.writer import DEFAULT_CHUNK_SIZE, DEFAULT_COMPRESSION, DEFAULT_FLUSH_PERIOD_S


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
    stop_after_s: float | None = None
    max_bag_duration_s: float = 0.0
    max_bag_size: int = 0
    resume: bool = False
    particles_every: int = 10
    compression: str = DEFAULT_COMPRESSION
    chunk_size: int = DEFAULT_CHUNK_SIZE
    flush_period_s: float = DEFAULT_FLUSH_PERIOD_S
    discovery_period_s: float = 0.1
    qos_depth: int = 1000
    node_name: str = "msl_bag_recorder"
    overwrite: bool = False

    def validate(self) -> None:
        """Raise :class:`BagError` naming the first bad option."""
        if self.stop_after_s is not None and not self.stop_after_s > 0:
            raise BagError("stop_after: must be > 0 seconds")
        if self.max_bag_duration_s < 0 or self.max_bag_size < 0:
            raise BagError("max_bag_duration / max_bag_size: must be >= 0")
        if self.particles_every < 0:
            raise BagError("particles_every: must be >= 0 (0 drops the particle clouds)")
        if not self.flush_period_s > 0:
            raise BagError("flush_period: must be > 0 seconds")
        if not self.discovery_period_s > 0:
            raise BagError("discovery_period: must be > 0 seconds")
        if self.qos_depth < 1:
            raise BagError("qos_depth: must be >= 1")


#: ``--message-order`` (rosbag2's names): pace and order by publish time or by log time.
MESSAGE_ORDERS = ("sent", "received")


@dataclass
class PlayOptions:
    """Options of ``msl-bag play`` (see ``msl-bag play --help``)."""

    bag: Path
    rate: float = 1.0
    loop: bool = False
    topics: list[str] | None = None
    regex: str | None = None
    exclude_regex: str | None = None
    exclude_topics: list[str] = field(default_factory=list)
    remap: list[str] = field(default_factory=list)  # "old:=new"
    message_order: str = "sent"  # sent (publish time) | received (log time)
    reorder_window_s: float = 10.0
    start_offset_s: float = 0.0
    clock_hz: float | None = None
    delay_s: float = 0.0
    wait_for_subscribers_s: float = 0.0
    keep_alive: bool = False
    node_name: str = "msl_bag_player"

    def validate(self) -> None:
        """Raise :class:`BagError` naming the first bad option."""
        if not self.rate > 0:
            raise BagError("rate: must be > 0")
        if self.start_offset_s < 0:
            raise BagError("start_offset: must be >= 0 seconds")
        if self.clock_hz is not None and not self.clock_hz > 0:
            raise BagError("clock: frequency must be > 0 Hz")
        if self.delay_s < 0:
            raise BagError("delay: must be >= 0 seconds")
        if self.wait_for_subscribers_s < 0:
            raise BagError("wait_for_subscribers: must be >= 0 seconds")
        if self.message_order not in MESSAGE_ORDERS:
            raise BagError(f"message_order: must be one of {list(MESSAGE_ORDERS)}")
        if self.reorder_window_s < 0:
            raise BagError("reorder_window: must be >= 0 seconds")
        self.remappings()

    def remappings(self) -> dict[str, str]:
        """``--remap old:=new ...`` as ``{"/old": "/new"}`` (absolute names)."""
        out = {}
        for r in self.remap:
            old, sep, new = r.partition(":=")
            if not sep or not old or not new:
                raise BagError(f"remap: expected OLD:=NEW, got {r!r}")
            out[absolute(old)] = absolute(new)
        return out


