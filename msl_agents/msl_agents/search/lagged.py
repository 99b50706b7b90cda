"""Stamps and per-robot coverage copies for the headless runner (batched over worlds).

These mirror what the ROS graph does with the lags of :mod:`msl_runtime.contract`
(see docs/ARCHITECTURE.md "Time and stepping"): an event stamped ``s`` is
applied by its receiver when it handles the tick stamped ``t >= s + lag``.
The runner's event queues are the simulator's own
:class:`msl_sim.lockstep.StampedEvents`; :class:`Lagged` is the same queue
without the simulator import, for robot-side code (the search-agent node); a
test checks they release the same events.
"""

from __future__ import annotations

import heapq
import math
from typing import Generic, TypeVar

import numpy as np

from msl_agents.search.base import OBSTACLE, UNVISITED, VISITED

T = TypeVar("T")


def stamp_s(tick: int, dt: float) -> float:
    """Sim time of tick ``tick`` as a ROS stamp round-trips it (ns resolution), s."""
    t = tick * dt
    sec = math.floor(t)
    nsec = round((t - sec) * 1e9)
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return float(sec) + float(nsec) * 1e-9


class Lagged(Generic[T]):
    """Events stamped in sim time, released ``lag_s`` after their stamp (stamp order,
    ties in arrival order): :class:`msl_sim.lockstep.StampedEvents` without the
    simulator package."""

    def __init__(self, lag_s: float) -> None:
        self.lag_s = float(lag_s)
        self._heap: list[tuple[float, int, T]] = []
        self._seq = 0

    def offer(self, stamp: float, event: T) -> None:
        """Add an event stamped ``stamp`` s."""
        heapq.heappush(self._heap, (float(stamp), self._seq, event))
        self._seq += 1

    def due(self, t: float) -> list[tuple[float, T]]:
        """(stamp, event) of every event with stamp + lag <= t (removed)."""
        out: list[tuple[float, T]] = []
        limit = t - self.lag_s + 1e-9
        while self._heap and self._heap[0][0] <= limit:
            s, _, ev = heapq.heappop(self._heap)
            out.append((s, ev))
        return out

    def __len__(self) -> int:
        return len(self._heap)


class TeamCoverage:
    """Every search robot's own copy of the shared coverage map, (W, R, rows, cols) int8.

    The batched equivalent of one :class:`msl_agents.coverage.CoverageCopy` per
    robot (a test checks they agree): handling the readings stamped ``t`` a
    robot first merges every copy published with a stamp ``s <= t − lag_s``,
    then marks the cells it visits and the free cells its rays end in; it
    publishes its copy (stamped ``t``) at most every ``period_s`` and only when
    it changed. The merge is the cell-wise maximum in the order -1
    (unvisited) < 0 (visited) < 100 (obstacle).
    """

    def __init__(self, obstacles: np.ndarray, n_worlds: int, n_robots: int,
                 lag_s: float, period_s: float) -> None:
        """``obstacles`` (rows, cols) bool shared by every world, or (W, rows, cols) one
        map per world (padded to one shape); ``lag_s``, ``period_s`` in s."""
        base = np.where(np.asarray(obstacles, dtype=bool), OBSTACLE, UNVISITED).astype(np.int8)
        if base.ndim == 3:  # one (padded) map per world
            if base.shape[0] != n_worlds:
                raise ValueError(f"obstacles of {base.shape[0]} worlds for {n_worlds} worlds")
            base = base[:, None]
        self.copies = np.broadcast_to(base, (n_worlds, n_robots, *base.shape[-2:])).copy()
        self.rows, self.cols = base.shape[-2:]
        self.lag_s = lag_s
        self.period_s = period_s
        self.last_pub = np.full((n_worlds, n_robots), -math.inf)
        self.changed = np.zeros((n_worlds, n_robots), dtype=bool)
        # the simulator's StampedEvents releases the same events (tested); Lagged keeps
        # this module free of simulator imports
        self._inbox: Lagged[tuple[np.ndarray, np.ndarray]] = Lagged(lag_s)

    def merge_due(self, t: float) -> None:
        """Merge every published copy due at ``t`` into all robots of its world."""
        for _, (snap, who) in self._inbox.due(t):
            # (W, R, rows, cols) snapshot; who (W, R) the robots that published it
            for w in np.flatnonzero(who.any(axis=1)):
                best = snap[w][who[w]].max(axis=0)
                merged = np.maximum(self.copies[w], best[None])
                self.changed[w] |= np.any(merged != self.copies[w], axis=(1, 2))
                self.copies[w] = merged

    def mark(self, cells: np.ndarray, valid: np.ndarray) -> None:
        """Mark cells visited: ``cells`` (W, R, P) flat indices (row·cols + col), ``valid``
        (W, R, P) which of them count (free, on the map, robot active)."""
        W, R, _ = cells.shape
        flat = self.copies.reshape(W, R, -1)
        safe = np.where(valid, cells, 0)
        cur = np.take_along_axis(flat, safe, axis=-1)
        new = valid & (cur == UNVISITED)
        if not np.count_nonzero(new):
            return
        w, r, p = np.nonzero(new)
        flat[w, r, safe[w, r, p]] = VISITED
        self.changed[w, r] = True

    def publish_due(self, t: float) -> None:
        """Publish (enqueue) the copies of robots whose period passed and that changed."""
        who = self.changed & (t - self.last_pub >= self.period_s - 1e-9)
        if not np.count_nonzero(who):
            return
        self._inbox.offer(t, (self.copies.copy(), who))
        self.last_pub = np.where(who, t, self.last_pub)
        self.changed &= ~who
