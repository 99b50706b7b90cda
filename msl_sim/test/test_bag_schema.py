"""Message definitions for MCAP schemas, concatenated like rosbag2 does."""

from __future__ import annotations

from pathlib import Path

import pytest

from msl_sim.bag.schema import (
    DELIMITER,
    DefinitionSource,
    ament_prefixes,
    package_share,
    parse_msg_dependencies,
    split_definitions,
)


def _msg(type_name: str) -> str:
    pkg, name = type_name.split("/")
    share = package_share(pkg, ament_prefixes())
    assert share is not None, f"{pkg} not installed"
    return (share / "msg" / f"{name}.msg").read_text()


def _rosbag2_layout(root: str, deps: list[str]) -> str:
    # The root file verbatim, then per dependency: "\n", 80 '=', "MSG: pkg/Type", its file.
    out = _msg(root)
    for dep in deps:
        out += "\n" + "=" * 80 + "\n" + f"MSG: {dep}\n" + _msg(dep)
    return out


def test_odometry_schema_is_root_text_then_dependencies_depth_first_in_sorted_order():
    d = DefinitionSource().full_text("nav_msgs/msg/Odometry")
    expected = _rosbag2_layout(
        "nav_msgs/Odometry",
        [
            "geometry_msgs/PoseWithCovariance",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
            "geometry_msgs/TwistWithCovariance",
            "geometry_msgs/Twist",
            "geometry_msgs/Vector3",
            "std_msgs/Header",
            "builtin_interfaces/Time",
        ],
    )
    assert d.encoding == "ros2msg"
    assert d.text == expected


def test_beacon_ranges_schema_appends_header_then_time_with_comments_kept():
    d = DefinitionSource().full_text("msl_interfaces/msg/BeaconRanges")
    assert d.encoding == "ros2msg"
    assert d.text == _rosbag2_layout(
        "msl_interfaces/BeaconRanges", ["std_msgs/Header", "builtin_interfaces/Time"]
    )
    assert d.text.startswith("# One round of acoustic-beacon pings")
    assert d.text.count(DELIMITER) == 2


def test_dependency_regex_skips_comments_constants_primitives_and_qualifies_local_types():
    text = (
        "# Point in a comment line is not a field\n"
        "uint8 MODE_A = 0   # constant\n"
        "std_msgs/Header header\n"
        "Point[] points   # unqualified: same package\n"
        "float64[36] covariance\n"
        "string<=8 short_name\n"
        "  geometry_msgs/Vector3[<=3] bounded\n"
        "Point again\n"
    )
    assert parse_msg_dependencies(text, "geometry_msgs") == [
        "geometry_msgs/Point",
        "geometry_msgs/Vector3",
        "std_msgs/Header",
    ]


def _fake_prefix(root: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        path = root / "share" / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    index = root / "share/ament_index/resource_index/packages"
    index.mkdir(parents=True, exist_ok=True)
    for pkg in {rel.split("/")[0] for rel in files}:
        (index / pkg).touch()
    return root


def test_a_dependency_shared_by_two_fields_is_appended_once(tmp_path):
    prefix = _fake_prefix(tmp_path, {
        "a/msg/Root.msg": "b/Left left\nb/Right right\n",
        "b/msg/Left.msg": "c/Leaf leaf\n",
        "b/msg/Right.msg": "c/Leaf leaf\nint32 x\n",
        "c/msg/Leaf.msg": "float64 v\n",
    })  # fmt: skip
    d = DefinitionSource([prefix]).full_text("a/msg/Root")
    headers = [name for name, _ in split_definitions(d.text)[1:]]
    assert headers == ["b/Left", "c/Leaf", "b/Right"]


def test_first_prefix_registering_the_package_wins(tmp_path):
    first = _fake_prefix(tmp_path / "one", {"p/msg/T.msg": "int32 first\n"})
    second = _fake_prefix(tmp_path / "two", {"p/msg/T.msg": "int32 second\n"})
    assert DefinitionSource([first, second]).full_text("p/msg/T").text == "int32 first\n"
    assert DefinitionSource([second, first]).full_text("p/msg/T").text == "int32 second\n"


def test_missing_msg_file_falls_back_to_idl_like_rosbag2(tmp_path):
    prefix = _fake_prefix(tmp_path, {
        "p/msg/T.msg": "q/Missing m\n",
        "p/msg/T.idl": '#include "q/msg/Other.idl"\nmodule p { };\n',
        "q/msg/Other.idl": "module q { };\n",
    })  # fmt: skip
    d = DefinitionSource([prefix]).full_text("p/msg/T")
    assert d.encoding == "ros2idl"
    assert d.text == (
        DELIMITER + "IDL: p/msg/T\n" + '#include "q/msg/Other.idl"\nmodule p { };\n'
        + "\n" + DELIMITER + "IDL: q/msg/Other\n" + "module q { };\n"
    )


def test_unknown_type_gives_an_empty_definition_not_an_error(tmp_path):
    d = DefinitionSource([tmp_path]).full_text("nope/msg/Nothing")
    assert (d.encoding, d.text) == ("", "")


def test_type_hash_comes_from_the_generated_type_description():
    h = DefinitionSource().type_hash("nav_msgs/msg/Odometry")
    assert h.startswith("RIHS01_") and len(h) == len("RIHS01_") + 64


@pytest.mark.parametrize("type_name", ["nav_msgs/msg/Odometry", "msl_interfaces/msg/BeaconRanges",
                                       "msl_interfaces/msg/GradientReading"])
def test_schema_text_is_understood_by_mcap_ros2_and_rosbags(type_name):
    from mcap_ros2._dynamic import generate_dynamic
    from rosbags.typesys import get_types_from_msg

    d = DefinitionSource().full_text(type_name)
    decoders = generate_dynamic(type_name, d.text)
    assert type_name in decoders
    types = {}
    for name, body in split_definitions(d.text):
        full = type_name if not name else name.replace("/", "/msg/", 1)
        types.update(get_types_from_msg(body, full))
    assert type_name in types
