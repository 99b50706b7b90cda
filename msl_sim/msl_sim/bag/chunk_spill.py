"""Keep an ``mcap`` writer's chunk indexes in a temporary file instead of in memory (no rclpy).

``mcap.writer.Writer`` keeps one ``ChunkIndex`` object per chunk it wrote,
for the summary it writes at ``finish()``. A recorder that closes a chunk
every ``flush_period_s`` for crash safety therefore grows by one index per
flush: measured ≈ 4 KiB each with 84 channels (a ``dict`` of channel id →
offset per chunk), +16 MiB over a 10,000-tick, 8-robot soak (4,009 chunks).

:class:`ChunkIndexSpill` moves every finished index out of the writer as
soon as it exists, serialised exactly as ``ChunkIndex.write`` would write it
into the summary, into an anonymous temporary file, and hands the bytes back
to the writer in one piece just before ``finish()``. The file written is
byte-for-byte the one the plain writer writes (tested), and the writer's
memory no longer grows with the number of chunks.

It relies on one private attribute of ``mcap`` 1.6.0 (pinned in
``ros2_ws/requirements-py.txt``): the writer's list of chunk indexes. When it
is missing (another ``mcap`` version) the spill is disabled
(:attr:`ChunkIndexSpill.enabled` is False) and the writer works as before;
a unit test fails on such a version so the pin is revisited.
"""

from __future__ import annotations

import tempfile
from typing import IO, Any

from mcap.data_stream import RecordBuilder
from mcap.writer import Writer

#: Name-mangled attribute of ``mcap.writer.Writer`` holding its ``ChunkIndex`` list.
CHUNK_INDEX_ATTRIBUTE = "_Writer__chunk_indices"


class _SpilledIndexes:
    """Stands in the writer's index list at finish: writes the spilled records in one go."""

    __slots__ = ("_file",)

    def __init__(self, file: IO[bytes]) -> None:
        self._file = file

    def write(self, stream: RecordBuilder) -> None:
        """Append every spilled ``ChunkIndex`` record, in order, to the summary being built."""
        self._file.seek(0)
        stream.write(self._file.read())


class ChunkIndexSpill:
    """Moves an ``mcap`` writer's chunk indexes to a temporary file as they appear.

    Args:
        writer: a started ``mcap.writer.Writer``.

    Call :meth:`spill` after anything that may have closed a chunk
    (``add_message``, ``flush``) and :meth:`restore` right before
    ``writer.finish()``; :meth:`close` drops the temporary file.
    """

    def __init__(self, writer: Writer) -> None:
        self._writer = writer
        indexes = getattr(writer, CHUNK_INDEX_ATTRIBUTE, None)
        self.enabled = isinstance(indexes, list)
        self._indexes: list[Any] = indexes if self.enabled else []
        self._file: IO[bytes] | None = tempfile.TemporaryFile() if self.enabled else None
        self._builder = RecordBuilder()
        #: Number of chunk indexes moved to the temporary file so far.
        self.count = 0

    @property
    def in_memory(self) -> int:
        """Chunk indexes the writer still holds in memory (0 right after :meth:`spill`)."""
        return len(self._indexes)

    def spill(self) -> int:
        """Move the writer's pending chunk indexes to the temporary file; returns how many."""
        if not self._indexes or self._file is None:
            return 0
        for index in self._indexes:
            index.write(self._builder)
        self._file.write(self._builder.end())
        n = len(self._indexes)
        self._indexes.clear()
        self.count += n
        return n

    def restore(self) -> None:
        """Hand every index back to the writer (as one record block) for its summary."""
        if self._file is None:
            return
        self.spill()
        if self.count:
            self._indexes.append(_SpilledIndexes(self._file))

    def close(self) -> None:
        """Drop the temporary file (after ``writer.finish()``)."""
        if self._file is not None:
            self._file.close()
            self._file = None
        self._indexes = []
