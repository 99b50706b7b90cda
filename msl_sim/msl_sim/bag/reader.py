"""Reading bags: messages, summary for ``info``, and recovery of truncated files (no rclpy).

:class:`BagReader` opens a bag directory (``metadata.yaml`` + MCAP files), a
directory with only MCAP files, or one MCAP file. A bag may have several
files (split by ``msl-bag record -d/-b``, or continued by a restarted
recorder with ``--resume``): topics are merged by name, counts summed, and
messages of all files come in one log-time order. A finished file is read
through its index; a file without summary -- its recorder was killed -- is
read record by record up to the last complete and intact record
(:mod:`msl_sim.bag.mcapfile`).

:func:`reindex` recovers a bag like ``ros2 bag reindex`` (and ``mcap
recover``): every file is rewritten from its intact records into a finished
MCAP (schemas, channels with their QoS metadata, messages, chunk and message
indexes, summary) that replaces it, and ``metadata.yaml`` is rebuilt.
"""

from __future__ import annotations

import heapq
import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

from msl_sim.bag.errors import BagError
from msl_sim.bag.mcapfile import (  # noqa: F401  (re-exported: the bag reading API)
    MCAP_MAGIC,
    BagMessage,
    McapFile,
    ScanResult,
    iter_records,
    recover_file,
    scan,
)
from msl_sim.bag.metadata import (
    METADATA_FILE,
    BagMetadata,
    TopicInfo,
    merge_metadata,
    parse_metadata,
    read_metadata,
    write_metadata,
)
from msl_sim.bag.schema import MessageDefinition

_INDEX = re.compile(r"_(\d+)\.mcap$")


def file_index(path: Path) -> int:
    """The split index of ``<name>_<k>.mcap`` (k), -1 if the name has none."""
    m = _INDEX.search(Path(path).name)
    return int(m.group(1)) if m else -1


def find_bag_files(path: Path) -> tuple[Path, list[Path], BagMetadata | None]:
    """``(bag_dir, mcap_files, metadata or None)`` for a bag directory or an MCAP file.

    The files are those ``metadata.yaml`` lists plus any other ``*.mcap`` in the
    directory (a restarted recorder's file not yet in the metadata), in split
    index order (``bag_2.mcap`` before ``bag_10.mcap``).
    """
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
    if meta is not None and meta.storage_identifier and meta.storage_identifier != "mcap":
        raise BagError(f"{path}: storage {meta.storage_identifier!r} is not supported "
                       "(only mcap)")
    listed = [path / p for p in meta.relative_file_paths] if meta is not None else []
    files = {p for p in listed if p.exists()} | set(path.glob("*.mcap"))
    if not files:
        raise BagError(f"{path}: no .mcap file in the bag directory")
    return path, sorted(files, key=lambda p: (file_index(p), p.name)), meta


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
    """Read access to one bag of one or more files (see module docstring).

    Args:
        path: bag directory or ``.mcap`` file.
    """

    def __init__(self, path: Path) -> None:
        self.bag_dir, self.files, self.metadata = find_bag_files(Path(path))
        self.path = self.files[0]
        self.parts = [McapFile(p) for p in self.files]
        self.indexed = all(f.indexed for f in self.parts)

    @property
    def topics(self) -> list[TopicInfo]:
        """Topics with type, offered QoS and message count (all files), first-seen order."""
        return merge_metadata([f.metadata() for f in self.parts]).topics

    def topic(self, name: str) -> TopicInfo:
        """One topic by name."""
        for t in self.topics:
            if t.name == name:
                return t
        raise BagError(f"{self.bag_dir}: no topic {name!r} in the bag")

    def definitions(self) -> dict[str, MessageDefinition]:
        """Message definition (schema) per type name."""
        out: dict[str, MessageDefinition] = {}
        for f in self.parts:
            for name, d in f.definitions().items():
                out.setdefault(name, d)
        return out

    @property
    def start_ns(self) -> int:
        """Log time of the first message (0 for an empty bag)."""
        starts = [f.start_ns for f in self.parts if f.message_count]
        return min(starts) if starts else 0

    @property
    def end_ns(self) -> int:
        """Log time of the last message (0 for an empty bag)."""
        ends = [f.end_ns for f in self.parts if f.message_count]
        return max(ends) if ends else 0

    @property
    def message_count(self) -> int:
        """Number of messages in all files."""
        return sum(f.message_count for f in self.parts)

    def summary(self) -> BagSummary:
        """Summary for ``info``."""
        broken = [f"{f.path.name}: {f.note}" for f in self.parts if not f.indexed]
        note = (f"unfinished file ({'; '.join(broken)}); run: msl-bag reindex {self.bag_dir}"
                if broken else "")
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

    def messages(
        self,
        topics: Iterable[str] | None = None,
        start_ns: int | None = None,
        end_ns: int | None = None,
    ) -> Iterator[BagMessage]:
        """Messages with ``start_ns <= log time < end_ns`` on ``topics`` (None: all).

        Log-time order over all files (file order first on equal times); within
        an unfinished file, file (receive) order.
        """
        wanted = list(topics) if topics is not None else None
        streams = [f.messages(wanted, start_ns, end_ns) for f in self.parts]
        if len(streams) == 1:
            yield from streams[0]
            return
        yield from _merge(streams)


def _merge(streams: list[Iterator[BagMessage]]) -> Iterator[BagMessage]:
    """Merge per-file message streams by log time (ties: earlier file first)."""
    heap: list[tuple[int, int, int, BagMessage]] = []
    seq = 0
    for k, s in enumerate(streams):
        m = next(s, None)
        if m is not None:
            heap.append((m.log_time_ns, k, seq, m))
            seq += 1
    heapq.heapify(heap)
    while heap:
        _t, k, _s, m = heapq.heappop(heap)
        yield m
        nxt = next(streams[k], None)
        if nxt is not None:
            heapq.heappush(heap, (nxt.log_time_ns, k, seq, nxt))
            seq += 1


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
    """Rebuild the index and summary of every file of a bag, and its ``metadata.yaml``.

    Each file: see :func:`msl_sim.bag.mcapfile.recover_file` (kept as
    ``<file>.orig`` with ``keep_original``). ``was_complete`` is True when no
    file was unfinished; ``reason`` says why the others were.
    """
    bag_dir, files, _meta = find_bag_files(Path(path))
    results = [recover_file(f, compression=compression, keep_original=keep_original)
               for f in files]
    meta = merge_metadata([r.metadata for r in results],
                          "" if compression == "none" else compression)
    write_metadata(bag_dir, meta)
    return ReindexResult(
        metadata=meta,
        was_complete=all(r.was_complete for r in results),
        recovered_messages=meta.message_count,
        dropped_bytes=sum(r.dropped_bytes for r in results),
        reason="; ".join(f"{f.name}: {r.reason}" for f, r in zip(files, results, strict=True)
                         if r.reason),
    )


def load_metadata_text(text: str) -> BagMetadata:
    """Parse ``metadata.yaml`` text (helper for tests and tools)."""
    import yaml

    return parse_metadata(yaml.safe_load(text))
