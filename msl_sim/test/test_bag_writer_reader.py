"""BagWriter -> BagReader round trip, rosbag2 layout, and third-party readers (rosbags, mcap)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader as RosbagsReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from msl_runtime import contract
from msl_sim.bag.errors import BagError
from msl_sim.bag.metadata import read_metadata
from msl_sim.bag.qos_yaml import QosProfileData, from_spec, load_profiles
from msl_sim.bag.reader import BagReader
from msl_sim.bag.schema import DefinitionSource, split_definitions
from msl_sim.bag.writer import BagWriter

MSL_TYPES = ("msl_interfaces/msg/BeaconRanges", "msl_interfaces/msg/GradientReading")


def typestore_from_schemas(texts: dict[str, str]):
    """ROS2_JAZZY typestore plus every type found in the given schema texts."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for type_name, text in texts.items():
        for name, body in split_definitions(text):
            full = type_name if not name else name.replace("/", "/msg/", 1)
            if full not in store.fielddefs:
                types.update(get_types_from_msg(body, full))
    store.register(types)
    return store


@pytest.fixture(scope="module")
def store():
    src = DefinitionSource()
    return typestore_from_schemas({t: src.full_text(t).text for t in MSL_TYPES})


def _header(store, i: int):
    T = store.types
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=i, nanosec=0), frame_id=f"seq:{i}")


def odom(store, i: int) -> bytes:
    T = store.types
    v = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    msg = T["nav_msgs/msg/Odometry"](
        header=_header(store, i),
        child_frame_id="agent_0/base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](
            pose=T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=0.5 * i, y=1.0, z=0.0),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)),
            covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](linear=v, angular=v), covariance=np.zeros(36)),
    )
    return bytes(store.serialize_cdr(msg, "nav_msgs/msg/Odometry"))


def beacons(store, i: int) -> bytes:
    msg = store.types["msl_interfaces/msg/BeaconRanges"](
        header=_header(store, i), model=0, beacon_ids=["b0", "b1", "b2"],
        beacon_x=np.array([0.0, 10.0, 0.0]), beacon_y=np.array([0.0, 0.0, 10.0]),
        value=np.array([1.0 + i, math.nan, 2.0]), std=np.array([0.1, 0.1, 0.1]),
        reference_index=0, outlier_prob=0.05, max_range=50.0)
    return bytes(store.serialize_cdr(msg, "msl_interfaces/msg/BeaconRanges"))


def occupancy(store) -> bytes:
    T = store.types
    msg = T["nav_msgs/msg/OccupancyGrid"](
        header=_header(store, 0),
        info=T["nav_msgs/msg/MapMetaData"](
            map_load_time=T["builtin_interfaces/msg/Time"](sec=0, nanosec=0), resolution=1.0,
            width=3, height=2,
            origin=T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))),
        data=np.array([0, 0, 100, 0, 0, 0], dtype=np.int8))
    return bytes(store.serialize_cdr(msg, "nav_msgs/msg/OccupancyGrid"))


@pytest.fixture
def bag(tmp_path, store):
    """A finished bag: /map latched once, 50 odom and 50 beacons at 10 Hz (+ publish times)."""
    out = tmp_path / "run1"
    w = BagWriter(out)
    m = w.add_topic("/map", "nav_msgs/msg/OccupancyGrid", [from_spec(contract.LATCHED)])
    o = w.add_topic("/agent_0/odom", "nav_msgs/msg/Odometry", [from_spec(contract.ODOM.qos)])
    b = w.add_topic("/agent_0/beacons", "msl_interfaces/msg/BeaconRanges",
                    [from_spec(contract.BEACONS.qos), QosProfileData(reliability="best_effort")])
    t0 = 1_700_000_000_000_000_000
    w.write(m, occupancy(store), t0, t0 - 5, sequence=1)
    for i in range(50):
        w.write(o, odom(store, i), t0 + i * 100_000_000, t0 + i * 100_000_000 - 1000, i + 1)
        w.write(b, beacons(store, i), t0 + i * 100_000_000 + 10, None, i + 1)
    w.close()
    return out


def test_bag_directory_has_rosbag2_layout(bag):
    assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", "run1_0.mcap"]
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["relative_file_paths"] == ["run1_0.mcap"]
    assert info["message_count"] == 101
    assert info["duration"]["nanoseconds"] == 49 * 100_000_000 + 10
    assert info["starting_time"]["nanoseconds_since_epoch"] == 1_700_000_000_000_000_000
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert topics["/map"]["message_count"] == 1
    meta = topics["/map"]["topic_metadata"]
    assert meta["serialization_format"] == "cdr"
    assert meta["type_description_hash"].startswith("RIHS01_")
    assert meta["offered_qos_profiles"][0]["durability"] == "transient_local"
    assert info["files"][0]["message_count"] == 101


def test_mcap_has_ros2_profile_schemas_channel_qos_and_rosbag2_metadata_record(bag):
    with open(bag / "run1_0.mcap", "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        schemas = {s.name: s for s in summary.schemas.values()}
        assert set(schemas) == {"nav_msgs/msg/OccupancyGrid", "nav_msgs/msg/Odometry",
                                "msl_interfaces/msg/BeaconRanges"}
        assert {s.encoding for s in schemas.values()} == {"ros2msg"}
        assert schemas["nav_msgs/msg/Odometry"].data.decode() == \
            DefinitionSource().full_text("nav_msgs/msg/Odometry").text
        for ch in summary.channels.values():
            assert ch.message_encoding == "cdr"
            assert set(ch.metadata) == {"offered_qos_profiles", "topic_type_hash"}
        beacons_ch = next(c for c in summary.channels.values() if c.topic == "/agent_0/beacons")
        qos = load_profiles(beacons_ch.metadata["offered_qos_profiles"])
        assert [q.reliability for q in qos] == ["reliable", "best_effort"]
        (record,) = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
        serialized = yaml.safe_load(record.metadata["serialized_metadata"])
        assert serialized["version"] == 9 and serialized["message_count"] == 101


def test_mcap_reader_validates_every_chunk_crc(bag):
    with open(bag / "run1_0.mcap", "rb") as f:
        n = sum(1 for _ in make_reader(f, validate_crcs=True).iter_messages())
    assert n == 101


def test_round_trip_returns_the_same_bytes_times_and_sequence(bag, store):
    r = BagReader(bag)
    assert r.indexed and r.message_count == 101
    msgs = list(r.messages())
    assert [m.log_time_ns for m in msgs] == sorted(m.log_time_ns for m in msgs)
    odoms = [m for m in msgs if m.topic == "/agent_0/odom"]
    assert [m.data for m in odoms] == [odom(store, i) for i in range(50)]
    assert odoms[3].publish_time_ns == odoms[3].log_time_ns - 1000
    assert [m.sequence for m in odoms] == list(range(1, 51))
    b = [m for m in msgs if m.topic == "/agent_0/beacons"]
    assert b[0].publish_time_ns == b[0].log_time_ns  # no publish time given: log time
    assert {t.name: t.message_count for t in r.topics} == {
        "/map": 1, "/agent_0/odom": 50, "/agent_0/beacons": 50}


def test_reader_filters_topics_and_time_range(bag):
    r = BagReader(bag)
    t0 = r.start_ns
    sel = list(r.messages(topics=["/agent_0/odom"], start_ns=t0 + 1, end_ns=t0 + 1_000_000_000))
    assert [m.topic for m in sel] == ["/agent_0/odom"] * 9


def test_rosbags_opens_the_bag_directory_and_deserializes_every_message(bag):
    n = 0
    with RosbagsReader(bag) as reader:
        schemas = {c.msgtype: c.msgdef.data for c in reader.connections}
        store = typestore_from_schemas(
            {t: d for t, d in schemas.items() if t.startswith("msl_interfaces/")})
        assert {c.topic: c.msgcount for c in reader.connections} == {
            "/map": 1, "/agent_0/odom": 50, "/agent_0/beacons": 50}
        latched = next(c for c in reader.connections if c.topic == "/map")
        assert latched.ext.offered_qos_profiles[0].durability.name == "TRANSIENT_LOCAL"
        for conn, _t, raw in reader.messages():
            msg = store.deserialize_cdr(raw, conn.msgtype)
            if conn.msgtype == "msl_interfaces/msg/BeaconRanges":
                assert math.isnan(msg.value[1]) and list(msg.beacon_ids) == ["b0", "b1", "b2"]
            n += 1
    assert n == 101


def test_metadata_yaml_parses_back(bag):
    meta = read_metadata(bag)
    assert meta.message_count == 101 and meta.ros_distro
    assert [t.name for t in meta.topics] == ["/map", "/agent_0/odom", "/agent_0/beacons"]
    assert meta.topics[2].offered_qos_profiles[1].reliability == "best_effort"


def test_writer_refuses_a_non_empty_output_directory(bag):
    with pytest.raises(BagError, match="not empty"):
        BagWriter(bag)


def test_one_schema_per_type_shared_by_topics(tmp_path, store):
    w = BagWriter(tmp_path / "b")
    w.add_topic("/agent_0/odom", "nav_msgs/msg/Odometry")
    w.add_topic("/agent_1/odom", "nav_msgs/msg/Odometry")
    w.close()
    with open(w.path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert len(summary.schemas) == 1 and len(summary.channels) == 2


def test_empty_bag_is_valid(tmp_path):
    w = BagWriter(tmp_path / "empty")
    meta = w.close()
    assert meta.message_count == 0 and meta.duration_ns == 0
    r = BagReader(tmp_path / "empty")
    assert r.message_count == 0 and list(r.messages()) == []
