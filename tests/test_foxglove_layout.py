"""The shipped Foxglove layout fits the sample bag: every topic it names is there, with a
type its panel shows; the robots' frames are on /tf; the bag is chunk-compressed."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

SAMPLE = Path(__file__).resolve().parents[1] / "bags" / "sample"
LAYOUT = SAMPLE / "foxglove_layout.json"
#: ROS types Foxglove's 3D panel renders (the ones this layout uses).
THREE_D = {"nav_msgs/msg/OccupancyGrid", "geometry_msgs/msg/PoseArray", "nav_msgs/msg/Path",
           "visualization_msgs/msg/MarkerArray", "geometry_msgs/msg/PoseWithCovarianceStamped",
           "geometry_msgs/msg/PoseStamped", "tf2_msgs/msg/TFMessage"}
NUMERIC = {"float", "double", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64",
           "uint64", "boolean"}


@pytest.fixture(scope="module")
def layout() -> dict:
    return json.loads(LAYOUT.read_text())


@pytest.fixture(scope="module")
def bag_types() -> dict[str, str]:
    from msl_sim.bag.reader import BagReader

    return {t.name: t.type for t in BagReader(SAMPLE).topics if t.message_count}


def _panels(layout: dict) -> dict[str, dict]:
    return layout["configById"]


def _leaves(node: object) -> list[str]:
    if isinstance(node, str):
        return [node]
    return _leaves(node["first"]) + _leaves(node["second"])


def test_the_mosaic_shows_every_configured_panel(layout):
    assert sorted(_leaves(layout["layout"])) == sorted(_panels(layout))


def test_every_3d_topic_is_in_the_bag_with_a_type_the_3d_panel_renders(layout, bag_types):
    (three_d,) = [c for k, c in _panels(layout).items() if k.startswith("3D!")]
    for topic in three_d["topics"]:
        assert topic in bag_types, f"{topic} (3D panel) is not in the sample bag"
        assert bag_types[topic] in THREE_D, (topic, bag_types[topic])
    wanted = {"nav_msgs/msg/OccupancyGrid", "geometry_msgs/msg/PoseArray", "nav_msgs/msg/Path",
              "visualization_msgs/msg/MarkerArray"}  # map / coverage, particles, plans, sources
    assert wanted <= {bag_types[t] for t in three_d["topics"]}
    assert {"/map", "/coverage_map"} <= set(three_d["topics"])


def test_robots_frames_the_3d_panel_shows_are_on_tf(layout, bag_types):
    from rclpy.serialization import deserialize_message
    from tf2_msgs.msg import TFMessage

    from msl_sim.bag.reader import BagReader

    assert bag_types.get("/tf") == "tf2_msgs/msg/TFMessage"
    frames, edges = set(), set()
    for m in BagReader(SAMPLE).messages(topics=["/tf"]):
        for t in deserialize_message(m.data, TFMessage).transforms:
            frames |= {t.header.frame_id, t.child_frame_id}
            edges.add((t.header.frame_id, t.child_frame_id))
    (three_d,) = [c for k, c in _panels(layout).items() if k.startswith("3D!")]
    named = {k.removeprefix("frame:") for k in three_d["transforms"]}
    assert named <= frames, named - frames
    assert three_d["followTf"] == "map"
    for robot in ("agent_0", "agent_1", "mdp_agent"):  # map -> odom -> base_link per robot
        assert ("map", f"{robot}/odom") in edges
        assert (f"{robot}/odom", f"{robot}/base_link") in edges


def _field_type(type_name: str, field: str) -> str | None:
    from msl_runtime.msgtypes import import_message_type

    return import_message_type(type_name).get_fields_and_field_types().get(field)


def test_text_and_plot_panels_name_bag_topics_and_numeric_fields(layout, bag_types):
    seen = 0
    for key, cfg in _panels(layout).items():
        kind = key.split("!")[0]
        if kind in ("RawMessages", "Table"):
            topic = cfg["topicPath"].split(".")[0]
            assert topic in bag_types, (key, topic)
            seen += 1
        elif kind == "Plot":
            for path in cfg["paths"]:
                topic, field = path["value"].split(".", 1)
                assert topic in bag_types, (key, topic)
                assert _field_type(bag_types[topic], field) in NUMERIC, (key, path["value"])
                seen += 1
    assert seen >= 4
    assert bag_types["/mission/status"] == "msl_interfaces/msg/MissionStatus"


def test_the_sample_bag_is_chunk_compressed_with_zstd():
    from mcap.reader import make_reader

    for f in sorted(SAMPLE.glob("*.mcap")):
        with open(f, "rb") as fh:
            summary = make_reader(fh).get_summary()
        assert summary.chunk_indexes
        assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
