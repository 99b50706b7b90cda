"""Message conversions and node parameters, without a ROS graph."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry

from msl_interfaces.msg import BeaconRanges
from msl_localization.errors import MeasurementError, ParameterError
from msl_localization.filters import Estimate, FilterConfig
from msl_localization.node_config import LocalizationConfig
from msl_localization.ros_convert import (
    fill_pose_msg,
    initial_pose_from_msg,
    particles_msg,
    pose_from_odom,
    reading_from_msg,
)
from msl_runtime.msgconv import set_pose
from msl_runtime.params import from_mapping, yaml_defaults

CONFIG = Path(__file__).resolve().parents[1] / "config"


def beacons_msg(values: list[float], model: int = BeaconRanges.MODEL_RANGE) -> BeaconRanges:
    m = BeaconRanges()
    m.header.frame_id = "map"
    m.model = model
    m.beacon_ids = ["b0", "b1", "b2", "b3"]
    m.beacon_x = [0.0, 30.0, 30.0, 0.0]
    m.beacon_y = [0.0, 0.0, 20.0, 20.0]
    m.value = values
    m.std = [0.2] * 4
    m.outlier_prob = 0.05
    m.max_range = 36.1
    return m


def test_reading_from_message_keeps_values_and_marks_missed_pings() -> None:
    r = reading_from_msg(beacons_msg([5.0, float("nan"), 20.0, 15.0]))
    assert r.model == "range"
    np.testing.assert_array_equal(r.beacon_xy[:, 0], [0, 30, 30, 0])
    assert math.isnan(r.values[1]) and r.values[2] == 20.0
    assert r.outlier_prob == pytest.approx(0.05) and r.max_range == pytest.approx(36.1)
    t = reading_from_msg(beacons_msg([0.0, 3.0, 1.0, -2.0], BeaconRanges.MODEL_TDOA))
    assert t.model == "tdoa" and t.reference == 0


def malformed_messages() -> list[BeaconRanges]:
    out = []
    m = beacons_msg([float("nan")] * 4)  # every ping missed
    out.append(m)
    m = beacons_msg([1.0, 2.0, 3.0, 4.0])
    m.value = [1.0, 2.0, 3.0]  # wrong size
    out.append(m)
    m = beacons_msg([1.0, 2.0, 3.0, 4.0])
    m.beacon_ids = ["b0"]
    out.append(m)
    m = beacons_msg([1.0, 2.0, float("inf"), 4.0])
    out.append(m)
    m = beacons_msg([1.0, 2.0, 3.0, 4.0])
    m.std = [0.2, float("nan"), 0.2, 0.2]
    out.append(m)
    m = beacons_msg([1.0, 2.0, 3.0, 4.0])
    m.model = 7
    out.append(m)
    m = beacons_msg([1.0, 2.0, 3.0, 4.0])
    m.beacon_x = [0.0, float("nan"), 30.0, 0.0]
    out.append(m)
    m = beacons_msg([0.0, 2.0, 3.0, 4.0], BeaconRanges.MODEL_TDOA)
    m.reference_index = 9
    out.append(m)
    m = beacons_msg([1.0, 2.0, 3.0, 4.0])
    m.header.frame_id = "agent_0/base_link"
    out.append(m)
    m = beacons_msg([1.0, 2.0, 3.0, 4.0])
    m.outlier_prob = 1.5
    out.append(m)
    m = BeaconRanges()  # empty
    out.append(m)
    return out


@pytest.mark.parametrize("msg", malformed_messages())
def test_malformed_beacon_message_is_rejected(msg: BeaconRanges) -> None:
    with pytest.raises(MeasurementError):
        reading_from_msg(msg)


def test_odometry_pose_and_nan_rejection() -> None:
    o = Odometry()
    set_pose(o.pose.pose, 1.0, 2.0, 0.5)
    np.testing.assert_allclose(pose_from_odom(o), [1.0, 2.0, 0.5])
    o.pose.pose.position.x = float("nan")
    with pytest.raises(MeasurementError):
        pose_from_odom(o)


def test_initial_pose_uses_the_xy_yaw_block_or_the_default() -> None:
    m = PoseWithCovarianceStamped()
    m.header.frame_id = "map"
    set_pose(m.pose.pose, 3.0, 4.0, -1.0)
    default = np.diag([0.25, 0.25, 0.07])
    pose, cov = initial_pose_from_msg(m, default)
    np.testing.assert_allclose(pose, [3.0, 4.0, -1.0])
    np.testing.assert_array_equal(cov, default)
    c = np.zeros((6, 6))
    c[0, 0], c[1, 1], c[5, 5], c[0, 1], c[1, 0] = 0.1, 0.2, 0.3, 0.05, 0.05
    m.pose.covariance = c.ravel().tolist()
    _, cov = initial_pose_from_msg(m, default)
    np.testing.assert_allclose(cov, [[0.1, 0.05, 0], [0.05, 0.2, 0], [0, 0, 0.3]])
    m.header.frame_id = "odom"
    with pytest.raises(MeasurementError):
        initial_pose_from_msg(m, default)


def test_pose_message_carries_the_estimate_and_covariance() -> None:
    m = PoseWithCovarianceStamped()
    cov = np.array([[0.1, 0.01, 0.0], [0.01, 0.2, 0.02], [0.0, 0.02, 0.3]])
    fill_pose_msg(m, Estimate(np.array([1.0, 2.0, math.pi / 2]), cov))
    assert m.pose.pose.position.x == 1.0 and m.pose.pose.position.y == 2.0
    assert m.pose.pose.orientation.z == pytest.approx(math.sin(math.pi / 4))
    c6 = np.asarray(m.pose.covariance).reshape(6, 6)
    assert c6[0, 0] == 0.1 and c6[1, 5] == 0.02 and c6[5, 5] == 0.3 and c6[2, 2] == 0.0


def test_particles_are_decimated() -> None:
    p = np.column_stack([np.arange(1000.0), np.zeros(1000), np.zeros(1000)])
    msg = particles_msg(p, 200)
    assert len(msg.poses) == 200 and msg.header.frame_id == "map"
    assert msg.poses[1].position.x == 5.0
    assert len(particles_msg(p[:50], 200).poses) == 50


def test_node_yaml_mirrors_the_dataclass_defaults() -> None:
    shipped = yaml.safe_load((CONFIG / "localization.yaml").read_text())
    assert shipped == yaml_defaults(LocalizationConfig, "localization")


def test_node_parameters_map_to_the_core_config() -> None:
    cfg = from_mapping(LocalizationConfig, {"variant": "kld", "speed_std": 0.5})
    fc = cfg.filter_config()
    assert fc.variant == "kld" and fc.motion.speed_std == 0.5 and fc.alphas == (0.001, 0.1)
    # the node's defaults are the core's: the default variant with its own defaults
    default = LocalizationConfig().filter_config()
    assert default.variant == FilterConfig().variant == "tempered_augmented"
    assert default.zero_motion == 0 and default.alphas == (0.001, 0.1)
    pre = from_mapping(LocalizationConfig, {"variant": "preprocessed_triple"}).filter_config()
    assert pre.zero_motion == 5 and pre.alphas == (0.0, 0.0)


def test_pose_readers_are_one_count_for_every_robot_or_one_per_robot() -> None:
    assert LocalizationConfig().pose_readers() == {"agent_0": 0, "agent_1": 0, "mdp_agent": 0}
    one = from_mapping(LocalizationConfig, {"robots": ["a", "b"], "wait_pose_readers": [4]})
    assert one.pose_readers() == {"a": 4, "b": 4}
    each = from_mapping(LocalizationConfig, {"robots": ["a", "b"], "wait_pose_readers": [4, 3]})
    assert each.pose_readers() == {"a": 4, "b": 3}


@pytest.mark.parametrize(
    ("values", "field"),
    [
        ({"variant": "amcl"}, "variant"),
        ({"n_particles": 2}, "n_particles"),
        ({"speed_std": -1.0}, "speed_std"),
        ({"robots": []}, "robots"),
        ({"robots": ["a", "a"]}, "robots"),
        ({"kld_epsilon": 2.0}, "kld_epsilon"),
        ({"particles": 3}, "particles"),
        ({"n_particles": "many"}, "n_particles"),
        ({"wait_pose_readers": [1, 2]}, "wait_pose_readers"),  # 3 robots by default
        ({"wait_pose_readers": []}, "wait_pose_readers"),
        ({"wait_pose_readers": [-1]}, "wait_pose_readers"),
        ({"wait_pose_readers": 3}, "wait_pose_readers"),
        ({"match_timeout": -1.0}, "match_timeout"),
    ],
)
def test_bad_node_parameters_name_the_field(values: dict, field: str) -> None:
    with pytest.raises(ParameterError) as e:
        from_mapping(LocalizationConfig, values)
    assert e.value.field == field
