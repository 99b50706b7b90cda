"""Planar geometry shared by every package: the one ``wrap_angle``.

Angles follow REP 103: radians, counter-clockwise from the x axis (east).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

TWO_PI = 2.0 * math.pi


def wrap_angle(a: ArrayLike) -> NDArray[np.float64]:
    """Wrap angles (rad, any shape) to (−π, π].

    Values already in range are returned bit-for-bit unchanged, so wrapping is
    idempotent and the simulator's poses do not drift by rounding.
    """
    a = np.asarray(a, dtype=float)
    inside = (a > -math.pi) & (a <= math.pi)
    return np.where(inside, a, math.pi - np.mod(math.pi - a, TWO_PI))


def wrap_scalar(a: float) -> float:
    """:func:`wrap_angle` for one Python float (rad → rad in (−π, π]), without numpy."""
    if -math.pi < a <= math.pi:
        return a
    out = math.pi - (math.pi - a) % TWO_PI
    return out + TWO_PI if out <= -math.pi else out


def compose(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Planar pose composition a ⊕ b: (x, y, yaw) of b expressed in a's parent frame.

    ``a`` (..., 3) is the pose of frame B in frame A, ``b`` (..., 3) a pose in
    frame B; the result (..., 3) is that pose in frame A, yaw wrapped to (−π, π].
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = a[..., 0] + c * b[..., 0] - s * b[..., 1]
    y = a[..., 1] + s * b[..., 0] + c * b[..., 1]
    return np.stack([x, y, wrap_angle(a[..., 2] + b[..., 2])], axis=-1)


def inverse(a: ArrayLike) -> NDArray[np.float64]:
    """The inverse planar transform ⊖a (..., 3): ``compose(a, inverse(a))`` is the identity."""
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = -(c * a[..., 0] + s * a[..., 1])
    y = s * a[..., 0] - c * a[..., 1]
    return np.stack([x, y, wrap_angle(-a[..., 2])], axis=-1)


def map_to_odom(map_base: ArrayLike, odom_base: ArrayLike) -> NDArray[np.float64]:
    """The ``map → odom`` transform (..., 3) that AMCL broadcasts.

    ``map_base``: the robot's estimated pose in ``map``; ``odom_base``: its
    odometry pose (in ``odom``) at the same time. T_map_odom = T_map_base ⊕
    ⊖T_odom_base, so ``compose(map_to_odom(p, o), o) == p``: chaining it with
    the driver's ``odom → base_link`` places the robot at the estimate.
    """
    return compose(map_base, inverse(odom_base))
