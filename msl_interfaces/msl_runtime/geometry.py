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
