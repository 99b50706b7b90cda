"""Conversions between ROS messages and the localization core (no rclpy).

Message classes only, so the conversions and their validation are unit-tested
without a ROS graph. Every ``*_from_msg`` raises :class:`MeasurementError`
(a ``ValueError``) for a malformed message, with a reason the node logs in
its throttled warning.
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Pose, PoseArray, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry

from msl_interfaces.msg import BeaconRanges
from msl_localization.errors import MeasurementError
from msl_localization.filters import Estimate
from msl_localization.models import RANGE, TDOA, BeaconReading
from msl_runtime.contract import MAP_FRAME
from msl_runtime.msgconv import pose_xyyaw, set_pose

_MODELS = {BeaconRanges.MODEL_RANGE: RANGE, BeaconRanges.MODEL_TDOA: TDOA}
# (x, y, yaw) rows/columns of the 6×6 (x, y, z, roll, pitch, yaw) covariance
_IDX = (0, 1, 5)


def reading_from_msg(msg: BeaconRanges) -> BeaconReading:
    """A validated :class:`BeaconReading` from a ``BeaconRanges`` message.

    A NaN value is a missed ping (that beacon is skipped). Rejected: unknown
    model, arrays of different lengths (``beacon_ids`` may be empty), no
    beacons, non-finite beacon positions, infinite values, every value
    missing, a present value without a positive finite std, a bad TDoA
    reference, ``outlier_prob`` outside [0, 1), a frame other than ``map``.
    """
    if msg.header.frame_id not in ("", MAP_FRAME):
        raise MeasurementError(f"frame {msg.header.frame_id!r}, expected {MAP_FRAME!r}")
    model = _MODELS.get(int(msg.model))
    if model is None:
        raise MeasurementError(f"unknown beacon model {msg.model}")
    bx = np.asarray(msg.beacon_x, dtype=float)
    by = np.asarray(msg.beacon_y, dtype=float)
    vals = np.asarray(msg.value, dtype=float)
    std = np.asarray(msg.std, dtype=float)
    n = bx.size
    if n == 0 or not (by.size == vals.size == std.size == n) or len(msg.beacon_ids) not in (0, n):
        raise MeasurementError(
            f"array sizes differ or are empty: ids {len(msg.beacon_ids)}, x {bx.size}, "
            f"y {by.size}, value {vals.size}, std {std.size}"
        )
    outlier = float(msg.outlier_prob)
    max_range = float(msg.max_range)
    if not math.isfinite(outlier) or not 0.0 <= outlier < 1.0:
        raise MeasurementError(f"outlier_prob {outlier} outside [0, 1)")
    if not math.isfinite(max_range) or max_range < 0.0:
        raise MeasurementError(f"bad max_range {max_range}")
    reading = BeaconReading(
        model,
        np.column_stack([bx, by]),
        vals,
        std,
        int(msg.reference_index),
        outlier,
        max_range,
    )
    reading.validate()
    return reading


def pose_from_odom(msg: Odometry) -> np.ndarray:
    """``(3,)`` x, y, yaw of an odometry message; raises MeasurementError if not finite."""
    p = np.array(pose_xyyaw(msg.pose.pose), dtype=float)
    q = msg.pose.pose.orientation
    if not np.all(np.isfinite(p)) or not all(math.isfinite(v) for v in (q.x, q.y, q.z, q.w)):
        raise MeasurementError("non-finite odometry pose")
    return p


def initial_pose_from_msg(
    msg: PoseWithCovarianceStamped, default_cov: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``(pose (3,), cov (3, 3))`` of an ``initialpose`` message (AMCL convention).

    The (x, y, yaw) block of the 6×6 covariance is used; an all-zero block
    (a bare pose, as some tools send) is replaced by ``default_cov``.
    Rejected: frame other than ``map``, non-finite values, negative variances.
    """
    if msg.header.frame_id not in ("", MAP_FRAME):
        raise MeasurementError(f"frame {msg.header.frame_id!r}, expected {MAP_FRAME!r}")
    pose = np.array(pose_xyyaw(msg.pose.pose), dtype=float)
    c6 = np.asarray(msg.pose.covariance, dtype=float).reshape(6, 6)
    cov = c6[np.ix_(_IDX, _IDX)]
    if not (np.all(np.isfinite(pose)) and np.all(np.isfinite(cov))):
        raise MeasurementError("non-finite initial pose or covariance")
    if np.any(np.diag(cov) < 0):
        raise MeasurementError("negative variance in the initial pose")
    if not np.any(cov):
        cov = np.asarray(default_cov, dtype=float)
    return pose, cov


def fill_pose_msg(msg: PoseWithCovarianceStamped, est: Estimate) -> None:
    """Write an estimate into ``msg`` in place (pose and the (x, y, yaw) covariance)."""
    set_pose(msg.pose.pose, float(est.pose[0]), float(est.pose[1]), float(est.pose[2]))
    c6 = np.zeros((6, 6))
    c6[np.ix_(_IDX, _IDX)] = est.cov
    msg.pose.covariance = c6.ravel().tolist()


def particles_msg(particles: np.ndarray, max_poses: int) -> PoseArray:
    """A PoseArray (frame ``map``, stamp unset) of at most ``max_poses`` particles.

    Decimated by an even stride through the (resampled, equally weighted) set.
    """
    msg = PoseArray()
    msg.header.frame_id = MAP_FRAME
    n = particles.shape[0]
    if n == 0 or max_poses <= 0:
        return msg
    step = max(1, math.ceil(n / max_poses))
    sel = particles[::step]
    poses = []
    for x, y, yaw in sel.tolist():
        p = Pose()
        set_pose(p, x, y, yaw)
        poses.append(p)
    msg.poses = poses
    return msg
