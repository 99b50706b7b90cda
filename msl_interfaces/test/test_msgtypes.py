"""Message types by name and messages as YAML (msl-topic echo), map -> odom math."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from msl_runtime.geometry import compose, inverse, map_to_odom
from msl_runtime.msgtypes import field_path, import_message_type, message_yaml, to_plain


def test_types_resolve_by_name_for_any_installed_package():
    from nav_msgs.msg import Odometry
    from tf2_msgs.msg import TFMessage

    from msl_interfaces.msg import BeaconRanges

    assert import_message_type("nav_msgs/msg/Odometry") is Odometry
    assert import_message_type("tf2_msgs/msg/TFMessage") is TFMessage
    assert import_message_type("msl_interfaces/BeaconRanges") is BeaconRanges
    for bad in ("nope_msgs/msg/X", "nav_msgs/msg/Nope", "Odometry"):
        with pytest.raises(ImportError):
            import_message_type(bad)


def test_echo_yaml_is_field_ordered_nested_and_parses_back():
    from msl_interfaces.msg import BeaconRanges

    m = BeaconRanges()
    m.header.frame_id = "map"
    m.header.stamp.sec = 3
    m.beacon_ids = ["b0", "b1"]
    m.value = [1.5, math.nan]
    text = message_yaml(m)
    assert text.splitlines()[0] == "header:"
    back = yaml.safe_load(text)
    assert list(back) == list(m.get_fields_and_field_types())
    assert back["header"] == {"stamp": {"sec": 3, "nanosec": 0}, "frame_id": "map"}
    assert back["value"][0] == 1.5 and math.isnan(back["value"][1])


def test_long_arrays_are_truncated_unless_full_length():
    from nav_msgs.msg import OccupancyGrid

    g = OccupancyGrid()
    g.data = [0] * 300
    assert to_plain(g)["data"] == [0] * 128 + ["..."]
    assert len(to_plain(g, truncate_length=None)["data"]) == 300
    assert to_plain(g, no_arr=True)["data"] == "<array type: sequence<int8>, length: 300>"


def test_field_paths_reach_nested_fields_and_name_a_missing_one():
    from tf2_msgs.msg import TFMessage

    from msl_runtime.msgconv import transform_msg

    tf = TFMessage(transforms=[transform_msg("map", "a/odom", (1.0, 2.0, 0.0))])
    assert field_path(tf, "transforms[0].child_frame_id") == "a/odom"
    assert field_path(tf, "transforms[0].transform.translation.y") == 2.0
    with pytest.raises(KeyError, match="nope"):
        field_path(tf, "transforms[0].nope")


def test_map_to_odom_chained_with_odometry_gives_the_estimate():
    rng = np.random.default_rng(3)
    est = np.column_stack([rng.uniform(-20, 20, (50, 2)), rng.uniform(-math.pi, math.pi, 50)])
    odo = np.column_stack([rng.uniform(-20, 20, (50, 2)), rng.uniform(-math.pi, math.pi, 50)])
    corr = map_to_odom(est, odo)
    np.testing.assert_allclose(compose(corr, odo), est, atol=1e-9)
    np.testing.assert_allclose(compose(odo, inverse(odo)), np.zeros((50, 3)), atol=1e-9)
    # odometry that agrees with the estimate needs no correction
    np.testing.assert_allclose(map_to_odom(est, est), np.zeros((50, 3)), atol=1e-9)


def test_sequence_gaps_count_skipped_numbers_and_rebase_on_a_new_writer():
    from msl_runtime.ros_common import SequenceGaps

    g = SequenceGaps()
    assert [g.add(s) for s in (5, 6, 7, 10, 11)] == [0, 0, 0, 2, 0]  # joined late at 5: no loss
    assert g.add(1) == 0 and g.add(4) == 2  # a restarted publisher starts a new baseline
    assert g.lost == 4
