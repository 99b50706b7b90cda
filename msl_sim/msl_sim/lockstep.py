"""Lockstep bookkeeping of the simulator, without DDS (pure Python + numpy).

:class:`LockstepGate` is the state machine DESIGN.md "Time and stepping"
describes. At tick k the simulator opens the tick (``open(t_ns)``) and
publishes readings stamped t_k; every controller answers with a ``cmd_vel``
stamped t_k (:meth:`LockstepGate.offer`); the simulator closes the tick
(:meth:`LockstepGate.close`) when no live robot is still awaited
(:meth:`LockstepGate.waiting`; all of them when all are lost) or when its
wall-clock timeout passed. Closing
returns the commands to execute (missing answers are zero) and the robots that
became lost: a robot that missed ``lost_after`` ticks in a row is no longer
waited for, until it answers again.

In realtime mode there is no waiting: the latest command of each robot wins
whatever its stamp, and it is kept from tick to tick.

:class:`StampedEvents` holds events stamped with the tick they were decided on
(confirmations, reports) and releases them a fixed lag later
(``msl_runtime.contract.CONFIRM_LAG_S`` ...), so that a lockstep run does not
depend on the order in which messages of different topics arrive.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable, Hashable
from enum import Enum
from typing import Generic, NamedTuple, TypeVar

import numpy as np

T = TypeVar("T")

#: At a tick's deadline, up to this many zero-timeout spins per awaited robot
#: take answers that were already delivered (other topics' callbacks interleave).
DRAIN_SPINS_PER_ROBOT = 8


class Offer(str, Enum):
    """What :meth:`LockstepGate.offer` did with a command."""

    ACCEPTED = "accepted"  # counts as this tick's answer (lockstep) / latest command (realtime)
    REVIVED = "revived"  # accepted, and the robot was lost until now
    STALE = "stale"  # lockstep: stamped for another tick, ignored (the robot is alive)
    NON_FINITE = "non_finite"  # NaN / inf command, dropped
    UNKNOWN_ROBOT = "unknown_robot"  # index out of range, dropped


class TickClose(NamedTuple):
    """The result of closing one tick."""

    cmds: np.ndarray  # (R, 2) v (m/s), omega (rad/s) to execute; 0 where no answer
    missing: np.ndarray  # (R,) bool, robots that did not answer (lockstep)
    newly_lost: list[int]  # robots marked lost at this tick


class LockstepGate:
    """Collects stamped commands per tick and decides when a tick closes.

    Args:
        n_robots: R, robots in the simulator's order.
        lost_after: ticks; a robot silent this many ticks in a row is lost.
        lockstep: False for realtime mode (latest command wins, nothing is awaited).
    """

    def __init__(self, n_robots: int, lost_after: int, lockstep: bool = True) -> None:
        if n_robots < 1 or lost_after < 1:
            raise ValueError(f"need n_robots >= 1 and lost_after >= 1, got {n_robots}, "
                             f"{lost_after}")
        self.n = int(n_robots)
        self.lost_after = int(lost_after)
        self.lockstep = bool(lockstep)
        self.t_ns: int | None = None  # stamp of the open tick
        self.cmds = np.zeros((self.n, 2))
        self.answered = np.zeros(self.n, dtype=bool)
        self.silent = np.zeros(self.n, dtype=np.int64)  # consecutive ticks without an answer
        self.lost = np.zeros(self.n, dtype=bool)

    def open(self, t_ns: int) -> None:
        """Start collecting answers for the tick stamped ``t_ns`` (integer nanoseconds)."""
        self.t_ns = int(t_ns)
        self.answered[:] = False
        if self.lockstep:
            self.cmds[:] = 0.0

    def offer(self, r: int, stamp_ns: int, v: float, w: float) -> Offer:
        """A ``cmd_vel`` of robot ``r`` stamped ``stamp_ns`` with (v m/s, w rad/s)."""
        if not 0 <= r < self.n:
            return Offer.UNKNOWN_ROBOT
        if not (math.isfinite(v) and math.isfinite(w)):
            return Offer.NON_FINITE
        revived = bool(self.lost[r])
        self.lost[r] = False
        self.silent[r] = 0
        if self.lockstep:
            if self.t_ns is None or int(stamp_ns) != self.t_ns:
                return Offer.REVIVED if revived else Offer.STALE
            self.answered[r] = True
        self.cmds[r] = (v, w)
        return Offer.REVIVED if revived else Offer.ACCEPTED

    def waiting(self) -> np.ndarray:
        """(R,) bool: live robots whose answer to the open tick is still missing.

        When every robot is lost (e.g. the localization node that serves them all
        died), all of them are awaited again: each tick then waits its timeout, so
        sim time does not run away while nobody can act. Always all False in
        realtime mode.
        """
        if not self.lockstep:
            return np.zeros(self.n, dtype=bool)
        if self.lost.all():
            return ~self.answered
        return ~self.answered & ~self.lost

    def close(self) -> TickClose:
        """Close the open tick: the commands to execute and the newly lost robots."""
        cmds = self.cmds.copy()
        if not self.lockstep:
            return TickClose(cmds, np.zeros(self.n, dtype=bool), [])
        missing = ~self.answered
        cmds[missing] = 0.0
        self.silent[missing & ~self.lost] += 1
        newly = np.flatnonzero((self.silent >= self.lost_after) & ~self.lost)
        self.lost[newly] = True
        self.answered[:] = False
        self.cmds[:] = 0.0
        return TickClose(cmds, missing, [int(r) for r in newly])


def await_answers(gate: LockstepGate, spin: Callable[[float], None], send: Callable[[], None],
                  wait_s: float, resend_s: float = math.inf,
                  clock: Callable[[], float] = time.monotonic) -> bool:
    """Wait for the answers to the open tick.

    Calls ``spin(timeout_s)`` (the executor, which delivers the commands to the gate)
    until no robot is awaited (returns True) or ``wait_s`` wall s passed (False), and
    ``send()`` (re-publish the tick's readings) every ``resend_s`` s. The simulator
    re-sends its first tick until every robot answered it: a node that started late
    (or had no map yet) then sees the same first reading as in any other run.

    At the deadline, answers already delivered to the process but not yet taken
    (``spin`` takes one callback per call) are drained with ``spin(0.0)`` before
    the tick is declared timed out: a process that was not scheduled for a while
    finds every answer queued at once, and that is not a timeout.
    """
    now = clock()
    deadline, resend = now + wait_s, now + resend_s
    while gate.waiting().any():
        if now >= deadline:
            return _drain(gate, spin)
        if now >= resend:
            send()
            resend = now + resend_s
        spin(max(min(deadline, resend) - now, 0.0))
        now = clock()
    return True


def _drain(gate: LockstepGate, spin: Callable[[float], None]) -> bool:
    """Take queued answers without waiting; True when none is awaited any more."""
    for _ in range(DRAIN_SPINS_PER_ROBOT * max(1, int(gate.waiting().sum())) + 1):
        if not gate.waiting().any():
            return True
        spin(0.0)
    return not gate.waiting().any()


def run_lockstep(gate: LockstepGate, executor: object, publish: Callable[[], None],
                 send: Callable[[], None], advance: Callable[[], None], ok: Callable[[], bool],
                 timeout_s: float, start_timeout_s: float,
                 on_timeout: Callable[[], None]) -> None:
    """The simulator's lockstep loop, while ``ok()``: ``publish()`` opens a tick and sends
    its readings, :func:`await_answers` spins ``executor`` (``spin_once(timeout_sec=)``)
    until the commands are in (the first tick up to ``start_timeout_s`` with re-sends
    every 0.5 s, later ones ``timeout_s``; ``on_timeout()`` when a tick closes without
    them), ``advance()`` steps the world."""

    def spin(t: float) -> None:
        executor.spin_once(timeout_sec=min(t, 0.1))  # SIGTERM answered within 0.1 s

    first = True
    while ok():
        publish()
        if not await_answers(gate, spin, send, start_timeout_s if first else timeout_s,
                             0.5 if first else math.inf):
            on_timeout()
        first = False
        advance()


def run_realtime(period_s: float, spin: Callable[[float], None], publish: Callable[[], None],
                 advance: Callable[[], None], ok: Callable[[], bool],
                 clock: Callable[[], float] = time.monotonic) -> None:
    """The simulator's realtime loop, while ``ok()``: ``publish()`` a tick's readings, then
    ``advance()`` every ``period_s`` wall s with whatever commands came (``spin(timeout_s)``
    runs the executor meanwhile, at most 0.1 s at a time), publishing the next tick
    after each step while ``ok()``."""
    publish()
    next_t = clock() + period_s
    while ok():
        remaining = next_t - clock()
        if remaining > 0:
            spin(min(remaining, 0.1))
            continue
        next_t += period_s
        advance()
        if ok():
            publish()


class OncePer:
    """Remembers the last ``size`` keys seen; :meth:`first` is True the first time a key
    comes (e.g. a (robot, stamp) pose estimate: a re-sent tick's answer is scored once)."""

    def __init__(self, size: int) -> None:
        self.size = max(int(size), 1)
        self._seen: dict[Hashable, None] = {}  # insertion ordered: the oldest first

    def first(self, key: Hashable) -> bool:
        """True if ``key`` was not among the last ``size`` keys (it is remembered now)."""
        if key in self._seen:
            return False
        self._seen[key] = None
        if len(self._seen) > self.size:
            del self._seen[next(iter(self._seen))]
        return True


class StampedEvents(Generic[T]):
    """Events stamped in sim time, released ``lag_s`` after their stamp.

    :meth:`due` returns, in stamp order (ties in arrival order), every event
    with ``stamp + lag <= t``. An event offered after it was due (it arrived
    late) is released at the next :meth:`due` and counted in ``late``.
    """

    def __init__(self, lag_s: float) -> None:
        if not (math.isfinite(lag_s) and lag_s >= 0):
            raise ValueError(f"lag must be finite and >= 0, got {lag_s}")
        self.lag_s = float(lag_s)
        self._heap: list[tuple[float, int, T]] = []
        self._seq = 0
        self._released_until = -math.inf
        self.late = 0

    def offer(self, stamp_s: float, event: T) -> None:
        """Add an event stamped ``stamp_s`` (sim seconds)."""
        if stamp_s + self.lag_s <= self._released_until + 1e-9:
            self.late += 1  # it should have been released by an earlier due()
        heapq.heappush(self._heap, (float(stamp_s), self._seq, event))
        self._seq += 1

    def due(self, t_s: float) -> list[tuple[float, T]]:
        """``(stamp, event)`` of every event due at sim time ``t_s`` (removed)."""
        out: list[tuple[float, T]] = []
        limit = t_s - self.lag_s + 1e-9  # stamps are tick multiples: tolerate rounding
        while self._heap and self._heap[0][0] <= limit:
            stamp, _, ev = heapq.heappop(self._heap)
            out.append((stamp, ev))
        self._released_until = max(self._released_until, t_s)
        return out

    def __len__(self) -> int:
        return len(self._heap)
