"""Message conversions of the MDP-agent node (rclpy message types, no node, no executor).

``gradient_sample`` reads a GradientReading into the core's
:class:`~msl_planner.verify.GradientSample`; ``decision_msg`` and ``path_msg`` build
what the node publishes on ``/sources/confirmed`` | ``/sources/rejected`` and ``plan``.
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path

from msl_interfaces.msg import GradientReading, SourceReport
from msl_planner.agent_core import Decision
from msl_planner.targets import STATUS_OF
from msl_planner.verify import GradientSample
from msl_runtime import contract as C
from msl_runtime.msgconv import set_pose


def gradient_sample(msg: GradientReading) -> GradientSample:
    """The core's reading of a GradientReading; ValueError if the arrays disagree."""
    rays = np.asarray(msg.concentration, dtype=float)
    angles = np.asarray(msg.ray_angles, dtype=float)
    if rays.shape != angles.shape or not np.all(np.isfinite(angles)):
        raise ValueError(f"{rays.size} concentrations for {angles.size} ray angles")
    if not (math.isfinite(msg.ray_length) and msg.ray_length > 0):
        raise ValueError(f"ray_length {msg.ray_length}")
    noise = float(msg.noise_std) if math.isfinite(msg.noise_std) else 0.0
    return GradientSample(float(msg.center_concentration), rays, angles, float(msg.ray_length),
                          noise)


def decision_msg(d: Decision, stamp: object, robot: str, seq: int) -> SourceReport:
    """The SourceReport of decision ``d`` (status from its outcome, id ``seq``), stamped
    ``stamp`` (the pose's tick), frame map, naming the report it answers."""
    t = d.target
    rep = SourceReport()
    rep.header.stamp = stamp
    rep.header.frame_id = C.MAP_FRAME
    rep.status = STATUS_OF[d.outcome]
    rep.robot = robot
    rep.id = seq
    rep.position.x, rep.position.y, rep.position.z = float(d.x), float(d.y), 0.0
    rep.position_std = float(t.position_std)
    rep.concentration = float(d.level if math.isfinite(d.level) else t.concentration)
    rep.report_robot = t.report_robot
    rep.report_id = int(t.report_id)
    rep.reason = d.reason
    return rep


def path_msg(xy: np.ndarray, stamp: object) -> Path:
    """nav_msgs/Path through the (N, 2) map-frame points ``xy`` (m), each pose facing the
    next point (the last one the same way as the one before)."""
    path = Path()
    path.header.stamp = stamp
    path.header.frame_id = C.MAP_FRAME
    for i in range(xy.shape[0]):
        ps = PoseStamped()
        ps.header = path.header
        nxt = xy[min(i + 1, xy.shape[0] - 1)] - xy[i] if xy.shape[0] > 1 else (1.0, 0.0)
        yaw = math.atan2(float(nxt[1]), float(nxt[0])) if np.any(nxt) else 0.0
        set_pose(ps.pose, xy[i, 0], xy[i, 1], yaw)
        path.poses.append(ps)
    return path
