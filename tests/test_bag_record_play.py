"""msl-bag record / play / reindex against real node processes on a private domain."""

from __future__ import annotations

import json
import subprocess
import time
from pathlib import Path

import pytest
import yaml
from conftest import PYTHON, spin_until

pytestmark = pytest.mark.ros

HELPER = Path(__file__).resolve().parent / "helpers" / "bag_publisher.py"
EXCLUDE = "^/rosout$|^/parameter_events$"
PERIODIC = ["/agent_0/odom", "/agent_0/beacons", "/agent_0/gradient"]
TYPES = {
    "/map": "nav_msgs/msg/OccupancyGrid",
    "/agent_0/odom": "nav_msgs/msg/Odometry",
    "/agent_0/beacons": "msl_interfaces/msg/BeaconRanges",
    "/agent_0/gradient": "msl_interfaces/msg/GradientReading",
    "/agent_1/odom": "nav_msgs/msg/Odometry",
}


def events(launched) -> list[dict]:
    """The helper's JSON progress lines so far."""
    out = []
    for line in launched.output().splitlines():
        if line.startswith("{"):
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                pass  # a line still being written
    return out


def wait_event(launched, name: str, timeout: float) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for ev in events(launched):
            if ev["event"] == name:
                return ev
            if ev["event"] == "error":
                raise AssertionError(f"publisher failed: {ev}")
        if launched.proc.poll() is not None and name != "exit":
            raise AssertionError(f"publisher exited: {launched.output()[-2000:]}")
        time.sleep(0.05)
    raise AssertionError(f"no {name!r} event after {timeout} s: {launched.output()[-2000:]}")


def bag_topics(bag: Path) -> dict[str, dict]:
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}


def record(launch, bag: Path, *extra: str):
    return launch(["msl-bag", "record", "-o", str(bag), "-x", EXCLUDE, *extra], name="record")


def publish(launch, *args: str, name: str = "publisher"):
    return launch([PYTHON, str(HELPER), *args], name=name)


@pytest.mark.slow
def test_recorder_loses_nothing_and_captures_latched_and_late_topics(launch, tmp_path):
    bag = tmp_path / "bag"
    # The publisher latches /map before the recorder exists, then waits for it.
    pub = publish(launch, "--wait-subscribers", "1", "--count", "300", "--rate", "100",
                  "--late-after", "1.5", "--late-count", "100", "--hold")
    time.sleep(0.5)
    rec = record(launch, bag)
    done = wait_event(pub, "done", timeout=60)
    time.sleep(0.3)
    assert rec.stop() == 0, rec.output()[-2000:]
    topics = bag_topics(bag)
    counts = {name: t["message_count"] for name, t in topics.items()}
    assert counts == done["published"] == {**dict.fromkeys(PERIODIC, 300), "/map": 1,
                                           "/agent_1/odom": 100}
    assert {name: t["topic_metadata"]["type"] for name, t in topics.items()} == TYPES
    map_qos = topics["/map"]["topic_metadata"]["offered_qos_profiles"]
    assert [q["durability"] for q in map_qos] == ["transient_local"]
    assert "subscribed to /agent_1/odom" in rec.output()


@pytest.mark.slow
def test_replay_has_the_recorded_topics_types_and_counts_and_keeps_map_latched(
        launch, ros, tmp_path):
    from rclpy.qos import DurabilityPolicy, QoSProfile

    from msl_sim.bag.ros_shell import import_message_type

    bag = tmp_path / "bag"
    pub = publish(launch, "--wait-subscribers", "1", "--count", "150", "--rate", "100",
                  "--late-after", "0.5", "--late-count", "50")
    time.sleep(0.3)
    rec = record(launch, bag)
    wait_event(pub, "done", timeout=60)
    assert pub.proc.wait(timeout=20) == 0
    assert rec.stop() == 0, rec.output()[-2000:]
    recorded = {n: (t["topic_metadata"]["type"], t["message_count"])
                for n, t in bag_topics(bag).items()}

    counts = dict.fromkeys(recorded, 0)

    def counter(name):
        def cb(_msg):
            counts[name] += 1
        return cb

    for name, (type_name, _n) in recorded.items():
        ros.create_subscription(
            import_message_type(type_name), name, counter(name),
            QoSProfile(depth=1000, durability=DurabilityPolicy.TRANSIENT_LOCAL if name == "/map"
                       else DurabilityPolicy.VOLATILE))
    player = launch(["msl-bag", "play", str(bag), "--rate", "2", "--wait-for-subscribers", "20",
                     "--keep-alive"], name="play")
    expected = {n: c for n, (_t, c) in recorded.items()}
    assert spin_until(ros, lambda: counts == expected, timeout=60), (counts, expected,
                                                                     player.output()[-2000:])
    replayed_types = dict(ros.get_topic_names_and_types())
    for name, (type_name, _n) in recorded.items():
        assert replayed_types[name] == [type_name]

    # A subscriber that joins after the map was replayed still gets it: latched.
    late = []
    ros.create_subscription(import_message_type(TYPES["/map"]), "/map", late.append,
                            QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    assert spin_until(ros, lambda: len(late) == 1, timeout=10)
    assert list(late[0].data)[:6] == [0, 0, 0, 0, 0, 100]
    assert player.stop() == 0


@pytest.mark.slow
def test_sigkilled_recorder_is_recovered_by_reindex_losing_at_most_the_last_second(
        launch, tmp_path, ros_env):
    from nav_msgs.msg import Odometry
    from rclpy.serialization import deserialize_message

    from msl_sim.bag.reader import BagReader

    bag = tmp_path / "bag"
    pub = publish(launch, "--forever", "--late-after", "-1", "--rate", "100")
    wait_event(pub, "started", timeout=30)
    rec = record(launch, bag)
    deadline = time.monotonic() + 30
    while "subscribed to /agent_0/odom" not in rec.output() and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(2.5)
    killed_ns = time.time_ns()
    rec.proc.kill()
    rec.proc.wait(timeout=10)
    assert not (bag / "metadata.yaml").exists()
    out = subprocess.run(["msl-bag", "reindex", str(bag)], env=ros_env, capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    reader = BagReader(bag)
    assert reader.indexed and (bag / "metadata.yaml").exists()
    seqs = [int(deserialize_message(m.data, Odometry).header.frame_id.split(":")[1])
            for m in reader.messages(topics=["/agent_0/odom"])]
    assert len(seqs) > 100
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))  # nothing missing in between
    last_ns = max(m.log_time_ns for m in reader.messages(topics=["/agent_0/odom"]))
    assert last_ns >= killed_ns - 1_000_000_000
    assert reader.topic("/map").message_count == 1


@pytest.mark.slow
def test_play_publishes_bag_time_on_clock_at_the_requested_rate(launch, ros, tmp_path):
    from rclpy.qos import QoSProfile
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String

    from msl_sim.bag.qos_yaml import QosProfileData
    from msl_sim.bag.writer import BagWriter

    # A 2 s bag at bag time 1000 s: 21 messages, 100 ms apart.
    bag = tmp_path / "clockbag"
    w = BagWriter(bag)
    cid = w.add_topic("/chatter", "std_msgs/msg/String", [QosProfileData(depth=0)])
    t0 = 1000 * 1_000_000_000
    for i in range(21):
        w.write(cid, serialize_message(String(data=str(i))), t0 + i * 100_000_000)
    w.close()

    clocks, got = [], []
    ros.create_subscription(Clock, "/clock", lambda m: clocks.append(
        m.clock.sec * 1_000_000_000 + m.clock.nanosec), QoSProfile(depth=1000))
    ros.create_subscription(String, "/chatter", lambda m: got.append(time.monotonic()),
                            QoSProfile(depth=1000))
    player = launch(["msl-bag", "play", str(bag), "--clock", "50", "--rate", "2",
                     "--start-offset", "0.5", "--wait-for-subscribers", "20"], name="play")
    assert spin_until(ros, lambda: len(got) == 16, timeout=30), player.output()[-2000:]
    assert player.proc.wait(timeout=20) == 0
    spin_until(ros, lambda: False, timeout=0.3)
    # 15 messages after the offset span 1.5 s of bag time: 0.75 s at rate 2.
    assert 0.5 < got[-1] - got[0] < 1.5
    assert clocks == sorted(clocks)
    assert clocks[0] >= t0 + 500_000_000 and clocks[-1] <= t0 + 2_000_000_000
    assert len(clocks) >= 20  # 50 Hz over ~0.75 s, plus one per message


def _wait(predicate, timeout: float, node=None) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        if node is not None:
            spin_until(node, lambda: False, timeout=0.02)
        else:
            time.sleep(0.02)
    return predicate()


def test_use_sim_time_log_times_are_the_clock_not_the_wall(launch, ros, tmp_path):
    from rclpy.qos import QoSProfile
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String

    from msl_sim.bag.reader import BagReader

    bag = tmp_path / "bag"
    clock = ros.create_publisher(Clock, "/clock", QoSProfile(depth=10))
    chatter = ros.create_publisher(String, "/chatter", QoSProfile(depth=100))
    sim0 = 1000 * 1_000_000_000

    def tick(k: int) -> None:
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(sim0 + k * 10_000_000, 1_000_000_000)
        clock.publish(msg)

    rec = launch(["msl-bag", "record", "-o", str(bag), "-e", "^/chatter$", "--use-sim-time"],
                 name="record")
    k = 0
    while chatter.get_subscription_count() == 0 or clock.get_subscription_count() == 0:
        assert k < 1500, rec.output()[-2000:]
        tick(k)
        k += 1
        time.sleep(0.01)
    for i in range(50):
        tick(k)
        chatter.publish(String(data=str(i)))
        k += 1
        time.sleep(0.01)
    time.sleep(0.5)
    assert rec.stop() == 0, rec.output()[-2000:]
    r = BagReader(bag)
    assert [t.name for t in r.topics] == ["/chatter"] and r.message_count == 50
    times = [m.log_time_ns for m in r.messages()]
    assert sim0 <= times[0] and times[-1] <= sim0 + k * 10_000_000
    assert times == sorted(times)


@pytest.mark.slow
def test_recorder_resubscribes_when_an_incompatible_publisher_appears(launch, ros, tmp_path):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    from msl_sim.bag.reader import BagReader

    bag = tmp_path / "bag"
    latched = ros.create_publisher(String, "/status", QoSProfile(
        depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    latched.publish(String(data="latched"))
    rec = launch(["msl-bag", "record", "-o", str(bag), "-e", "^/status$"], name="record")
    assert _wait(lambda: "subscribed to /status" in rec.output(), 30), rec.output()
    assert "reliable/transient_local" in rec.output()
    # A best-effort publisher cannot match the reliable subscription until it is recreated.
    fast = ros.create_publisher(String, "/status", QoSProfile(
        depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    assert _wait(lambda: fast.get_subscription_count() > 0, 15), rec.output()[-2000:]
    assert "re-subscribing best_effort/volatile" in rec.output()
    time.sleep(0.3)
    for i in range(20):
        fast.publish(String(data=f"fast {i}"))
        time.sleep(0.01)
    time.sleep(0.5)
    assert rec.stop() == 0, rec.output()[-2000:]
    assert BagReader(bag).topic("/status").message_count == 21
