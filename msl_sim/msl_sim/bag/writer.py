"""MCAP bag writer: rosbag2-compatible bag directory, periodic chunk flush (no rclpy).

A bag is a directory ``<dir>/`` with ``metadata.yaml`` and one MCAP file
``<dir>/<basename(dir)>_0.mcap`` (profile ``ros2``), as ``ros2 bag record -s
mcap`` writes it:

* one schema per message type (``ros2msg``, see :mod:`msl_sim.bag.schema`);
* one channel per topic, message encoding ``cdr``, channel metadata
  ``offered_qos_profiles`` (YAML string) and ``topic_type_hash``;
* messages with log time = receive time and publish time = the publisher's
  source timestamp, in chunks (uncompressed by default, as rosbag2) with
  message indexes, then the summary (schemas, channels, statistics, chunk
  indexes) and a ``rosbag2`` metadata record holding the bag metadata.

Crash safety: the current chunk is closed and written out at least every
``flush_period_s`` (default 0.5 s of the writer's clock). A process killed
with SIGKILL therefore loses at most the messages of the last flush period;
the file then has no summary and no ``metadata.yaml`` exists yet (it is
written by :meth:`BagWriter.close`): :func:`msl_sim.bag.reader.reindex`
(``msl-bag reindex``) rebuilds both, and :class:`msl_sim.bag.reader.BagReader`
reads such a file as it is.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from mcap.writer import CompressionType, Writer

from msl_sim.bag.errors import BagError
from msl_sim.bag.metadata import (
    METADATA_FILE,
    BagMetadata,
    TopicInfo,
    build_metadata,
    serialized_metadata,
    write_metadata,
)
from msl_sim.bag.qos_yaml import QosProfileData, dump_profiles
from msl_sim.bag.schema import DefinitionSource, MessageDefinition

PROFILE = "ros2"
LIBRARY = "msl-bag (mcap python)"
COMPRESSIONS = {"none": CompressionType.NONE, "zstd": CompressionType.ZSTD,
                "lz4": CompressionType.LZ4}  # fmt: skip
DEFAULT_CHUNK_SIZE = 1024 * 1024
DEFAULT_FLUSH_PERIOD_S = 0.5


def bag_file_name(bag_dir: Path) -> str:
    """Name of the (first) MCAP file of a bag directory: ``<basename>_0.mcap``."""
    return f"{Path(bag_dir).resolve().name}_0.mcap"


def prepare_bag_dir(bag_dir: Path, overwrite: bool = False) -> Path:
    """Create the bag directory; refuse an existing non-empty one unless ``overwrite``."""
    bag_dir = Path(bag_dir)
    if bag_dir.exists():
        if not bag_dir.is_dir():
            raise BagError(f"{bag_dir}: exists and is not a directory")
        if any(bag_dir.iterdir()):
            if not overwrite:
                raise BagError(f"{bag_dir}: output directory exists and is not empty")
            for name in (METADATA_FILE, bag_file_name(bag_dir)):
                (bag_dir / name).unlink(missing_ok=True)
    bag_dir.mkdir(parents=True, exist_ok=True)
    return bag_dir


class BagWriter:
    """Writes one rosbag2 MCAP bag.

    Args:
        bag_dir: bag directory (created; must not exist or be empty).
        compression: chunk compression, ``none`` (default, like rosbag2), ``zstd``, ``lz4``.
        chunk_size: bytes after which a chunk is closed regardless of time.
        flush_period_s: a chunk is closed and written out at least this often
            (seconds of ``clock``); 0 flushes after every message.
        clock: monotonic clock in seconds (injectable for tests).
        definitions: message definition source (defaults to ``AMENT_PREFIX_PATH``).
        overwrite: replace an existing bag in ``bag_dir``.
    """

    def __init__(
        self,
        bag_dir: Path,
        *,
        compression: str = "none",
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        flush_period_s: float = DEFAULT_FLUSH_PERIOD_S,
        clock: Callable[[], float] = time.monotonic,
        definitions: DefinitionSource | None = None,
        overwrite: bool = False,
    ) -> None:
        if compression not in COMPRESSIONS:
            raise BagError(f"compression: expected one of {sorted(COMPRESSIONS)}, got "
                           f"{compression!r}")
        if chunk_size <= 0:
            raise BagError("chunk_size: must be positive")
        if flush_period_s < 0:
            raise BagError("flush_period_s: must be >= 0")
        self.bag_dir = prepare_bag_dir(bag_dir, overwrite)
        self.file_name = bag_file_name(self.bag_dir)
        self.path = self.bag_dir / self.file_name
        self.compression = compression
        self.flush_period_s = flush_period_s
        self._clock = clock
        self._definitions = definitions or DefinitionSource()
        self._stream = open(self.path, "wb")  # closed in close()
        self._mcap = Writer(
            self._stream,
            chunk_size=chunk_size,
            compression=COMPRESSIONS[compression],
            enable_crcs=True,
        )
        self._mcap.start(profile=PROFILE, library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self._topics: dict[int, TopicInfo] = {}
        self._by_name: dict[str, int] = {}
        self._start_ns: int | None = None
        self._end_ns: int | None = None
        self._last_flush = clock()
        self._dirty = False
        self._closed = False
        self.flush_count = 0

    # ------------------------------------------------------------------ topics
    def add_topic(
        self,
        name: str,
        type_name: str,
        offered_qos_profiles: Sequence[QosProfileData] = (),
        *,
        definition: MessageDefinition | None = None,
        type_hash: str | None = None,
        serialization_format: str = "cdr",
    ) -> int:
        """Register a topic (an MCAP channel; its schema on first use of the type).

        Returns the channel id to pass to :meth:`write`. Registering a topic
        twice returns the existing channel.
        """
        self._check_open()
        if name in self._by_name:
            return self._by_name[name]
        if type_name not in self._schemas:
            d = definition or self._definitions.full_text(type_name)
            self._schemas[type_name] = self._mcap.register_schema(
                name=type_name, encoding=d.encoding, data=d.data
            )
        if type_hash is None:
            type_hash = self._definitions.type_hash(type_name)
        profiles = list(offered_qos_profiles)
        channel_id = self._mcap.register_channel(
            topic=name,
            message_encoding=serialization_format,
            schema_id=self._schemas[type_name],
            metadata={
                "offered_qos_profiles": dump_profiles(profiles),
                "topic_type_hash": type_hash,
            },
        )
        self._topics[channel_id] = TopicInfo(
            name=name,
            type=type_name,
            offered_qos_profiles=profiles,
            serialization_format=serialization_format,
            type_description_hash=type_hash,
        )
        self._by_name[name] = channel_id
        self._dirty = True
        return channel_id

    def channel_id(self, topic: str) -> int | None:
        """Channel id of a registered topic, or None."""
        return self._by_name.get(topic)

    @property
    def topics(self) -> list[TopicInfo]:
        """Registered topics with their message counts so far."""
        return list(self._topics.values())

    @property
    def message_count(self) -> int:
        """Messages written so far."""
        return sum(t.message_count for t in self._topics.values())

    # ---------------------------------------------------------------- messages
    def write(
        self,
        channel_id: int,
        data: bytes,
        log_time_ns: int,
        publish_time_ns: int | None = None,
        sequence: int = 0,
    ) -> None:
        """Append one serialized message.

        Args:
            channel_id: from :meth:`add_topic`.
            data: CDR bytes.
            log_time_ns: receive time, ns (node clock: sim time under use_sim_time).
            publish_time_ns: publisher's send time, ns; defaults to ``log_time_ns``.
            sequence: publisher's sequence number (0 if unknown).
        """
        topic = self._topics.get(channel_id)
        if topic is None:
            raise BagError(f"write: unknown channel id {channel_id}")
        self._check_open()
        log_time_ns = max(0, int(log_time_ns))
        self._mcap.add_message(
            channel_id=channel_id,
            log_time=log_time_ns,
            data=data,
            publish_time=log_time_ns if publish_time_ns is None else max(0, int(publish_time_ns)),
            sequence=int(sequence) & 0xFFFFFFFF,
        )
        topic.message_count += 1
        if self._start_ns is None or log_time_ns < self._start_ns:
            self._start_ns = log_time_ns
        if self._end_ns is None or log_time_ns > self._end_ns:
            self._end_ns = log_time_ns
        self._dirty = True
        if self._clock() - self._last_flush >= self.flush_period_s:
            self.flush()

    def flush_if_due(self) -> bool:
        """Flush when the flush period has passed since the last flush; True if flushed."""
        if self._closed or self._clock() - self._last_flush < self.flush_period_s:
            return False
        self.flush()
        return True

    def flush(self) -> None:
        """Close the current chunk, write it and its message indexes out to the file.

        Data reaches the operating system (survives SIGKILL), not necessarily
        the disk (no fsync).
        """
        self._check_open()
        self._last_flush = self._clock()
        if not self._dirty:
            return
        self._mcap.flush()
        self._dirty = False
        self.flush_count += 1

    def _compression_tag(self) -> str:
        return "" if self.compression == "none" else self.compression

    def metadata(self) -> BagMetadata:
        """Metadata of everything written so far."""
        return build_metadata(self.file_name, self.topics, self._start_ns, self._end_ns,
                              self._compression_tag())

    # ------------------------------------------------------------------- close
    def close(self) -> BagMetadata:
        """Finish the file (last chunk, summary, indexes, footer) and write ``metadata.yaml``.

        Idempotent; returns the final metadata.
        """
        meta = self.metadata()
        if self._closed:
            return meta
        self._closed = True
        self._mcap.flush()
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": serialized_metadata(meta)})
        self._mcap.finish()
        self._stream.flush()
        os.fsync(self._stream.fileno())
        self._stream.close()
        write_metadata(self.bag_dir, meta)
        return meta

    @property
    def closed(self) -> bool:
        """True after :meth:`close`."""
        return self._closed

    def _check_open(self) -> None:
        if self._closed:
            raise BagError(f"{self.path}: writer is closed")

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
