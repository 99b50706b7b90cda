"""Conversions between the project's numpy data and ROS messages.

Shared by the node shells (simulator, agents, planner, localization). It
imports message classes but not rclpy, so it can be unit tested without a
ROS graph.
"""

from __future__ import annotations

import array
import math
from typing import NamedTuple

import numpy as np
from geometry_msgs.msg import Pose, Quaternion
from nav_msgs.msg import OccupancyGrid

from msl_sim.contract import MAP_FRAME

OCC_FREE = 0
OCC_OBSTACLE = 100
OCC_UNKNOWN = -1


class GridMap(NamedTuple):
    """An occupancy grid as numpy data.

    ``grid`` is (rows, cols) bool, True = obstacle, row 0 = southern-most row;
    cell (c, r) covers [ox + c·res, ox + (c+1)·res) × [oy + r·res, oy + (r+1)·res).
    """

    grid: np.ndarray
    resolution: float
    origin_x: float = 0.0
    origin_y: float = 0.0


def yaw_to_quaternion(yaw: float) -> Quaternion:
    """Quaternion of a rotation by ``yaw`` rad about z."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def quaternion_to_yaw(q: Quaternion) -> float:
    """Yaw (rad, (-π, π]) of a quaternion (rotation about z assumed dominant)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def set_pose(pose: Pose, x: float, y: float, yaw: float) -> None:
    """Fill ``pose`` in place with a planar pose (m, m, rad)."""
    pose.position.x = float(x)
    pose.position.y = float(y)
    pose.position.z = 0.0
    pose.orientation = yaw_to_quaternion(float(yaw))


def pose_xyyaw(pose: Pose) -> tuple[float, float, float]:
    """(x, y, yaw) of a ``geometry_msgs/Pose``."""
    return pose.position.x, pose.position.y, quaternion_to_yaw(pose.orientation)


def grid_to_msg(gm: GridMap, values: np.ndarray | None = None) -> OccupancyGrid:
    """An OccupancyGrid of ``gm`` (frame ``map``); ``values`` (rows, cols) int8 overrides
    the default 0 free / 100 obstacle content (e.g. a coverage map with -1 unvisited)."""
    msg = OccupancyGrid()
    msg.header.frame_id = MAP_FRAME
    rows, cols = gm.grid.shape
    msg.info.resolution = float(gm.resolution)
    msg.info.width = int(cols)
    msg.info.height = int(rows)
    msg.info.origin.position.x = float(gm.origin_x)
    msg.info.origin.position.y = float(gm.origin_y)
    msg.info.origin.orientation.w = 1.0
    if values is None:
        values = np.where(gm.grid, OCC_OBSTACLE, OCC_FREE)
    data = np.ascontiguousarray(values, dtype=np.int8).reshape(-1)
    msg.data = array.array("b", data.tobytes())
    return msg


def msg_to_values(msg: OccupancyGrid) -> np.ndarray:
    """The (rows, cols) int8 cell values of an OccupancyGrid (row 0 = origin row).

    Raises:
        ValueError: data length does not match width × height, or sizes are zero.
    """
    w, h = int(msg.info.width), int(msg.info.height)
    if w <= 0 or h <= 0 or len(msg.data) != w * h:
        raise ValueError(f"occupancy grid {w}x{h} with {len(msg.data)} cells")
    return np.frombuffer(bytes(msg.data) if not isinstance(msg.data, array.array)
                         else msg.data.tobytes(), dtype=np.int8).reshape(h, w)


def msg_to_grid(msg: OccupancyGrid, occupied_threshold: int = 50) -> GridMap:
    """A GridMap from an OccupancyGrid: cells ≥ threshold (or unknown) are obstacles.

    Raises:
        ValueError: malformed grid (see :func:`msg_to_values`) or non-positive resolution.
    """
    if not (msg.info.resolution > 0 and math.isfinite(msg.info.resolution)):
        raise ValueError(f"bad resolution {msg.info.resolution}")
    vals = msg_to_values(msg)
    grid = (vals >= occupied_threshold) | (vals < 0)
    return GridMap(grid, float(msg.info.resolution), float(msg.info.origin.position.x),
                   float(msg.info.origin.position.y))


def float32_array(values: np.ndarray) -> array.array:
    """A fast ``array('f')`` for ROS float32[] fields."""
    return array.array("f", np.ascontiguousarray(values, dtype=np.float32).tobytes())


def float64_array(values: np.ndarray) -> array.array:
    """A fast ``array('d')`` for ROS float64[] fields."""
    return array.array("d", np.ascontiguousarray(values, dtype=np.float64).tobytes())
