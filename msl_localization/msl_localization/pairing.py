"""Pairing beacon readings with the odometry of their stamp (pure Python, no rclpy).

A driver (or the simulator) publishes, per tick, odometry and a beacon reading
with the same stamp, on two topics: they arrive in either order, and a bag
replay releases them in bursts. The filter must predict with the odometry *of
the reading's stamp*, so :class:`OdomPairer` holds readings until that
odometry is there:

* a reading is *ready* once odometry with a stamp >= its own has arrived; it is
  paired with the odometry stamped exactly like it, else the newest older one;
* readings are released in stamp order, never one before an older one;
* a reading whose odometry has not come after ``wait_s`` wall seconds is
  released with the newest odometry there is (a robot without odometry runs on
  zero motion, each reading ``wait_s`` late);
* a reading stamped at or before the last released one is dropped (counted in
  ``dropped_stale``).

The node passes wall-clock seconds in; everything else is stamps in integer
nanoseconds, so pairing is exact.
"""

from __future__ import annotations

import bisect
from collections import deque
from typing import Generic, NamedTuple, TypeVar

import numpy as np

R = TypeVar("R")


class Paired(NamedTuple, Generic[R]):
    """A reading released with the odometry pose to predict to (None: no odometry yet)."""

    stamp_ns: int
    reading: R
    odom: np.ndarray | None  # (3,) odometry pose x, y (m), yaw (rad) at the reading
    stamp: object  # the message stamp, passed through for the published pose
    waited_out: bool  # released by the timeout, not by its odometry


class OdomPairer(Generic[R]):
    """See the module docstring.

    Args:
        wait_s: wall seconds a reading waits for the odometry of its stamp.
        history: odometry poses kept (by stamp) for pairing.
        max_pending: readings held at most; the oldest is released beyond it.
    """

    def __init__(self, wait_s: float, history: int = 256, max_pending: int = 256) -> None:
        self.wait_s = float(wait_s)
        self._odom_stamps: deque[int] = deque(maxlen=history)
        self._odom_poses: deque[np.ndarray] = deque(maxlen=history)
        self._pending: deque[tuple[int, R, object, float]] = deque()
        self.max_pending = int(max_pending)
        self.last_released_ns = -1
        self.dropped_stale = 0

    @property
    def pending(self) -> int:
        """Readings waiting for their odometry."""
        return len(self._pending)

    def reset(self) -> None:
        """Forget pending readings (a new map or filter); odometry history is kept."""
        self._pending.clear()
        self.last_released_ns = -1

    def add_odom(self, stamp_ns: int, pose: np.ndarray) -> list[Paired[R]]:
        """Odometry stamped ``stamp_ns``; returns the readings it makes ready."""
        stamp_ns = int(stamp_ns)
        if self._odom_stamps and stamp_ns < self._odom_stamps[-1]:
            # out of order (a replay that restarted): start the history anew
            self._odom_stamps.clear()
            self._odom_poses.clear()
        self._odom_stamps.append(stamp_ns)
        self._odom_poses.append(np.asarray(pose, dtype=float).copy())
        return self._release(now_s=None)

    def add_reading(self, stamp_ns: int, reading: R, stamp: object,
                    now_s: float) -> list[Paired[R]]:
        """A reading stamped ``stamp_ns`` that arrived at wall time ``now_s`` (s)."""
        stamp_ns = int(stamp_ns)
        newest_pending = self._pending[-1][0] if self._pending else self.last_released_ns
        if stamp_ns <= newest_pending:
            self.dropped_stale += 1
            return []
        self._pending.append((stamp_ns, reading, stamp, float(now_s)))
        out = self._release(now_s=None)
        while len(self._pending) > self.max_pending:
            out.append(self._pop(waited_out=True))
        return out

    def flush(self, now_s: float) -> list[Paired[R]]:
        """Release the readings whose wait ran out at wall time ``now_s`` (s)."""
        return self._release(now_s=now_s)

    # ------------------------------------------------------------------ internals
    def _odom_at(self, stamp_ns: int) -> np.ndarray | None:
        """The odometry stamped ``stamp_ns``, else the newest older one (None if none)."""
        i = bisect.bisect_right(self._odom_stamps, stamp_ns)
        if i == 0:
            return self._odom_poses[0] if self._odom_poses else None
        return self._odom_poses[i - 1]

    def _pop(self, waited_out: bool) -> Paired[R]:
        stamp_ns, reading, stamp, _ = self._pending.popleft()
        self.last_released_ns = stamp_ns
        return Paired(stamp_ns, reading, self._odom_at(stamp_ns), stamp, waited_out)

    def _release(self, now_s: float | None) -> list[Paired[R]]:
        out: list[Paired[R]] = []
        while self._pending:
            stamp_ns, _, _, arrived = self._pending[0]
            if self._odom_stamps and self._odom_stamps[-1] >= stamp_ns:
                out.append(self._pop(waited_out=False))
            elif now_s is not None and now_s - arrived >= self.wait_s:
                out.append(self._pop(waited_out=True))
            else:
                break
        return out
