"""msl-bag record / play options against real processes: split, stop-after, resume,
particle decimation, publish-time pacing, filters and remapping, a monotone /clock."""

from __future__ import annotations

import signal
import time
from pathlib import Path

import pytest
from conftest import spin_until

pytestmark = [pytest.mark.ros, pytest.mark.slow]
S = 1_000_000_000


def _write_bag(path: Path, topics: dict[str, list[tuple[int, int]]], latched=("/map",)) -> Path:
    """A bag of std_msgs/String on ``topics``: {name: [(log_ns, publish_ns), ...]}."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    from msl_sim.bag.qos_yaml import QosProfileData
    from msl_sim.bag.writer import BagWriter

    w = BagWriter(path)
    ids = {n: w.add_topic(n, "std_msgs/msg/String", [QosProfileData(
        durability="transient_local" if n in latched else "volatile", depth=0)])
        for n in topics}
    msgs = sorted((log, pub, n, i) for n, times in topics.items()
                  for i, (log, pub) in enumerate(times))
    for log, pub, n, i in msgs:
        w.write(ids[n], serialize_message(String(data=f"{n}:{i}")), log, pub)
    w.close()
    return path


def _listen(ros, topic: str, store: list, latched: bool = False):
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from std_msgs.msg import String

    return ros.create_subscription(String, topic, lambda m: store.append(
        (time.monotonic(), m.data)), QoSProfile(depth=1000, durability=(
            DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)))


def test_clock_with_a_start_offset_never_goes_back_for_the_latched_map(launch, ros, tmp_path):
    from rclpy.qos import QoSProfile
    from rosgraph_msgs.msg import Clock

    # the map was logged at 0.0 (latched, before the first /clock), readings 0..60 s
    bag = _write_bag(tmp_path / "bag", {
        "/map": [(0, 0)], "/chatter": [(k * S, k * S) for k in range(61)]})
    clocks, maps, chat = [], [], []
    ros.create_subscription(Clock, "/clock", lambda m: clocks.append(
        m.clock.sec * S + m.clock.nanosec), QoSProfile(depth=1000))
    _listen(ros, "/map", maps, latched=True)
    _listen(ros, "/chatter", chat)
    play = launch(["msl-bag", "play", str(bag), "--clock", "20", "--start-offset", "50",
                   "-r", "5", "--wait-for-subscribers", "20"], name="play")
    assert play.proc.wait(timeout=60) == 0, play.output()[-2000:]
    spin_until(ros, lambda: len(chat) == 11 and maps and clocks[-1:] == [60 * S], 10)
    assert [d for _t, d in maps] == ["/map:0"]  # the latched map still comes
    assert [d for _t, d in chat] == [f"/chatter:{k}" for k in range(50, 61)]
    assert clocks and clocks[0] == 50 * S  # the first /clock is the start, not the map's 0.0
    assert clocks == sorted(clocks) and clocks[-1] == 60 * S


def test_play_paces_by_publish_time_by_default_and_by_log_time_on_request(launch, ros,
                                                                         tmp_path):
    # a recorder that fell behind: 20 messages published 0.1 s apart, one log time
    bag = _write_bag(tmp_path / "bag", {"/chatter": [(10 * S, 8 * S + k * S // 10)
                                                     for k in range(20)]})
    for order, check in (("sent", lambda span: span > 1.2),
                         ("received", lambda span: span < 0.6)):
        got: list = []
        sub = _listen(ros, "/chatter", got)
        play = launch(["msl-bag", "play", str(bag), "--message-order", order,
                       "--wait-for-subscribers", "20"], name=f"play_{order}")
        # spin while it plays: the arrival times are the callbacks' times
        spin_until(ros, lambda got=got, play=play: len(got) == 20
                   and play.proc.poll() is not None, 60)
        assert play.proc.wait(timeout=10) == 0, play.output()[-2000:]
        assert [d for _t, d in got] == [f"/chatter:{k}" for k in range(20)]
        span = got[-1][0] - got[0][0]
        assert check(span), (order, span)  # 1.9 s of publish time at rate 1
        ros.destroy_subscription(sub)


def test_play_filters_and_remaps_topics(launch, ros, tmp_path):
    bag = _write_bag(tmp_path / "bag", {n: [(k * S // 10, k * S // 10) for k in range(5)]
                                        for n in ("/a/odom", "/a/particles", "/b/odom", "/c")},
                     latched=())
    got: dict[str, list] = {n: [] for n in ("/a/odom", "/a/particles", "/b/odom", "/c",
                                            "/replayed/b")}
    for n, store in got.items():
        _listen(ros, n, store)
    play = launch(["msl-bag", "play", str(bag), "-e", "odom$", "--topics", "/c",
                   "-x", "^/a/", "--exclude-topics", "/c", "--remap", "/b/odom:=/replayed/b",
                   "-r", "10", "--wait-for-subscribers", "20"], name="play")
    assert play.proc.wait(timeout=60) == 0, play.output()[-2000:]
    spin_until(ros, lambda: len(got["/replayed/b"]) == 5, 15)
    assert {n: len(v) for n, v in got.items()} == {"/a/odom": 0, "/a/particles": 0,
                                                    "/b/odom": 0, "/c": 0, "/replayed/b": 5}


def _publish_for(ros, seconds: float, rate: float, with_clock: bool = True,
                 start: int = 0) -> int:
    """Publish /chatter and /agent_0/particles (and /clock at 10x speed) for ``seconds``.

    Waits for a subscriber on /chatter (and /agent_0/particles with the clock) first.
    """
    from geometry_msgs.msg import PoseArray
    from rclpy.qos import QoSProfile
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String

    pubs = (ros.create_publisher(String, "/chatter", QoSProfile(depth=100)),
            ros.create_publisher(PoseArray, "/agent_0/particles", QoSProfile(depth=100)),
            ros.create_publisher(Clock, "/clock", QoSProfile(depth=10)))
    wanted = pubs[:2] if with_clock else pubs[:1]
    spin_until(ros, lambda: all(p.get_subscription_count() for p in wanted), 30)
    spin_until(ros, lambda: False, 0.5)  # the recorder's side of the match completes too
    n = start  # /chatter carries n, counted on from ``start``
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        c = Clock()
        c.clock.sec, c.clock.nanosec = divmod(int((time.monotonic() - t0) * 10 * S), S)
        if with_clock:
            pubs[2].publish(c)
        pubs[0].publish(String(data=str(n)))
        pubs[1].publish(PoseArray())
        n += 1
        spin_until(ros, lambda: False, 1.0 / rate)
    return n


def test_record_splits_by_duration_decimates_particles_and_stops_by_itself(launch, ros,
                                                                          tmp_path):
    from msl_sim.bag.reader import BagReader

    bag = tmp_path / "split"
    rec = launch(["msl-bag", "record", "-o", str(bag), "/chatter", "/agent_0/particles",
                  "--use-sim-time", "-d", "5", "--stop-after", "8"], name="record")
    n = _publish_for(ros, 2.5, 40)  # 2.5 wall s = 25 s of sim time at 10x
    assert rec.proc.wait(timeout=60) == 0, rec.output()[-2000:]  # --stop-after
    r = BagReader(bag)
    assert len(r.files) >= 4 and r.indexed  # -d 5: a file per 5 s of (sim) log time
    counts = {t.name: t.message_count for t in r.topics}
    assert n - 5 <= counts["/chatter"] <= n
    assert abs(counts["/agent_0/particles"] - counts["/chatter"] / 10) <= 2  # 1 in 10 kept


def test_restarted_recorder_resumes_the_bag_in_its_next_file(launch, ros, tmp_path):
    from std_msgs.msg import String

    from msl_sim.bag.reader import BagReader

    bag = tmp_path / "resumed"
    rec = launch(["msl-bag", "record", "-o", str(bag), "/chatter"], name="record")
    first_file = bag / "resumed_0.mcap"

    def size() -> int:
        return first_file.stat().st_size if first_file.exists() else 0

    s0 = size()  # nothing recorded yet (at most the file's header)
    n = _publish_for(ros, 2.0, 50, with_clock=False)
    # kill only once a chunk with these messages is on disk (a loaded machine may
    # flush late; the first growth may be the schema and channel records alone):
    # what is lost is then "all but the last flush", whatever the load
    assert spin_until(ros, lambda: size() > s0, 60), rec.output()[-2000:]
    s1 = size()
    _publish_for(ros, 1.0, 50, with_clock=False, start=n)
    assert spin_until(ros, lambda: size() > s1, 60), rec.output()[-2000:]
    def readers() -> set[bytes]:
        return {bytes(i.endpoint_gid) for i in ros.get_subscriptions_info_by_topic("/chatter")}

    killed = readers()
    rec.proc.send_signal(signal.SIGKILL)
    rec.proc.wait(timeout=10)
    again = launch(["msl-bag", "record", "-o", str(bag), "/chatter", "--resume"],
                   name="record2")
    assert spin_until(ros, lambda: "resuming a bag of 1 file" in again.output(), 60), \
        again.output()
    # the killed recorder's reader stays in the graph until its lease runs out: wait for
    # the new one, so that the publisher below does not count the dead reader as ready
    assert spin_until(ros, lambda: bool(readers() - killed), 60), again.output()
    # the resumed run counts from 10000, so its messages are told apart from the first
    # run's whatever the resumed recorder missed while its subscription matched
    _publish_for(ros, 1.0, 50, with_clock=False, start=10_000)
    # Fast DDS may deliver to the new reader only on a reliable repair (its heartbeat,
    # seconds later) while the killed reader is still matched: stop once the resumed
    # file holds the messages (scanned as the recorder flushes it), not after a fixed wait
    from msl_sim.bag.mcapfile import scan

    resumed = bag / "resumed_1.mcap"
    assert spin_until(ros, lambda: resumed.exists() and sum(scan(resumed).counts.values()) >= 10,
                      60), again.output()[-2000:]
    assert again.stop() == 0, again.output()[-2000:]
    r = BagReader(bag)
    assert [f.name for f in r.files] == ["resumed_0.mcap", "resumed_1.mcap"] and r.indexed
    from rclpy.serialization import deserialize_message

    values = [int(deserialize_message(m.data, String).data) for m in r.messages()]
    first = [v for v in values if v < 10_000]
    second = [v for v in values if v >= 10_000]
    assert values == first + second, str(values)  # the first file's messages, then the second's
    # all but the last flush of the killed run, and nothing lost within either run
    assert len(first) > 0 and first == list(range(first[0], first[0] + len(first))), str(values)
    assert len(second) >= 10 and second == list(range(second[0], second[0] + len(second))), \
        (str(values), again.output()[-3000:])
