"""msl_runtime.msgconv: the one OccupancyGrid <-> GridMap conversion, and pose helpers."""

import math

import numpy as np
import pytest
from geometry_msgs.msg import Pose
from nav_msgs.msg import OccupancyGrid

from msl_runtime.errors import MapError
from msl_runtime.grid import GridMap
from msl_runtime.msgconv import grid_from_msg, grid_to_msg, msg_to_values, pose_xyyaw, set_pose


def _msg(data, w=3, h=2, res=0.5, ox=-1.0) -> OccupancyGrid:
    m = OccupancyGrid()
    m.info.width, m.info.height, m.info.resolution = w, h, res
    m.info.origin.position.x = ox
    m.info.origin.orientation.w = 1.0
    m.data = data
    return m


def test_occupancy_grid_to_map_treats_unknown_as_obstacle_by_default():
    gm = grid_from_msg(_msg([0, 100, -1, 0, 0, 0]))
    np.testing.assert_array_equal(gm.grid, [[False, True, True], [False, False, False]])
    assert gm.origin == (-1.0, 0.0) and gm.resolution == 0.5
    assert gm.is_free([[-0.9, 0.1]])[0] and not gm.is_free([[-0.4, 0.1]])[0]
    lax = grid_from_msg(_msg([0, 100, -1, 0, 0, 0]), unknown_is_obstacle=False)
    assert not lax.grid[0, 2]
    assert grid_from_msg(_msg([0, 60, 0, 0, 0, 0]), occupied_threshold=70).grid.sum() == 0


@pytest.mark.parametrize("bad", ["size", "resolution", "rotated", "nan_origin", "no_free"])
def test_malformed_grids_raise_map_error_which_is_a_value_error(bad):
    m = _msg([0, 0, 0, 0, 0, 0])
    if bad == "size":
        m.data = [0, 0]
    elif bad == "resolution":
        m.info.resolution = 0.0
    elif bad == "rotated":
        m.info.origin.orientation.z = 0.7
    elif bad == "nan_origin":
        m.info.origin.position.y = math.nan
    else:
        m.data = [100] * 6
    with pytest.raises(MapError):
        grid_from_msg(m)
    assert issubclass(MapError, ValueError)


def test_grid_round_trips_through_the_message_with_custom_values():
    g = np.zeros((4, 5), bool)
    g[1, 2] = True
    gm = GridMap(g, 0.25, (1.0, -2.0))
    msg = grid_to_msg(gm)
    back = grid_from_msg(msg)
    assert back.same_as(gm)
    cov = np.full((4, 5), -1, np.int8)
    cov[0, 0] = 0
    np.testing.assert_array_equal(msg_to_values(grid_to_msg(gm, cov)), cov)


def test_pose_helpers_round_trip_yaw():
    p = Pose()
    for yaw in (-3.0, -0.5, 0.0, 1.0, math.pi):
        set_pose(p, 1.0, 2.0, yaw)
        x, y, back = pose_xyyaw(p)
        assert (x, y) == (1.0, 2.0) and math.isclose(math.cos(back), math.cos(yaw)) \
            and math.isclose(math.sin(back), math.sin(yaw), abs_tol=1e-12)
