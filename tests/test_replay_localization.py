"""Replay into localization loses nothing and reproduces the live poses (issue 13.2).

Live: the simulator (lockstep, no perfect localization), the localization node
and the scripted driver run 300 ticks of the default mission while a recorder
records everything (not niced here, unlike msl-mission: on a loaded machine a
niced recorder may fall behind its publishers' history, and this test is about
the replay, not the recorder's headroom). Replay: the recipe of
docs/bags.md -- ``msl-bag play BAG --topics /map /clock /agent_0/beacons
/agent_0/odom -r 2 --wait-for-subscribers`` into a fresh ``localization-node
-p robots:=[agent_0] -p sensor_qos:=reliable`` (a reliable subscription also
gets the readings published while discovery completes on its side) -- must
answer every one of the 300 readings with the pose the live node published
for it. A second replay of the same data with the log times of a recorder
that fell behind by seconds (bursts of readings sharing one log time), paced
by log time, must too: the node's sensor subscriptions (depth 100) absorb the
bursts.
"""

from __future__ import annotations

import time
from collections import Counter
from pathlib import Path

import pytest
from conftest import spin_until

# whole missions: more than the suite's 300 s default on a loaded machine (the subprocess
# waits inside have their own, longer limits)
pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.timeout(900)]

TICKS = 300
ROBOTS = "[agent_0,agent_1,mdp_agent]"
EXCLUDE = "^/rosout$|^/parameter_events$"
RECIPE_TOPICS = ["/map", "/clock", "/agent_0/beacons", "/agent_0/odom"]


def _pose_key(m) -> tuple:
    p, q = m.pose.pose.position, m.pose.pose.orientation
    return (p.x, p.y, q.z, q.w, tuple(m.pose.covariance))


def _stamp(m) -> int:
    return m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec


def _live_run(launch, ros, bag: Path) -> None:
    rec = launch(["msl-bag", "record", "-o", str(bag), "-x", EXCLUDE,  # not niced (docstring)
                  "--use-sim-time"], name="recorder")
    common = ["-p", "use_sim_time:=true", "-p", "sensor_qos:=reliable"]
    loc = launch(["localization-node", "--ros-args", "-p", f"robots:={ROBOTS}", *common],
                 name="localization")
    drv = launch(["scripted-driver", "--ros-args", "-p", f"robots:={ROBOTS}", *common],
                 name="driver")
    ready = spin_until(ros, lambda: "subscribed to /agent_0/pose" in rec.output()
                       and "subscribed to /agent_0/cmd_vel" in rec.output(), timeout=90)
    assert ready, rec.output()[-2000:] + loc.output()[-1000:] + drv.output()[-1000:]
    sim = launch(["msl-sim", "--ros-args", "-p", "scenario:=default_mission",
                  "-p", "perfect_localization:=false", "-p", f"max_ticks:={TICKS}",
                  "-p", "wait_subscribers:=1", "-p", "write_report:=false",
                  "-p", "lockstep_timeout:=5.0", "-p", "start_timeout:=60.0",
                  "-p", "sensor_qos:=reliable"], name="sim")
    assert sim.proc.wait(timeout=600) == 0, sim.output()[-2000:]
    assert "timeout" not in sim.output().lower() or "lost" not in sim.output(), sim.output()
    time.sleep(1.0)
    assert rec.stop(timeout=120) == 0, rec.output()[-2000:]  # a loaded machine: may drain slowly
    # the live nodes go too: a live localization node still subscribed to the readings
    # would let `play --wait-for-subscribers` start before the replay node matched
    loc.stop()
    drv.stop()


def _replay(launch, ros, bag: Path, *play_args: str) -> dict[int, tuple]:
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from rclpy.qos import QoSProfile

    got: dict[int, tuple] = {}
    sub = ros.create_subscription(PoseWithCovarianceStamped, "/agent_0/pose",
                                  lambda m: got.__setitem__(_stamp(m), _pose_key(m)),
                                  QoSProfile(depth=1000))
    loc = launch(["localization-node", "--ros-args", "-p", "robots:=[agent_0]",
                  "-p", "use_sim_time:=true", "-p", "sensor_qos:=reliable",
                  "-p", "odom_wait:=5.0"],  # a reading waits for its odometry (loaded machine)
                 name="replay_localization")
    assert spin_until(ros, lambda: ros.count_publishers("/agent_0/pose") > 0, 60), loc.output()
    play = launch(["msl-bag", "play", str(bag), "--topics", *RECIPE_TOPICS, "-r", "2",
                   "--wait-for-subscribers", *play_args], name="play")
    assert play.proc.wait(timeout=300) == 0, play.output()[-2000:]
    spin_until(ros, lambda: len(got) >= TICKS, timeout=30)
    loc.stop()
    ros.destroy_subscription(sub)
    return got


def _lagging_copy(src: Path, dst: Path, block_s: float = 3.5) -> int:
    """The bag as a recorder that fell behind would have logged it: every message of a
    3.5 s block of sim time gets the block's last log time (publish times kept)."""
    from msl_sim.bag.reader import BagReader
    from msl_sim.bag.writer import BagWriter

    r = BagReader(src)
    w = BagWriter(dst)
    ids = {t.name: w.add_topic(t.name, t.type, t.offered_qos_profiles,
                               type_hash=t.type_description_hash) for t in r.topics}
    block = round(block_s * 1e9)
    groups: set[int] = set()
    for m in r.messages():
        log = (m.log_time_ns // block + 1) * block
        groups.add(log)
        w.write(ids[m.topic], m.data, log, m.publish_time_ns, m.sequence)
    w.close()
    return len(groups)


def test_replayed_localization_answers_every_reading_with_the_live_pose(launch, ros,
                                                                        tmp_path):
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from rclpy.serialization import deserialize_message

    from msl_interfaces.msg import BeaconRanges
    from msl_sim.bag.reader import BagReader

    bag = tmp_path / "live"
    _live_run(launch, ros, bag)
    r = BagReader(bag)
    stamps = Counter(_stamp(deserialize_message(m.data, BeaconRanges))
                     for m in r.messages(topics=["/agent_0/beacons"]))
    assert len(stamps) == TICKS  # one reading per tick...
    # ...and only the first tick's may come twice: the simulator re-sends it until every
    # robot answered (first-tick handshake; seen on a loaded machine)
    assert {s for s, n in stamps.items() if n > 1} <= {min(stamps)}
    live = {}
    for m in r.messages(topics=["/agent_0/pose"]):
        msg = deserialize_message(m.data, PoseWithCovarianceStamped)
        live[_stamp(msg)] = _pose_key(msg)
    assert len(live) == TICKS  # the live node answered every reading

    replayed = _replay(launch, ros, bag)
    assert len(replayed) == TICKS, f"{len(replayed)} of {TICKS} readings answered"
    assert replayed == live

    lagging = tmp_path / "lagging"
    assert _lagging_copy(bag, lagging) < TICKS / 20  # bursts of >= 20 readings
    # its first burst (the map and 3.5 s of readings at one log time) is published at
    # once: --delay gives the node's side of discovery time to complete (on a loaded
    # machine 0.5 s after the match was not always enough)
    bursts = _replay(launch, ros, lagging, "--message-order", "received", "--delay", "3")
    assert len(bursts) == TICKS, f"{len(bursts)} of {TICKS} readings answered"
    assert bursts == live
