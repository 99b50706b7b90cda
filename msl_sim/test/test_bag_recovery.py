"""Crash safety: periodic flush, recovery of truncated files (msl-bag reindex), the CLI."""

from __future__ import annotations

import json
import shutil
import signal
import struct
import subprocess
import sys
from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader as RosbagsReader
from rosbags.typesys import Stores, get_typestore

from msl_sim.bag import cli
from msl_sim.bag.reader import BagReader, reindex, scan
from msl_sim.bag.writer import BagWriter

STORE = get_typestore(Stores.ROS2_JAZZY)
STRING = "std_msgs/msg/String"
MS = 1_000_000


def payload(i: int) -> bytes:
    return bytes(STORE.serialize_cdr(STORE.types[STRING](data=f"{i}"), STRING))


def index_of(data: bytes) -> int:
    return int(STORE.deserialize_cdr(data, STRING).data)


class FakeClock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def write_for(bag: Path, seconds: float, rate_hz: float = 100.0, flush_period_s: float = 0.5):
    """Write ``seconds`` of messages at ``rate_hz`` (writer clock = log time); leave it open."""
    clock = FakeClock()
    w = BagWriter(bag, clock=clock, flush_period_s=flush_period_s)
    cid = w.add_topic("/chatter", STRING)
    n = round(seconds * rate_hz)
    for i in range(n):
        clock.t = i / rate_hz
        w.write(cid, payload(i), round(clock.t * 1e9))
    return w, n


def copy_bag(src: Path, dst: Path) -> Path:
    """Copy a bag directory as a crash would leave it (the MCAP file as it is now)."""
    dst.mkdir()
    for p in src.glob("*.mcap"):
        shutil.copy(p, dst / f"{dst.name}_0.mcap")
    return dst


def test_chunks_are_written_out_every_flush_period(tmp_path):
    w, n = write_for(tmp_path / "live", seconds=1.2)
    # flushes at t = 0.5 s and 1.0 s (the message of that instant included)
    res = scan(w.path)
    assert not res.complete and sum(res.counts.values()) == 101 and n == 120
    r = BagReader(tmp_path / "live")
    assert not r.indexed and "reindex" in r.summary().note
    assert [index_of(m.data) for m in r.messages()] == list(range(101))
    w.close()
    assert BagReader(tmp_path / "live").message_count == 120


def test_copy_taken_mid_write_is_recovered_losing_at_most_one_flush_period(tmp_path):
    w, n = write_for(tmp_path / "live", seconds=3.33)
    crashed = copy_bag(tmp_path / "live", tmp_path / "crashed")
    w.close()
    res = reindex(crashed)
    assert not res.was_complete and res.reason
    r = BagReader(crashed)
    assert r.indexed
    idx = [index_of(m.data) for m in r.messages()]
    assert idx == list(range(len(idx)))  # a prefix: nothing missing in between
    last_written_ns = (n - 1) * 10 * MS
    assert r.end_ns >= last_written_ns - 500 * MS
    assert res.metadata.message_count == len(idx) == r.message_count
    with RosbagsReader(crashed) as reader:  # rosbags reads the recovered bag
        assert sum(1 for _ in reader.messages()) == len(idx)


def chunk_spans(data: bytes) -> list[tuple[int, int]]:
    """(offset, length) of every Chunk record (opcode 0x06) of an MCAP file."""
    spans, pos = [], 8
    while pos + 9 <= len(data):
        opcode, length = struct.unpack_from("<BQ", data, pos)
        if pos + 9 + length > len(data):
            break
        if opcode == 0x06:
            spans.append((pos, 9 + length))
        pos += 9 + length
    return spans


def test_file_cut_inside_a_chunk_keeps_every_earlier_chunk(tmp_path):
    w, _ = write_for(tmp_path / "live", seconds=2.2)
    w.flush()
    crashed = copy_bag(tmp_path / "live", tmp_path / "crashed")
    path = next(crashed.glob("*.mcap"))
    full = scan(path)
    offset, length = chunk_spans(path.read_bytes())[-1]
    with open(path, "r+b") as f:  # cut the last chunk in the middle
        f.truncate(offset + length // 2)
    cut = scan(path)
    assert sum(cut.counts.values()) < sum(full.counts.values())
    res = reindex(crashed)
    assert res.dropped_bytes > 0
    assert res.recovered_messages == sum(cut.counts.values()) >= 150


def test_corrupt_chunk_stops_recovery_at_that_chunk(tmp_path):
    w, _ = write_for(tmp_path / "live", seconds=1.6)
    crashed = copy_bag(tmp_path / "live", tmp_path / "crashed")
    path = next(crashed.glob("*.mcap"))
    data = bytearray(path.read_bytes())
    spans = chunk_spans(bytes(data))
    assert len(spans) == 3  # flushed at 0.5, 1.0 and 1.5 s
    offset, length = spans[1]
    data[offset + length // 2] ^= 0xFF  # inside the second chunk's messages: CRC mismatch
    path.write_bytes(bytes(data))
    res = reindex(crashed)
    assert "corrupt" in res.reason
    assert res.recovered_messages == 51  # the first chunk (t <= 0.5 s) only


def test_reindex_of_a_finished_bag_keeps_every_message(tmp_path):
    w, n = write_for(tmp_path / "done", seconds=1.0)
    w.close()
    before = [m.data for m in BagReader(tmp_path / "done").messages()]
    res = reindex(tmp_path / "done", keep_original=True)
    assert res.was_complete and res.recovered_messages == n
    assert [m.data for m in BagReader(tmp_path / "done").messages()] == before
    assert (tmp_path / "done" / "done_0.mcap.orig").exists()


WRITER_SCRIPT = r"""
import sys, time
from pathlib import Path
from rosbags.typesys import Stores, get_typestore
from msl_sim.bag.writer import BagWriter
store = get_typestore(Stores.ROS2_JAZZY)
S = store.types["std_msgs/msg/String"]
w = BagWriter(Path(sys.argv[1]), flush_period_s=0.5)
cid = w.add_topic("/chatter", "std_msgs/msg/String")
print("ready", flush=True)
f = Path(sys.argv[1]) / (Path(sys.argv[1]).name + "_0.mcap")
i, size = 0, -1
while True:
    w.write(cid, bytes(store.serialize_cdr(S(data=str(i)), "std_msgs/msg/String")),
            time.time_ns())
    now = f.stat().st_size if f.exists() else 0
    if now > size:  # a chunk reached the file: every message before this one is on disk
        size = now
        print(f"flushed {i - 1}", flush=True)
    i += 1
    time.sleep(0.001)
"""


def test_sigkilled_writer_process_loses_only_what_came_after_its_last_flush(tmp_path):
    # The writer reports each flush it saw reach the file (flush_period_s 0.5); it is
    # killed after its third one. Everything up to the last reported flush must be
    # recovered, in order: nothing depends on how fast the machine is.
    bag = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-c", WRITER_SCRIPT, str(bag)],
                            stdout=subprocess.PIPE, text=True)
    flushed: list[int] = []
    try:
        assert proc.stdout.readline().strip() == "ready"
        while len([i for i in flushed if i >= 0]) < 3:
            line = proc.stdout.readline()
            assert line.startswith("flushed "), line
            flushed.append(int(line.split()[1]))
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not (bag / "metadata.yaml").exists()
    assert cli.main(["reindex", str(bag)]) == 0
    r = BagReader(bag)
    idx = [index_of(m.data) for m in r.messages()]
    assert idx == list(range(len(idx)))
    assert len(idx) >= flushed[-1] + 1 > 0
    assert (bag / "metadata.yaml").exists()


def test_info_prints_topics_types_counts_and_qos(tmp_path, capsys):
    w, n = write_for(tmp_path / "b", seconds=0.5)
    w.close()
    assert cli.main(["info", str(tmp_path / "b")]) == 0
    out = capsys.readouterr().out
    assert "Messages:          50" in out and "/chatter" in out and STRING in out
    assert "Count:      50" in out and "Duration:          0.490000000s" in out
    assert cli.main(["info", "--json", str(tmp_path / "b")]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["topics"] == [{"name": "/chatter", "type": STRING, "count": 50, "qos": []}]


def test_info_of_a_missing_bag_exits_with_code_2(tmp_path, capsys):
    assert cli.main(["info", str(tmp_path / "nope")]) == 2
    assert "no such bag" in capsys.readouterr().err


def test_info_of_an_unfinished_bag_says_how_to_recover_it(tmp_path, capsys):
    w, _ = write_for(tmp_path / "live", seconds=0.7)
    assert cli.main(["info", str(tmp_path / "live")]) == 0
    assert "msl-bag reindex" in capsys.readouterr().out
    w.close()


@pytest.mark.parametrize("argv", [["play", "x", "--rate", "0"], ["record", "--stop-after", "-1"]])
def test_invalid_options_exit_with_code_2(argv, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli.main(argv) == 2
    assert capsys.readouterr().err
