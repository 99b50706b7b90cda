"""MCAP bag writer: rosbag2-compatible bag directory, periodic chunk flush, splitting (no rclpy).

A bag is a directory ``<dir>/`` with ``metadata.yaml`` and MCAP files
``<dir>/<basename(dir)>_<k>.mcap`` (profile ``ros2``), as ``ros2 bag record -s
mcap`` writes it:

* one schema per message type (``ros2msg``, see :mod:`msl_sim.bag.schema`);
* one channel per topic, message encoding ``cdr``, channel metadata
  ``offered_qos_profiles`` (YAML string) and ``topic_type_hash``;
* messages with log time = receive time and publish time = the publisher's
  source timestamp, in chunks (zstd-compressed by default, like rosbag2's
  ``zstd_fast`` storage preset; ``none`` and ``lz4`` on request) with message
  indexes, then the summary (schemas, channels, statistics, chunk indexes) and
  a ``rosbag2`` metadata record holding the bag metadata.

Splitting (``ros2 bag record -d / -b``): a new file is started when the
current one spans ``max_file_duration_s`` of log time or has
``max_file_size`` bytes; every file is a complete MCAP with every topic's
channel. ``resume=True`` continues an existing bag (a recorder restarted
after a crash): its unfinished files are recovered first
(:func:`msl_sim.bag.mcapfile.recover_file`), then writing goes on in the next
file, and ``metadata.yaml`` lists them all.

Memory: the ``mcap`` writer keeps one index per chunk for the summary; those
are kept in a temporary file instead (:mod:`msl_sim.bag.chunk_spill`), so a
long recording's memory does not grow with its number of chunks.

Crash safety: the current chunk is closed and written out at least every
``flush_period_s`` (default 0.5 s of the writer's clock). A process killed
with SIGKILL therefore loses at most the messages of the last flush period;
the file then has no summary and ``metadata.yaml`` is missing or stale (it is
written by :meth:`BagWriter.close`): :func:`msl_sim.bag.reader.reindex`
(``msl-bag reindex``) rebuilds both, and :class:`msl_sim.bag.reader.BagReader`
reads such a file as it is.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from mcap.writer import Writer

from msl_sim.bag.chunk_spill import ChunkIndexSpill
from msl_sim.bag.errors import BagError
from msl_sim.bag.mcapfile import COMPRESSIONS, LIBRARY, PROFILE, McapFile, recover_file
from msl_sim.bag.metadata import (
    METADATA_FILE,
    BagMetadata,
    TopicInfo,
    build_metadata,
    merge_metadata,
    serialized_metadata,
    write_metadata,
)
from msl_sim.bag.qos_yaml import QosProfileData, dump_profiles
from msl_sim.bag.reader import file_index
from msl_sim.bag.schema import DefinitionSource, MessageDefinition

DEFAULT_CHUNK_SIZE = 1024 * 1024
DEFAULT_FLUSH_PERIOD_S = 0.5
DEFAULT_COMPRESSION = "zstd"


def bag_file_name(bag_dir: Path, index: int = 0) -> str:
    """Name of file ``index`` of a bag directory: ``<basename>_<index>.mcap``."""
    return f"{Path(bag_dir).resolve().name}_{index}.mcap"


def prepare_bag_dir(bag_dir: Path, overwrite: bool = False) -> Path:
    """Create the bag directory; refuse an existing non-empty one unless ``overwrite``."""
    bag_dir = Path(bag_dir)
    if bag_dir.exists():
        if not bag_dir.is_dir():
            raise BagError(f"{bag_dir}: exists and is not a directory")
        if any(bag_dir.iterdir()):
            if not overwrite:
                raise BagError(f"{bag_dir}: output directory exists and is not empty")
            (bag_dir / METADATA_FILE).unlink(missing_ok=True)
            for p in bag_dir.glob("*.mcap"):
                p.unlink()
    bag_dir.mkdir(parents=True, exist_ok=True)
    return bag_dir


@dataclass
class _Topic:
    """A registered topic: what every file's channel needs, and its count in this file."""

    info: TopicInfo  # message_count: this file's
    schema_type: str
    definition: MessageDefinition
    channel_id: int = 0  # in the current file


class BagWriter:
    """Writes one rosbag2 MCAP bag (one or more files).

    Args:
        bag_dir: bag directory (created; must not exist or be empty, unless
            ``overwrite`` or ``resume``).
        compression: chunk compression, ``zstd`` (default), ``lz4`` or ``none``.
        chunk_size: bytes after which a chunk is closed regardless of time.
        flush_period_s: a chunk is closed and written out at least this often
            (seconds of ``clock``); 0 flushes after every message.
        clock: monotonic clock in seconds (injectable for tests).
        definitions: message definition source (defaults to ``AMENT_PREFIX_PATH``).
        overwrite: replace an existing bag in ``bag_dir``.
        max_file_duration_s: start a new file when the current one spans this
            much log time (s); 0 = never.
        max_file_size: start a new file when the current one has this many
            bytes; 0 = never.
        resume: continue the bag already in ``bag_dir`` in a new file (its
            unfinished files are recovered first).
    """

    def __init__(
        self,
        bag_dir: Path,
        *,
        compression: str = DEFAULT_COMPRESSION,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        flush_period_s: float = DEFAULT_FLUSH_PERIOD_S,
        clock: Callable[[], float] = time.monotonic,
        definitions: DefinitionSource | None = None,
        overwrite: bool = False,
        max_file_duration_s: float = 0.0,
        max_file_size: int = 0,
        resume: bool = False,
    ) -> None:
        if compression not in COMPRESSIONS:
            raise BagError(f"compression: expected one of {sorted(COMPRESSIONS)}, got "
                           f"{compression!r}")
        if chunk_size <= 0:
            raise BagError("chunk_size: must be positive")
        if flush_period_s < 0:
            raise BagError("flush_period_s: must be >= 0")
        if max_file_duration_s < 0 or max_file_size < 0:
            raise BagError("max_file_duration / max_file_size: must be >= 0")
        self.compression = compression
        self.chunk_size = chunk_size
        self.flush_period_s = flush_period_s
        self.max_file_duration_ns = round(max_file_duration_s * 1e9)
        self.max_file_size = int(max_file_size)
        self._clock = clock
        self._definitions = definitions or DefinitionSource()
        self._done: list[BagMetadata] = []  # metadata of the finished files
        self.resumed_files = 0
        if resume and Path(bag_dir).is_dir() and any(Path(bag_dir).glob("*.mcap")):
            self.bag_dir = Path(bag_dir)
            index = self._take_over_files()
        else:
            self.bag_dir = prepare_bag_dir(bag_dir, overwrite)
            index = 0
        self._topics: list[_Topic] = []
        self._by_name: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self._closed = False
        self.flush_count = 0
        self._open_file(index)

    # ------------------------------------------------------------------- files
    def _take_over_files(self) -> int:
        """Recover and account for the files already in the bag; returns the next index."""
        files = sorted(self.bag_dir.glob("*.mcap"), key=lambda q: (file_index(q), q.name))
        for f in files:
            part = McapFile(f)
            if not part.indexed:
                recover_file(f, compression=self.compression)
                part = McapFile(f)
            self._done.append(part.metadata())
        self.resumed_files = len(files)
        return max(file_index(f) for f in files) + 1

    def _open_file(self, index: int) -> None:
        self.file_index = index
        self.file_name = bag_file_name(self.bag_dir, index)
        self.path = self.bag_dir / self.file_name
        if self.path.exists():
            raise BagError(f"{self.path}: exists (refusing to overwrite a bag file)")
        self._stream = open(self.path, "wb")  # closed in _finish_file()
        self._mcap = Writer(self._stream, chunk_size=self.chunk_size,
                            compression=COMPRESSIONS[self.compression], enable_crcs=True)
        self._mcap.start(profile=PROFILE, library=LIBRARY)
        self._spill = ChunkIndexSpill(self._mcap)  # bounded memory: chunk indexes on disk
        self._schemas = {}
        self._start_ns: int | None = None
        self._end_ns: int | None = None
        self._last_flush = self._clock()
        self._dirty = False
        for t in self._topics:
            t.info.message_count = 0
            self._register_channel(t)

    def _register_channel(self, t: _Topic) -> None:
        if t.schema_type not in self._schemas:
            self._schemas[t.schema_type] = self._mcap.register_schema(
                name=t.schema_type, encoding=t.definition.encoding, data=t.definition.data)
        t.channel_id = self._mcap.register_channel(
            topic=t.info.name,
            message_encoding=t.info.serialization_format,
            schema_id=self._schemas[t.schema_type],
            metadata={"offered_qos_profiles": dump_profiles(t.info.offered_qos_profiles),
                      "topic_type_hash": t.info.type_description_hash},
        )
        self._dirty = True

    def _file_metadata(self) -> BagMetadata:
        return build_metadata(self.file_name, [replace(t.info) for t in self._topics],
                              self._start_ns, self._end_ns)

    def _finish_file(self) -> None:
        """Finish the current file (last chunk, summary, rosbag2 metadata record, fsync)."""
        self._done.append(self._file_metadata())
        self._mcap.flush()
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": serialized_metadata(
            merge_metadata(self._done, self._compression_tag()))})
        self._spill.restore()
        self._mcap.finish()
        self._spill.close()
        self._stream.flush()
        os.fsync(self._stream.fileno())
        self._stream.close()

    def split(self) -> None:
        """Finish the current file and continue in the next one (``<name>_<k+1>.mcap``)."""
        self._check_open()
        self._finish_file()
        self._open_file(self.file_index + 1)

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
        """Register a topic (an MCAP channel in every file; its schema on first use of the type).

        Returns the topic id to pass to :meth:`write` (stable across files).
        Registering a topic twice returns the existing id.
        """
        self._check_open()
        if name in self._by_name:
            return self._by_name[name]
        d = definition or self._definitions.full_text(type_name)
        if type_hash is None:
            type_hash = self._definitions.type_hash(type_name)
        t = _Topic(TopicInfo(name=name, type=type_name,
                             offered_qos_profiles=list(offered_qos_profiles),
                             serialization_format=serialization_format,
                             type_description_hash=type_hash), type_name, d)
        self._register_channel(t)
        self._topics.append(t)
        self._by_name[name] = tid = len(self._topics)
        return tid

    def channel_id(self, topic: str) -> int | None:
        """Topic id of a registered topic, or None."""
        return self._by_name.get(topic)

    @property
    def topics(self) -> list[TopicInfo]:
        """Registered topics with their message counts so far (all files)."""
        return self.metadata().topics

    @property
    def message_count(self) -> int:
        """Messages written so far (all files, including resumed ones)."""
        return sum(m.message_count for m in self._done) + \
            sum(t.info.message_count for t in self._topics)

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
            channel_id: topic id from :meth:`add_topic`.
            data: CDR bytes.
            log_time_ns: receive time, ns (node clock: sim time under use_sim_time).
            publish_time_ns: publisher's send time, ns; defaults to ``log_time_ns``.
            sequence: publisher's sequence number (0 if unknown).
        """
        if not 0 < channel_id <= len(self._topics):
            raise BagError(f"write: unknown channel id {channel_id}")
        self._check_open()
        log_time_ns = max(0, int(log_time_ns))
        if self._start_ns is not None and (
                (self.max_file_duration_ns and log_time_ns - self._start_ns
                 >= self.max_file_duration_ns)
                or (self.max_file_size and self._stream.tell() >= self.max_file_size)):
            self.split()
        t = self._topics[channel_id - 1]
        self._mcap.add_message(
            channel_id=t.channel_id,
            log_time=log_time_ns,
            data=data,
            publish_time=log_time_ns if publish_time_ns is None else max(0, int(publish_time_ns)),
            sequence=int(sequence) & 0xFFFFFFFF,
        )
        if self._spill.in_memory:  # add_message closed a full chunk
            self._spill.spill()
        t.info.message_count += 1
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
        self._spill.spill()
        self._dirty = False
        self.flush_count += 1

    def _compression_tag(self) -> str:
        return "" if self.compression == "none" else self.compression

    def metadata(self) -> BagMetadata:
        """Metadata of everything written so far (all files)."""
        parts = self._done if self._closed else [*self._done, self._file_metadata()]
        return merge_metadata(parts, self._compression_tag())

    # ------------------------------------------------------------------- close
    def close(self) -> BagMetadata:
        """Finish the current file and write ``metadata.yaml``. Idempotent; returns the metadata."""
        if self._closed:
            return self.metadata()
        self._finish_file()
        self._closed = True
        meta = self.metadata()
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
