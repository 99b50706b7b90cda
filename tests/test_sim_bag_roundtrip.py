"""Record a real simulator run, replay it, and compare; rosbags reads every message."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
import yaml

pytestmark = [pytest.mark.ros, pytest.mark.slow]

DATA = Path(__file__).resolve().parent / "data"
EXCLUDE = "^/rosout$|^/parameter_events$"


def _counts(bag: Path) -> dict[str, tuple[str, int]]:
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: (t["topic_metadata"]["type"], t["message_count"])
            for t in meta["topics_with_message_count"]}


def _record(launch, out: Path, name: str):
    rec = launch(["msl-bag", "record", "-o", str(out), "-x", EXCLUDE, "--use-sim-time"],
                 name=name)
    time.sleep(1.0)
    return rec


def test_recorded_sim_run_replays_with_equal_topics_types_and_counts(launch, tmp_path):
    bag1, bag2 = tmp_path / "bag1", tmp_path / "bag2"
    rec1 = _record(launch, bag1, "rec1")
    drv = launch(["scripted-driver", "--ros-args", "-p", "robots:=[agent_0,agent_1,mdp_agent]",
                  "-p", "use_sim_time:=true"], name="driver")
    sim = launch(["msl-sim", "--ros-args", "-p", f"scenario:={DATA / 'two_rooms.yaml'}",
                  "-p", "perfect_localization:=true", "-p", "max_ticks:=150",
                  "-p", "wait_subscribers:=1", "-p", "write_report:=false"], name="sim")
    assert sim.proc.wait(timeout=120) == 0, sim.output()[-2000:]
    drv.stop()
    time.sleep(0.5)
    assert rec1.stop() == 0, rec1.output()[-2000:]
    recorded = _counts(bag1)
    for robot in ("agent_0", "agent_1", "mdp_agent"):
        for topic in ("gradient", "beacons", "odom", "ground_truth", "pose", "cmd_vel"):
            assert recorded[f"/{robot}/{topic}"][1] == 150, (robot, topic, recorded)
    assert recorded["/clock"][1] == 150
    assert recorded["/map"][1] == 1

    rec2 = _record(launch, bag2, "rec2")
    play = launch(["msl-bag", "play", str(bag1), "--rate", "5", "--wait-for-subscribers", "20"],
                  name="play")
    assert play.proc.wait(timeout=120) == 0, play.output()[-2000:]
    time.sleep(1.0)
    assert rec2.stop() == 0, rec2.output()[-2000:]
    replayed = _counts(bag2)
    assert replayed == recorded


def test_rosbags_opens_the_recorded_bag_and_deserializes_every_message(launch, tmp_path):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    bag = tmp_path / "bag"
    rec = _record(launch, bag, "rec")
    drv = launch(["scripted-driver", "--ros-args", "-p", "robots:=[agent_0,agent_1,mdp_agent]",
                  "-p", "use_sim_time:=true"], name="driver")
    sim = launch(["msl-sim", "--ros-args", "-p", f"scenario:={DATA / 'two_rooms.yaml'}",
                  "-p", "max_ticks:=40", "-p", "wait_subscribers:=1", "-p",
                  "perfect_localization:=true", "-p", "write_report:=false"], name="sim")
    assert sim.proc.wait(timeout=120) == 0
    drv.stop()
    rec.stop()

    store = get_typestore(Stores.ROS2_JAZZY)
    n = 0
    with Reader(bag) as reader:
        for conn in reader.connections:
            if conn.msgtype.startswith("msl_interfaces/"):
                # the schema is the type's text followed by its dependencies (rosbag2 style)
                parts = conn.msgdef.data.split("=" * 80 + "\n")
                types = get_types_from_msg(parts[0], conn.msgtype)
                for part in parts[1:]:
                    head, _, body = part.partition("\n")
                    name = head.removeprefix("MSG: ").strip()
                    if name not in store.fielddefs:
                        types.update(get_types_from_msg(body, name))
                store.register(types)
        for conn, _t, raw in reader.messages():
            msg = store.deserialize_cdr(raw, conn.msgtype)
            assert msg is not None
            if conn.msgtype == "msl_interfaces/msg/BeaconRanges":
                assert len(msg.value) == len(msg.beacon_x) == 4
            n += 1
    assert n >= 40 * 3 * 6
