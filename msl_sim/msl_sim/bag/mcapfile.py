"""One MCAP file of a bag: records, scanning, reading and recovery (no rclpy).

The per-file layer under :mod:`msl_sim.bag.reader` (which reads bags of one or
several files) and :mod:`msl_sim.bag.writer`:

* :func:`iter_records` / :func:`scan`: a record-by-record walk that stops
  quietly at the first truncated or corrupt record (a recorder killed with
  SIGKILL leaves such a file);
* :class:`McapFile`: topics, counts, time range and messages of one file,
  through its index when it is finished, by scanning otherwise;
* :func:`recover_file`: ``reindex`` of one file (every intact record copied
  into a new finished file that replaces it).
"""

from __future__ import annotations

import io
import os
import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Footer, Message, Metadata, Schema
from mcap.stream_reader import MAGIC_SIZE, breakup_chunk
from mcap.writer import CompressionType, Writer

from msl_sim.bag.errors import BagError
from msl_sim.bag.metadata import BagMetadata, TopicInfo, build_metadata, serialized_metadata
from msl_sim.bag.qos_yaml import load_profiles
from msl_sim.bag.schema import MessageDefinition

PROFILE = "ros2"
LIBRARY = "msl-bag (mcap python)"
#: MCAP chunk compressions; zstd is mcap's default level (3).
COMPRESSIONS = {"none": CompressionType.NONE, "zstd": CompressionType.ZSTD,
                "lz4": CompressionType.LZ4}  # fmt: skip


MCAP_MAGIC = b"\x89MCAP0\r\n"
_HEAD = struct.Struct("<BQ")


class BagMessage(NamedTuple):
    """One recorded message."""

    topic: str
    log_time_ns: int  # receive time
    publish_time_ns: int
    data: bytes  # CDR
    sequence: int
    channel_id: int


@dataclass
class ScanResult:
    """What a record-by-record scan of an MCAP file found."""

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    counts: dict[int, int] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int | None = None
    complete: bool = False  # footer reached
    valid_bytes: int = 0  # offset after the last intact record
    file_size: int = 0
    error: str = ""  # why the scan stopped early ("" if complete)


def _parse_record(opcode: int, body: bytes) -> list[object]:
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == Opcode.CHUNK:
        return list(breakup_chunk(Chunk.read(stream), validate_crc=True))
    if opcode == Opcode.MESSAGE:
        return [Message.read(stream, len(body))]
    if opcode == Opcode.SCHEMA:
        return [Schema.read(stream)]
    if opcode == Opcode.CHANNEL:
        return [Channel.read(stream)]
    if opcode == Opcode.METADATA:
        return [Metadata.read(stream)]
    if opcode == Opcode.FOOTER:
        return [Footer.read(stream)]
    return []  # header, indexes, statistics, attachments ...: not needed to rebuild


def iter_records(path: Path, result: ScanResult | None = None) -> Iterator[object]:
    """Schemas, channels, messages and metadata records of an MCAP file, in file order.

    Chunks are opened (their CRC checked). Reading stops quietly at the end
    of the data section, at the first truncated or corrupt record; ``result``
    (if given) tells where and why, and collects schemas, channels, counts
    and the log-time range.
    """
    res = result if result is not None else ScanResult()
    path = Path(path)
    res.file_size = size = path.stat().st_size
    with open(path, "rb") as f:
        if f.read(MAGIC_SIZE) != MCAP_MAGIC:
            raise BagError(f"{path}: not an MCAP file (bad magic)")
        pos = MAGIC_SIZE
        res.valid_bytes = pos
        while True:
            if pos + _HEAD.size > size:
                res.error = "truncated (no summary): the recorder did not finish the file"
                return
            f.seek(pos)
            opcode, length = _HEAD.unpack(f.read(_HEAD.size))
            if pos + _HEAD.size + length > size:
                res.error = f"truncated record at byte {pos}"
                return
            if opcode == Opcode.DATA_END:
                res.complete = True
                res.valid_bytes = pos + _HEAD.size + length
                return
            body = f.read(length)
            try:
                records = _parse_record(opcode, body)
            except (McapError, ValueError, struct.error, EOFError) as exc:
                res.error = f"corrupt record at byte {pos}: {exc}"
                return
            except Exception as exc:  # e.g. EndOfFile inside a cut chunk, decompression errors
                res.error = f"corrupt record at byte {pos}: {type(exc).__name__}: {exc}"
                return
            for rec in records:
                if isinstance(rec, Schema):
                    res.schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    res.channels[rec.id] = rec
                elif isinstance(rec, Message):
                    res.counts[rec.channel_id] = res.counts.get(rec.channel_id, 0) + 1
                    t = rec.log_time
                    res.start_ns = t if res.start_ns is None else min(res.start_ns, t)
                    res.end_ns = t if res.end_ns is None else max(res.end_ns, t)
                elif isinstance(rec, Footer):
                    res.complete = True
                yield rec
            pos += _HEAD.size + length
            res.valid_bytes = pos
            if res.complete:
                return


def scan(path: Path) -> ScanResult:
    """Scan a whole MCAP file record by record (see :func:`iter_records`)."""
    res = ScanResult()
    for _ in iter_records(path, res):
        pass
    return res


def _topic_from_channel(ch: Channel, schema: Schema | None, count: int) -> TopicInfo:
    try:
        qos = load_profiles(ch.metadata.get("offered_qos_profiles", ""))
    except BagError:
        qos = []
    return TopicInfo(
        name=ch.topic,
        type=schema.name if schema is not None else "",
        offered_qos_profiles=qos,
        serialization_format=ch.message_encoding,
        type_description_hash=ch.metadata.get("topic_type_hash", ""),
        message_count=count,
    )


class McapFile:
    """Read access to one MCAP file of a bag (finished: its index; unfinished: a scan)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._scan: ScanResult | None = None
        self._summary = None
        self.indexed = False
        with open(self.path, "rb") as f:
            try:
                summary = SeekingReader(f).get_summary()
            except Exception:  # no footer / corrupt summary: fall back to scanning
                summary = None
        if summary is not None and summary.statistics is not None:
            self.indexed = True
            self._summary = summary
        else:
            self._scan = scan(self.path)

    # -------------------------------------------------------------- structure
    def _schemas(self) -> dict[int, Schema]:
        return self._summary.schemas if self._summary is not None else self._scan.schemas

    def _channels(self) -> dict[int, Channel]:
        return self._summary.channels if self._summary is not None else self._scan.channels

    def _counts(self) -> dict[int, int]:
        if self._summary is not None:
            return dict(self._summary.statistics.channel_message_counts)
        return dict(self._scan.counts)

    @property
    def topics(self) -> list[TopicInfo]:
        """Topics (channels) with type, offered QoS and message count, in channel order."""
        schemas, counts = self._schemas(), self._counts()
        return [
            _topic_from_channel(ch, schemas.get(ch.schema_id), counts.get(cid, 0))
            for cid, ch in sorted(self._channels().items())
        ]

    def definitions(self) -> dict[str, MessageDefinition]:
        """Message definition (schema) per type name."""
        return {
            s.name: MessageDefinition(s.name, s.encoding, s.data.decode("utf-8", "replace"))
            for s in self._schemas().values()
        }

    @property
    def start_ns(self) -> int:
        """Log time of the first message (0 for an empty bag)."""
        if self._summary is not None:
            st = self._summary.statistics
            return int(st.message_start_time) if st.message_count else 0
        return self._scan.start_ns or 0

    @property
    def end_ns(self) -> int:
        """Log time of the last message (0 for an empty bag)."""
        if self._summary is not None:
            st = self._summary.statistics
            return int(st.message_end_time) if st.message_count else 0
        return self._scan.end_ns or 0

    @property
    def message_count(self) -> int:
        """Number of messages."""
        return sum(self._counts().values())

    @property
    def note(self) -> str:
        """Why the file is not indexed ("" when it is)."""
        return "" if self.indexed else (self._scan.error or "no summary")

    def metadata(self) -> BagMetadata:
        """This file's part of the bag metadata (topics, counts, time range)."""
        return build_metadata(self.path.name, self.topics, self.start_ns if self.message_count
                              else None, self.end_ns if self.message_count else None)

    # --------------------------------------------------------------- messages
    def messages(
        self,
        topics: Iterable[str] | None = None,
        start_ns: int | None = None,
        end_ns: int | None = None,
    ) -> Iterator[BagMessage]:
        """Messages with ``start_ns <= log time < end_ns`` on ``topics`` (None: all).

        Log-time order for a finished file; file (receive) order otherwise.
        """
        wanted = set(topics) if topics is not None else None
        if self._summary is not None:
            with open(self.path, "rb") as f:
                reader = SeekingReader(f)
                for _schema, ch, msg in reader.iter_messages(
                    topics=list(wanted) if wanted is not None else None,
                    starting_at=start_ns,
                    ending_before=end_ns,
                    log_time_order=True,
                ):
                    yield BagMessage(ch.topic, msg.log_time, msg.publish_time, msg.data,
                                     msg.sequence, ch.id)
            return
        channels: dict[int, Channel] = {}
        for rec in iter_records(self.path):
            if isinstance(rec, Channel):
                channels[rec.id] = rec
            elif isinstance(rec, Message):
                ch = channels.get(rec.channel_id)
                if ch is None or (wanted is not None and ch.topic not in wanted):
                    continue
                if start_ns is not None and rec.log_time < start_ns:
                    continue
                if end_ns is not None and rec.log_time >= end_ns:
                    continue
                yield BagMessage(ch.topic, rec.log_time, rec.publish_time, rec.data,
                                 rec.sequence, ch.id)


@dataclass
class FileRecovery:
    """Outcome of :func:`recover_file`."""

    metadata: BagMetadata
    was_complete: bool
    recovered_messages: int
    dropped_bytes: int
    reason: str


def recover_file(src: Path, *, compression: str = "none", keep_original: bool = False
                 ) -> FileRecovery:  # fmt: skip
    """Rebuild one MCAP file's index and summary (``reindex`` of one file).

    Every intact record up to the first truncated or corrupt one is copied
    into a new finished MCAP file (same topics, QoS metadata, schemas,
    timestamps and message order), which atomically replaces the old file
    (kept as ``<file>.orig`` with ``keep_original``). A finished file is
    rewritten too. ``metadata`` is this file's part of the bag metadata.
    """
    src = Path(src)
    tmp = src.with_name(src.name + ".reindex.tmp")
    res = ScanResult()
    schema_map: dict[int, int] = {}
    channel_map: dict[int, int] = {}
    channels: dict[int, Channel] = {}
    schemas: dict[int, Schema] = {}
    counts: dict[int, int] = {}
    start: int | None = None
    end: int | None = None
    with open(tmp, "wb") as out:
        w = Writer(out, compression=COMPRESSIONS[compression], enable_crcs=True)
        w.start(profile=PROFILE, library=LIBRARY)
        for rec in iter_records(src, res):
            if isinstance(rec, Schema):
                if rec.id not in schema_map:
                    schemas[rec.id] = rec
                    schema_map[rec.id] = w.register_schema(rec.name, rec.encoding, rec.data)
            elif isinstance(rec, Channel):
                if rec.id not in channel_map:
                    sid = schema_map.get(rec.schema_id, 0)
                    channels[rec.id] = rec
                    channel_map[rec.id] = w.register_channel(
                        rec.topic, rec.message_encoding, sid, dict(rec.metadata))
            elif isinstance(rec, Message):
                cid = channel_map.get(rec.channel_id)
                if cid is None:
                    continue  # message of a channel whose record was lost
                w.add_message(cid, rec.log_time, rec.data, rec.publish_time, rec.sequence)
                counts[cid] = counts.get(cid, 0) + 1
                start = rec.log_time if start is None else min(start, rec.log_time)
                end = rec.log_time if end is None else max(end, rec.log_time)
        topics = [
            _topic_from_channel(ch, schemas.get(ch.schema_id), counts.get(channel_map[old], 0))
            for old, ch in sorted(channels.items(), key=lambda kv: channel_map[kv[0]])
        ]
        meta = build_metadata(src.name, topics, start, end,
                              "" if compression == "none" else compression)
        w.flush()
        w.add_metadata("rosbag2", {"serialized_metadata": serialized_metadata(meta)})
        w.finish()
        out.flush()
        os.fsync(out.fileno())
    if keep_original:
        os.replace(src, src.with_name(src.name + ".orig"))
    os.replace(tmp, src)
    return FileRecovery(
        metadata=meta,
        was_complete=res.complete,
        recovered_messages=meta.message_count,
        dropped_bytes=res.file_size - res.valid_bytes if not res.complete else 0,
        reason=res.error,
    )
