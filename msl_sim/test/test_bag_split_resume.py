"""Split bags (-d / -b), resuming a bag in its next file, and reading several files."""

from __future__ import annotations

import pytest
from rosbags.rosbag2 import Reader as RosbagsReader
from rosbags.typesys import Stores, get_typestore

from msl_sim.bag.mcapfile import McapFile
from msl_sim.bag.metadata import read_metadata
from msl_sim.bag.reader import BagReader, find_bag_files, reindex
from msl_sim.bag.writer import BagWriter

STORE = get_typestore(Stores.ROS2_JAZZY)
STRING = "std_msgs/msg/String"
S = 1_000_000_000


def payload(i: int) -> bytes:
    return bytes(STORE.serialize_cdr(STORE.types[STRING](data=f"{i}"), STRING))


def index_of(data: bytes) -> int:
    return int(STORE.deserialize_cdr(data, STRING).data)


class FakeClock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_max_file_duration_splits_into_complete_files_read_as_one_bag(tmp_path):
    bag = tmp_path / "run"
    w = BagWriter(bag, max_file_duration_s=2.0)
    a = w.add_topic("/a", STRING)
    b = w.add_topic("/b", STRING)
    for i in range(100):  # 10 s at 10 Hz on /a; /b every second
        w.write(a, payload(i), i * S // 10, publish_time_ns=i * S // 10 - 5)
        if i % 10 == 0:
            w.write(b, payload(i), i * S // 10)
    meta = w.close()
    names = [f.path for f in meta.files]
    assert names == [f"run_{k}.mcap" for k in range(5)]
    assert [f.message_count for f in meta.files] == [22] * 5
    assert all(McapFile(bag / n).indexed for n in names)
    assert {t.name: t.message_count for t in meta.topics} == {"/a": 100, "/b": 10}
    assert read_metadata(bag).relative_file_paths == names
    r = BagReader(bag)
    assert r.message_count == 110 and r.indexed
    msgs = list(r.messages(topics=["/a"]))
    assert [index_of(m.data) for m in msgs] == list(range(100))
    assert [m.publish_time_ns for m in msgs[:2]] == [0, S // 10 - 5]  # clamped at 0
    with RosbagsReader(bag) as rb:  # rosbag2's own layout: a reader of split bags opens it
        assert sum(1 for _ in rb.messages()) == 110


def test_max_file_size_splits_and_every_file_has_every_channel(tmp_path):
    bag = tmp_path / "big"
    w = BagWriter(bag, max_file_size=20_000, flush_period_s=0, compression="none")
    a = w.add_topic("/a", STRING)
    w.add_topic("/never", STRING)
    for i in range(2000):
        w.write(a, payload(i) + b"x" * 100, i * 1000)
    meta = w.close()
    assert len(meta.files) > 3
    for f in meta.files:
        assert {t.name for t in McapFile(bag / f.path).topics} == {"/a", "/never"}
    assert sum(f.message_count for f in meta.files) == 2000


def test_resume_recovers_the_killed_file_and_continues_in_the_next(tmp_path):
    bag = tmp_path / "resumed"
    clock = FakeClock()
    w = BagWriter(bag, clock=clock, flush_period_s=0.5)
    cid = w.add_topic("/chatter", STRING)
    for i in range(300):  # 3 s at 100 Hz, then "SIGKILL": the file is left unfinished
        clock.t = i / 100
        w.write(cid, payload(i), round(clock.t * S))
    w._stream.flush()
    assert not McapFile(bag / "resumed_0.mcap").indexed
    w2 = BagWriter(bag, resume=True)
    assert w2.resumed_files == 1 and w2.file_name == "resumed_1.mcap"
    cid2 = w2.add_topic("/chatter", STRING)
    for i in range(1000, 1100):
        w2.write(cid2, payload(i), i * S // 100)
    meta = w2.close()
    assert [f.path for f in meta.files] == ["resumed_0.mcap", "resumed_1.mcap"]
    kept = [index_of(m.data) for m in BagReader(bag).messages()]
    # the first file lost at most its last flush period (0.5 s = 50 messages)
    first = [i for i in kept if i < 1000]
    assert first == list(range(len(first))) and len(first) >= 250
    assert kept[len(first):] == list(range(1000, 1100))
    assert meta.message_count == len(kept)


def test_resume_of_an_empty_or_missing_directory_starts_a_new_bag(tmp_path):
    w = BagWriter(tmp_path / "fresh", resume=True)
    assert w.file_name == "fresh_0.mcap" and w.resumed_files == 0
    w.close()


def test_files_are_found_in_split_index_order_with_or_without_metadata(tmp_path):
    bag = tmp_path / "many"
    w = BagWriter(bag, max_file_duration_s=1.0)
    cid = w.add_topic("/a", STRING)
    for i in range(12):
        w.write(cid, payload(i), i * S)
    w.close()
    (bag / "metadata.yaml").unlink()
    _dir, files, meta = find_bag_files(bag)
    assert meta is None
    assert [f.name for f in files] == [f"many_{k}.mcap" for k in range(12)]
    res = reindex(bag)
    assert res.was_complete and res.metadata.message_count == 12
    assert [index_of(m.data) for m in BagReader(bag).messages()] == list(range(12))


@pytest.mark.parametrize("bad", [{"max_file_duration_s": -1.0}, {"max_file_size": -5}])
def test_negative_split_limits_are_refused(tmp_path, bad):
    from msl_sim.bag.errors import BagError

    with pytest.raises(BagError):
        BagWriter(tmp_path / "x", **bad)
