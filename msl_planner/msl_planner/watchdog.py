"""Progress watchdog of the MDP agent (pure Python).

Progress towards a goal is measured by the plan's cost to go at the robot's
cell (the negated value of value iteration, m with the default metric costs):
it must drop by at least ``min_progress`` m within every ``stall_s`` s of sim
time. When it does not, :meth:`ProgressWatchdog.update` reports a stall once and
starts a new window. Sim time (the pose stamps) makes it deterministic in
lockstep and independent of the machine's speed.
"""

from __future__ import annotations

import math


class ProgressWatchdog:
    """Detects "no progress towards the goal for ``stall_s`` s".

    Args:
        stall_s: s of sim time without progress before a stall is reported.
        min_progress: m the cost to go must drop by to count as progress.
    """

    def __init__(self, stall_s: float, min_progress: float) -> None:
        self.stall_s = float(stall_s)
        self.min_progress = float(min_progress)
        self.best = math.inf
        self.since: float | None = None

    def reset(self) -> None:
        """Forget the progress so far (a new goal or plan)."""
        self.best = math.inf
        self.since = None

    def update(self, t: float, cost: float) -> bool:
        """Account the cost to go ``cost`` (m; inf if unknown) at sim time ``t`` (s);
        True once per window without progress."""
        if self.since is None:
            self.best, self.since = cost, t
            return False
        if cost < self.best - self.min_progress:
            self.best, self.since = cost, t
            return False
        if t - self.since >= self.stall_s:
            self.best, self.since = min(self.best, cost), t
            return True
        return False
