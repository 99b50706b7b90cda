"""The search agent's message checks: malformed messages raise, good ones convert."""

import math

import numpy as np
import pytest
from geometry_msgs.msg import PoseWithCovarianceStamped

from msl_agents.search.base import Detection
from msl_agents.search_agent import messages as M
from msl_interfaces.msg import GradientReading, SourceReport
from msl_runtime.grid import GridMap
from msl_runtime.msgconv import grid_to_msg, set_pose
from msl_runtime.ros_common import to_time_msg


def _gradient(**over):
    g = GradientReading()
    g.ray_angles = [-1.0, 0.0, 1.0]
    g.ray_length = 1.5
    g.concentration = [0.1, float("nan"), 0.3]
    g.obstacle = [False, True, False]
    g.center_concentration = 0.2
    g.noise_std = 0.01
    for k, v in over.items():
        setattr(g, k, v)
    return g


def test_gradient_reading_converts_and_keeps_nan_for_obstacle_rays():
    rd = M.reading_from_msg(_gradient())
    assert rd.rays.shape == (3,) and math.isnan(rd.rays[1]) and rd.obstacle.tolist() == [
        False, True, False]
    assert rd.center == pytest.approx(0.2) and rd.length == 1.5


@pytest.mark.parametrize("over", [
    {"concentration": [0.1, 0.2]},
    {"obstacle": [False]},
    {"ray_angles": [], "concentration": [], "obstacle": []},
    {"ray_length": 0.0},
    {"ray_length": float("nan")},
    {"noise_std": -1.0},
    {"concentration": [0.1, float("inf"), 0.3]},
    {"center_concentration": float("inf")},
])
def test_malformed_gradient_raises(over):
    with pytest.raises(ValueError):
        M.reading_from_msg(_gradient(**over))


def _pose(x=1.0, y=2.0, yaw=0.5, frame="map"):
    p = PoseWithCovarianceStamped()
    p.header.frame_id = frame
    set_pose(p.pose.pose, x, y, yaw)
    return p


def test_pose_estimate_in_the_map_frame_converts():
    assert np.allclose(M.pose_from_msg(_pose()), [1.0, 2.0, 0.5])
    for bad in (_pose(x=math.nan), _pose(frame="agent_0/odom")):
        with pytest.raises(ValueError):
            M.pose_from_msg(bad)


def test_coverage_map_must_match_the_known_map():
    grid = GridMap(np.zeros((3, 4), dtype=bool), 0.5, (1.0, -2.0))
    values = np.full((3, 4), -1, np.int8)
    values[1, 2] = 0
    msg = grid_to_msg(grid, values)
    msg.header.stamp = to_time_msg(2.5)
    got, stamp = M.coverage_from_msg(msg, grid)
    assert np.array_equal(got, values) and stamp == 2.5
    other = GridMap(np.zeros((3, 4), dtype=bool), 0.5, (0.0, -2.0))
    with pytest.raises(ValueError, match="do not match"):
        M.coverage_from_msg(grid_to_msg(other, values), grid)
    msg.header.frame_id = "odom"
    with pytest.raises(ValueError, match="frame"):
        M.coverage_from_msg(msg, grid)


def test_source_messages_need_their_status_a_finite_position_and_the_map_frame():
    r = M.report_msg(to_time_msg(1.5), Detection(0, 0, 3.0, 4.0, 0.2, 0.9), "agent_1", 7)
    assert (r.status, r.robot, r.id, r.header.frame_id) == (SourceReport.STATUS_REPORTED,
                                                            "agent_1", 7, "map")
    assert M.source_from_msg(r, SourceReport.STATUS_REPORTED) == (1.5, 3.0, 4.0)
    r.status = SourceReport.STATUS_REJECTED
    with pytest.raises(ValueError, match="status"):
        M.source_from_msg(r, SourceReport.STATUS_CONFIRMED)
    with pytest.raises(ValueError, match="status"):
        M.source_from_msg(r, SourceReport.STATUS_REPORTED)
    r.status = SourceReport.STATUS_REPORTED  # a confirmation without status (older publishers)
    assert M.source_from_msg(r, SourceReport.STATUS_CONFIRMED) == (1.5, 3.0, 4.0)
    r.position.x = math.nan
    with pytest.raises(ValueError, match="non-finite"):
        M.source_from_msg(r, SourceReport.STATUS_REPORTED)


def test_command_message_carries_the_stamp_and_frame():
    c = M.cmd_msg(to_time_msg(0.3), "agent_0/base_link", 0.5, -0.2)
    assert (c.header.stamp.sec, c.header.stamp.nanosec) == (0, 300_000_000)
    assert (c.twist.linear.x, c.twist.angular.z, c.header.frame_id) == (0.5, -0.2,
                                                                        "agent_0/base_link")
