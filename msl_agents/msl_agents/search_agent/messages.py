"""Message conversion and checks of the search-agent node (message classes, no rclpy).

Every ``*_from_msg`` raises ``ValueError`` for a malformed message; the node drops
it with a throttled warning. Unit-tested without a ROS graph.
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import PoseWithCovarianceStamped, TwistStamped
from nav_msgs.msg import OccupancyGrid

from msl_agents.search.base import Detection
from msl_agents.search_agent.core import Reading
from msl_interfaces.msg import GradientReading, SourceReport
from msl_runtime import contract as C
from msl_runtime.grid import GridMap
from msl_runtime.msgconv import msg_to_values, pose_xyyaw
from msl_runtime.ros_common import from_time_msg

__all__ = [
    "cmd_msg",
    "coverage_from_msg",
    "pose_from_msg",
    "reading_from_msg",
    "report_msg",
    "source_from_msg",
]


def reading_from_msg(msg: GradientReading) -> Reading:
    """A :class:`Reading` of a gradient message (NaN concentrations are allowed)."""
    rays = np.asarray(msg.concentration, dtype=float)
    obst = np.asarray(msg.obstacle, dtype=bool)
    ang = np.asarray(msg.ray_angles, dtype=float)
    if not (len(rays) == len(obst) == len(ang)) or len(ang) == 0:
        raise ValueError(f"{len(ang)} ray angles, {len(rays)} concentrations, "
                         f"{len(obst)} obstacle flags")
    if np.any(np.isinf(rays)) or not np.all(np.isfinite(ang)):
        raise ValueError("infinite concentration or non-finite ray angle")
    if not (math.isfinite(msg.ray_length) and msg.ray_length > 0):
        raise ValueError(f"ray_length {msg.ray_length}")
    if not (math.isfinite(msg.noise_std) and msg.noise_std >= 0):
        raise ValueError(f"noise_std {msg.noise_std}")
    if math.isinf(msg.center_concentration):
        raise ValueError("infinite centre concentration")
    return Reading(rays, obst, float(msg.center_concentration), ang, float(msg.ray_length),
                   float(msg.noise_std))


def pose_from_msg(msg: PoseWithCovarianceStamped) -> np.ndarray:
    """(3,) x, y (m), yaw (rad) of a pose estimate in the map frame."""
    x, y, yaw = pose_xyyaw(msg.pose.pose)
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise ValueError(f"non-finite pose ({x}, {y}, {yaw})")
    if msg.header.frame_id not in (C.MAP_FRAME, ""):
        raise ValueError(f"frame {msg.header.frame_id!r} is not {C.MAP_FRAME!r}")
    return np.array([x, y, yaw])


def coverage_from_msg(msg: OccupancyGrid, grid: GridMap) -> tuple[np.ndarray, float]:
    """((rows, cols) int8 cells, stamp s) of a peer's coverage map on the geometry of ``grid``.

    The cell values are checked by the coverage core when the map is received.
    """
    o = msg.info.origin.position
    if (msg.info.width, msg.info.height) != (grid.cols, grid.rows) or not all(
            math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-9) for a, b in (
                (msg.info.resolution, grid.resolution), (o.x, grid.origin[0]),
                (o.y, grid.origin[1]))):
        raise ValueError(f"{msg.info.width}x{msg.info.height} cells of {msg.info.resolution} m "
                         f"at ({o.x}, {o.y}) do not match /map")
    if msg.header.frame_id != C.MAP_FRAME:
        raise ValueError(f"frame {msg.header.frame_id!r} is not {C.MAP_FRAME!r}")
    return msg_to_values(msg), from_time_msg(msg.header.stamp)


def source_from_msg(msg: SourceReport, status: int) -> tuple[float, float, float]:
    """(stamp s, x, y m) of a report / confirmation with the expected ``status``.

    A confirmation with status 0 (REPORTED, the field's default) is accepted: publishers
    that predate the status field confirm that way on /sources/confirmed.
    """
    x, y = msg.position.x, msg.position.y
    legacy = status == SourceReport.STATUS_CONFIRMED and msg.status == SourceReport.STATUS_REPORTED
    if msg.status != status and not legacy:
        raise ValueError(f"status {msg.status}, expected {status}")
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"non-finite position ({x}, {y})")
    if msg.header.frame_id != C.MAP_FRAME:
        raise ValueError(f"frame {msg.header.frame_id!r} is not {C.MAP_FRAME!r}")
    return from_time_msg(msg.header.stamp), x, y


def report_msg(stamp: object, det: Detection, robot: str, seq: int) -> SourceReport:
    """The /sources/reported message of a detection (status REPORTED, frame map)."""
    rep = SourceReport()
    rep.header.stamp = stamp
    rep.header.frame_id = C.MAP_FRAME
    rep.status = SourceReport.STATUS_REPORTED
    rep.robot = robot
    rep.id = seq
    rep.position.x, rep.position.y = float(det.x), float(det.y)
    rep.position_std = float(det.position_std)
    rep.concentration = float(det.concentration)
    return rep


def cmd_msg(stamp: object, frame: str, v: float, w: float) -> TwistStamped:
    """A cmd_vel: forward speed ``v`` (m/s), yaw rate ``w`` (rad/s) in ``frame``."""
    out = TwistStamped()
    out.header.stamp = stamp
    out.header.frame_id = frame
    out.twist.linear.x = float(v)
    out.twist.angular.z = float(w)
    return out
