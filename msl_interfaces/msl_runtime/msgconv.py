"""Conversions between the project's numpy data and ROS messages.

Shared by the node shells (simulator, agents, planner, localization). It
imports message classes but not rclpy, so it can be unit tested without a
ROS graph.
"""

from __future__ import annotations

import array
import math

import numpy as np
from geometry_msgs.msg import Pose, Quaternion, TransformStamped
from nav_msgs.msg import OccupancyGrid

from msl_runtime.contract import MAP_FRAME
from msl_runtime.errors import MapError
from msl_runtime.grid import GridMap

OCC_FREE = 0
OCC_OBSTACLE = 100
OCC_UNKNOWN = -1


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


def set_transform(ts: TransformStamped, x: float, y: float, yaw: float) -> None:
    """Fill ``ts.transform`` in place with a planar transform (m, m, rad; z = 0)."""
    t = ts.transform
    t.translation.x = float(x)
    t.translation.y = float(y)
    t.translation.z = 0.0
    t.rotation.x = t.rotation.y = 0.0
    t.rotation.z = math.sin(0.5 * float(yaw))
    t.rotation.w = math.cos(0.5 * float(yaw))


def transform_msg(parent: str, child: str, xyyaw: object, stamp: object = None
                  ) -> TransformStamped:
    """A ``TransformStamped`` parent → child of a planar pose (x, y, yaw) (m, m, rad)."""
    ts = TransformStamped()
    ts.header.frame_id = parent
    ts.child_frame_id = child
    if stamp is not None:
        ts.header.stamp = stamp
    x, y, yaw = (float(v) for v in xyyaw)
    set_transform(ts, x, y, yaw)
    return ts


def grid_to_msg(gm: GridMap, values: np.ndarray | None = None) -> OccupancyGrid:
    """An OccupancyGrid of ``gm`` (frame ``map``); ``values`` (rows, cols) int8 overrides
    the default 0 free / 100 obstacle content (e.g. a coverage map with -1 unvisited)."""
    msg = OccupancyGrid()
    msg.header.frame_id = MAP_FRAME
    rows, cols = gm.grid.shape
    msg.info.resolution = float(gm.resolution)
    msg.info.width = int(cols)
    msg.info.height = int(rows)
    msg.info.origin.position.x = float(gm.origin[0])
    msg.info.origin.position.y = float(gm.origin[1])
    msg.info.origin.orientation.w = 1.0
    if values is None:
        values = np.where(gm.grid, OCC_OBSTACLE, OCC_FREE)
    data = np.ascontiguousarray(values, dtype=np.int8).reshape(-1)
    msg.data = array.array("b", data.tobytes())
    return msg


def msg_to_values(msg: OccupancyGrid) -> np.ndarray:
    """The (rows, cols) int8 cell values of an OccupancyGrid (row 0 = origin row).

    Raises:
        MapError: data length does not match width × height, or sizes are zero.
    """
    w, h = int(msg.info.width), int(msg.info.height)
    if w <= 0 or h <= 0 or len(msg.data) != w * h:
        raise MapError("map.data", f"occupancy grid {w}x{h} with {len(msg.data)} cells")
    return np.frombuffer(bytes(msg.data) if not isinstance(msg.data, array.array)
                         else msg.data.tobytes(), dtype=np.int8).reshape(h, w)


def grid_from_msg(msg: OccupancyGrid, occupied_threshold: int = 50,
                  unknown_is_obstacle: bool = True) -> GridMap:
    """The :class:`GridMap` of an OccupancyGrid: cells ``>= occupied_threshold`` are
    obstacles, and unknown cells (``-1``) too unless ``unknown_is_obstacle`` is False.

    The one OccupancyGrid → grid conversion of the stack (simulator tools,
    localization, planner, search agents).

    Raises:
        MapError (a ``ValueError``): wrong data size, zero sizes, non-positive or
            non-finite resolution, non-finite or rotated origin, no free cell.
    """
    res = float(msg.info.resolution)
    if not (math.isfinite(res) and res > 0):
        raise MapError("map.resolution", f"bad resolution {msg.info.resolution}")
    q = msg.info.origin.orientation
    if abs(q.x) > 1e-6 or abs(q.y) > 1e-6 or abs(q.z) > 1e-6:
        raise MapError("map.origin", "rotated map origins are not supported")
    ox, oy = float(msg.info.origin.position.x), float(msg.info.origin.position.y)
    if not (math.isfinite(ox) and math.isfinite(oy)):
        raise MapError("map.origin", "non-finite map origin")
    vals = msg_to_values(msg)
    occ = vals >= occupied_threshold
    if unknown_is_obstacle:
        occ = occ | (vals < 0)
    return GridMap(occ, res, (ox, oy))


def float32_array(values: np.ndarray) -> array.array:
    """A fast ``array('f')`` for ROS float32[] fields."""
    return array.array("f", np.ascontiguousarray(values, dtype=np.float32).tobytes())


def float64_array(values: np.ndarray) -> array.array:
    """A fast ``array('d')`` for ROS float64[] fields."""
    return array.array("d", np.ascontiguousarray(values, dtype=np.float64).tobytes())
