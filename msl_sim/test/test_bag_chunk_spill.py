"""Chunk indexes kept on disk: same file bytes, no memory growth with the number of chunks."""

from __future__ import annotations

import io
import tracemalloc

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from msl_sim.bag.chunk_spill import ChunkIndexSpill
from msl_sim.bag.reader import BagReader
from msl_sim.bag.writer import BagWriter

N_CHANNELS = 24


def _write_raw(n_chunks: int, spill: bool) -> tuple[bytes, int]:
    """MCAP with ``n_chunks`` one-round chunks on N_CHANNELS channels: (bytes, indexes held)."""
    out = io.BytesIO()
    w = Writer(out, chunk_size=1 << 20, compression=CompressionType.ZSTD, enable_crcs=True)
    w.start(profile="ros2", library="test")
    sid = w.register_schema(name="std_msgs/msg/String", encoding="ros2msg", data=b"string data")
    chans = [w.register_channel(topic=f"/t{c}", message_encoding="cdr", schema_id=sid)
             for c in range(N_CHANNELS)]
    sp = ChunkIndexSpill(w) if spill else None
    for k in range(n_chunks):
        for c in chans:
            w.add_message(channel_id=c, log_time=k * 1000 + c, publish_time=k * 1000 + c,
                          data=bytes([k % 256, c]) * 8, sequence=k)
        w.flush()
        if sp is not None:
            sp.spill()
    in_memory = sp.in_memory if sp is not None else n_chunks
    if sp is not None:
        sp.restore()
    w.finish()
    if sp is not None:
        sp.close()
    return out.getvalue(), in_memory


def test_pinned_mcap_keeps_its_chunk_indexes_where_the_spill_looks():
    # if this fails after an mcap upgrade, the spill is silently disabled: revisit chunk_spill.py
    w = Writer(io.BytesIO())
    w.start()
    assert ChunkIndexSpill(w).enabled


def test_spilled_file_is_byte_identical_to_the_plain_writers():
    plain, _ = _write_raw(40, spill=False)
    spilled, in_memory = _write_raw(40, spill=True)
    assert in_memory == 0
    assert spilled == plain
    summary = make_reader(io.BytesIO(spilled)).get_summary()
    assert summary is not None and len(summary.chunk_indexes) == 40
    assert sum(1 for _ in make_reader(io.BytesIO(spilled)).iter_messages()) == 40 * N_CHANNELS


def test_file_without_chunks_finishes_with_an_empty_index():
    spilled, _ = _write_raw(0, spill=True)
    assert spilled == _write_raw(0, spill=False)[0]


def _grow(writer: BagWriter, ids: list[int], rounds: int, start: int) -> None:
    for k in range(start, start + rounds):
        for i in ids:
            writer.write(i, b"\x00\x01\x00\x00" + bytes(12), k * 1_000_000 + i)
        writer.flush()  # one chunk per round, as the recorder's flush period does


def _growth_per_chunk(tmp_path, spill: bool) -> float:
    """Bytes allocated per additional flushed chunk, between 200 and 1,200 chunks."""
    w = BagWriter(tmp_path / ("spill" if spill else "plain"), flush_period_s=1e9)
    if not spill:
        w._spill.enabled = False  # baseline: indexes stay in the writer
        w._spill.spill = lambda: 0  # type: ignore[method-assign]
    ids = [w.add_topic(f"/agent_{i}/x", "std_msgs/msg/String") for i in range(N_CHANNELS)]
    _grow(w, ids, 200, 0)
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    _grow(w, ids, 1000, 200)
    after = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    w.close()
    return (after - before) / 1000


def test_bag_writer_memory_does_not_grow_with_its_chunks(tmp_path):
    plain = _growth_per_chunk(tmp_path, spill=False)
    spilled = _growth_per_chunk(tmp_path, spill=True)
    assert plain > 1000  # the mcap writer's own index: > 1 KB per chunk at 24 channels
    assert spilled < 0.05 * plain, (plain, spilled)


def test_bag_writer_with_spilled_indexes_reads_back_every_message(tmp_path):
    w = BagWriter(tmp_path / "b", flush_period_s=0.0)  # a chunk per message
    ids = [w.add_topic(f"/t{i}", "std_msgs/msg/String") for i in range(3)]
    for k in range(300):
        w.write(ids[k % 3], bytes([k % 256]) * 12, 1_000 + k)
    assert w._spill.in_memory == 0
    w.close()
    msgs = list(BagReader(tmp_path / "b").messages())
    assert [m.log_time_ns for m in msgs] == [1_000 + k for k in range(300)]
    path = next((tmp_path / "b").glob("*.mcap"))
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and len(summary.chunk_indexes) == 300
