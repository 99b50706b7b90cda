"""Reading bags: messages, summary for ``info``, and recovery of truncated files (no rclpy).

:class:`BagReader` opens a bag directory (``metadata.yaml`` + MCAP file), a
directory with only an MCAP file, or an MCAP file. A finished file is read
through its index (messages in log-time order). A file without summary --
its recorder was killed -- is read record by record up to the last complete
and intact record (messages in file order, which is receive order).

:func:`reindex` recovers such a file like ``ros2 bag reindex`` (and
``mcap recover``): it copies every intact record into a new, finished MCAP
(schemas, channels with their QoS metadata, messages, chunk and message
indexes, summary) that replaces the old one, and rewrites ``metadata.yaml``.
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
from mcap.writer import Writer

from msl_sim.bag.errors import BagError
from msl_sim.bag.metadata import (
    METADATA_FILE,
    BagMetadata,
    TopicInfo,
    build_metadata,
    parse_metadata,
    read_metadata,
    serialized_metadata,
    write_metadata,
)
from msl_sim.bag.qos_yaml import load_profiles
from msl_sim.bag.schema import MessageDefinition
from msl_sim.bag.writer import COMPRESSIONS, LIBRARY, PROFILE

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


def find_bag_files(path: Path) -> tuple[Path, list[Path], BagMetadata | None]:
    """``(bag_dir, mcap_files, metadata or None)`` for a bag directory or an MCAP file."""
    path = Path(path)
    if path.is_file():
        if path.suffix != ".mcap":
            raise BagError(f"{path}: not an MCAP file (expected a bag directory or .mcap)")
        return path.parent, [path], None
    if not path.is_dir():
        raise BagError(f"{path}: no such bag directory or file")
    meta: BagMetadata | None = None
    if (path / METADATA_FILE).exists():
        try:
            meta = read_metadata(path)
        except BagError:
            meta = None  # a broken metadata.yaml does not stop us reading the data
    files: list[Path] = []
    if meta is not None:
        if meta.storage_identifier and meta.storage_identifier != "mcap":
            raise BagError(f"{path}: storage {meta.storage_identifier!r} is not supported "
                           "(only mcap)")
        files = [path / p for p in meta.relative_file_paths if (path / p).exists()]
    if not files:
        files = sorted(path.glob("*.mcap"))
    if not files:
        raise BagError(f"{path}: no .mcap file in the bag directory")
    return path, files, meta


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


@dataclass
class BagSummary:
    """What ``msl-bag info`` prints."""

    bag_dir: Path
    files: list[Path]
    size_bytes: int
    start_ns: int
    end_ns: int
    message_count: int
    topics: list[TopicInfo]
    indexed: bool
    note: str = ""
    metadata_version: int | None = None

    @property
    def duration_ns(self) -> int:
        """End minus start, ns."""
        return max(0, self.end_ns - self.start_ns)


class BagReader:
    """Read access to one bag (see module docstring).

    Args:
        path: bag directory or ``.mcap`` file.
    """

    def __init__(self, path: Path) -> None:
        self.bag_dir, self.files, self.metadata = find_bag_files(Path(path))
        self.path = self.files[0]
        if len(self.files) > 1:
            raise BagError(f"{self.bag_dir}: split bags ({len(self.files)} files) are not "
                           "supported")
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

    def topic(self, name: str) -> TopicInfo:
        """One topic by name."""
        for t in self.topics:
            if t.name == name:
                return t
        raise BagError(f"{self.bag_dir}: no topic {name!r} in the bag")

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

    def summary(self) -> BagSummary:
        """Summary for ``info``."""
        note = ""
        if not self.indexed:
            note = (f"unfinished file ({self._scan.error or 'no summary'}); "
                    f"run: msl-bag reindex {self.bag_dir}")
        return BagSummary(
            bag_dir=self.bag_dir,
            files=self.files,
            size_bytes=sum(p.stat().st_size for p in self.files),
            start_ns=self.start_ns,
            end_ns=self.end_ns,
            message_count=self.message_count,
            topics=self.topics,
            indexed=self.indexed,
            note=note,
            metadata_version=self.metadata.version if self.metadata else None,
        )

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
class ReindexResult:
    """Outcome of :func:`reindex`."""

    metadata: BagMetadata
    was_complete: bool
    recovered_messages: int
    dropped_bytes: int
    reason: str


def reindex(path: Path, *, compression: str = "none", keep_original: bool = False
            ) -> ReindexResult:  # fmt: skip
    """Rebuild a bag's MCAP index and summary and its ``metadata.yaml``.

    Every intact record up to the first truncated or corrupt one is copied
    into a new finished MCAP file (same topics, QoS metadata, schemas,
    timestamps and message order), which atomically replaces the old file
    (kept as ``<file>.orig`` with ``keep_original``). A finished file is
    rewritten too (its metadata.yaml regenerated from the data).
    """
    bag_dir, files, _meta = find_bag_files(Path(path))
    if len(files) != 1:
        raise BagError(f"{bag_dir}: expected one .mcap file, found {len(files)}")
    src = files[0]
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
    write_metadata(bag_dir, meta)
    return ReindexResult(
        metadata=meta,
        was_complete=res.complete,
        recovered_messages=meta.message_count,
        dropped_bytes=res.file_size - res.valid_bytes if not res.complete else 0,
        reason=res.error,
    )


def load_metadata_text(text: str) -> BagMetadata:
    """Parse ``metadata.yaml`` text (helper for tests and tools)."""
    import yaml

    return parse_metadata(yaml.safe_load(text))
