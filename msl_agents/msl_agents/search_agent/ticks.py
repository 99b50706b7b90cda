"""Pairing each robot's gradient reading with its pose estimate of the same tick (pure Python).

In lockstep the simulator publishes the readings of tick k (gradient, odometry,
beacons) stamped t_k; the localization node answers them with the pose estimate
stamped t_k (with perfect localization the simulator publishes that pose itself).
So, per robot, the gradient usually arrives first and the pose a little later, but
on two topics nothing guarantees the order. A search agent must answer tick k
exactly once, with the reading *and* the pose estimate of tick k.

:class:`TickPairer` holds what arrived per stamp (integer nanoseconds) and
releases a tick when every awaited robot has both parts:

* ticks are released in stamp order, each at most once; anything stamped at or
  before the last released tick is dropped (counted in ``stale``);
* a robot whose pair was still incomplete when a *newer* stamp arrived for some
  robot (the simulator has moved on: that part will not come) is released
  without it (``Tick.complete[r]`` False) and is then no longer awaited
  (``absent``) until it has a complete pair at a tick's release; so one robot
  with a broken pose source cannot stall the others of a team process. With one
  robot per process this only drops the ticks it could not answer anyway;
* at most ``max_pending`` ticks are held; beyond that the oldest is released
  incomplete (``overflow`` counts it), so a missing topic cannot eat memory.

No wall clock is used: the same messages give the same ticks in any arrival
order as long as each tick's parts arrive before the next tick's (lockstep).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Generic, NamedTuple, TypeVar

G = TypeVar("G")
P = TypeVar("P")


class Tick(NamedTuple, Generic[G, P]):
    """One released tick: per served robot its reading and pose (None where missing)."""

    stamp_ns: int
    gradients: tuple[G | None, ...]  # (R,)
    poses: tuple[P | None, ...]  # (R,)
    complete: tuple[bool, ...]  # (R,) both parts there: the robot acts this tick

    @property
    def any_complete(self) -> bool:
        """True when at least one robot can act."""
        return any(self.complete)


@dataclass
class _Slot(Generic[G, P]):
    gradients: list[G | None]
    poses: list[P | None]

    def complete(self, r: int) -> bool:
        return self.gradients[r] is not None and self.poses[r] is not None


@dataclass
class TickPairer(Generic[G, P]):
    """See the module docstring. ``n_robots`` robots, indices 0 … R−1."""

    n_robots: int
    max_pending: int = 64
    last_released_ns: int = -1
    stale: int = 0  # messages dropped because their tick was already released
    overflow: int = 0  # ticks released incomplete because too many were pending
    absent: list[bool] = field(init=False)
    _slots: dict[int, _Slot[G, P]] = field(init=False, default_factory=dict)

    def __post_init__(self) -> None:
        if self.n_robots < 1 or self.max_pending < 1:
            raise ValueError("n_robots >= 1 and max_pending >= 1 required")
        self.absent = [False] * self.n_robots

    @property
    def pending(self) -> int:
        """Ticks held, waiting for a part."""
        return len(self._slots)

    def add_gradient(self, r: int, stamp_ns: int, reading: G) -> list[Tick[G, P]]:
        """Robot ``r``'s gradient reading stamped ``stamp_ns``; returns the ticks released."""
        return self._add(r, int(stamp_ns), reading, is_pose=False)

    def add_pose(self, r: int, stamp_ns: int, pose: P) -> list[Tick[G, P]]:
        """Robot ``r``'s pose estimate stamped ``stamp_ns``; returns the ticks released."""
        return self._add(r, int(stamp_ns), pose, is_pose=True)

    def _add(self, r: int, stamp_ns: int, item: object, is_pose: bool) -> list[Tick[G, P]]:
        if not 0 <= r < self.n_robots:
            raise IndexError(f"robot index {r} outside 0..{self.n_robots - 1}")
        if stamp_ns <= self.last_released_ns:
            self.stale += 1
            return []
        slot = self._slots.get(stamp_ns)
        if slot is None:
            slot = self._slots[stamp_ns] = _Slot([None] * self.n_robots, [None] * self.n_robots)
        (slot.poses if is_pose else slot.gradients)[r] = item  # a repeat replaces (same tick)
        out: list[Tick[G, P]] = []
        # older ticks: a newer stamp arrived, so their missing parts will not come
        for s in sorted(k for k in self._slots if k < stamp_ns):
            out.append(self._release(s))
        if self._ready(slot):
            out.append(self._release(stamp_ns))
        while len(self._slots) > self.max_pending:
            self.overflow += 1
            out.append(self._release(min(self._slots)))
        return out

    def _ready(self, slot: _Slot[G, P]) -> bool:
        return all(slot.complete(r) or self.absent[r] for r in range(self.n_robots)) and any(
            slot.complete(r) for r in range(self.n_robots))

    def _release(self, stamp_ns: int) -> Tick[G, P]:
        slot = self._slots.pop(stamp_ns)
        complete = tuple(slot.complete(r) for r in range(self.n_robots))
        self.absent = [not c for c in complete]
        self.last_released_ns = max(self.last_released_ns, stamp_ns)
        for s in [k for k in self._slots if k <= stamp_ns]:
            del self._slots[s]
        return Tick(stamp_ns, tuple(slot.gradients), tuple(slot.poses), complete)
