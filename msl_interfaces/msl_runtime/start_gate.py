"""Hold a controller's first answer until its team topics have matched their peers (pure).

In lockstep a run is reproducible only if every message between the controllers
(reports, decisions, coverage maps) reaches its readers before the tick it takes
effect at. DDS discovery gives no such promise at start-up: on a loaded (or even an
idle) machine a reader may match a writer seconds after the writer's first
publication, and a report then takes effect later than in another run.

The simulator re-sends its first tick until every robot answered (up to its
``start_timeout``), so a controller that does not answer before its endpoints have
matched delays the whole mission's start, not one message. :class:`StartGate`
says when that is: every :class:`Need` (an endpoint's matched count against the
count the mission expects) is met, or ``timeout_s`` wall seconds passed since the
first question (then the node goes on and says what was missing).

A node's own publisher and subscription of one topic match each other, so the
counts include the node itself. With no needs (every expected count 0, the
default outside ``msl-mission``) the gate is open from the start.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import NamedTuple


class Need(NamedTuple):
    """One endpoint the gate waits for: ``count()`` must reach ``want``."""

    what: str  # e.g. "publishers of /sources/reported"
    count: Callable[[], int]
    want: int


class StartGate:
    """See the module docstring. ``clock`` returns wall seconds (monotonic)."""

    def __init__(self, needs: Sequence[Need], timeout_s: float,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if timeout_s < 0:
            raise ValueError(f"timeout_s must be >= 0, got {timeout_s}")
        self.needs = [n for n in needs if n.want > 0]
        self.timeout_s = float(timeout_s)
        self.clock = clock
        self.is_open = not self.needs
        self.timed_out: list[str] = []  # what was still missing when the wait gave up
        self.waited_s = 0.0
        self._t0: float | None = None

    def missing(self) -> list[str]:
        """The needs not met now, as ``"what: have/want"``."""
        out = []
        for n in self.needs:
            have = int(n.count())
            if have < n.want:
                out.append(f"{n.what}: {have}/{n.want}")
        return out

    def ready(self) -> bool:
        """True once every need was met (or the wait timed out); stays True after."""
        if self.is_open:
            return True
        now = self.clock()
        if self._t0 is None:
            self._t0 = now
        missing = self.missing()
        self.waited_s = now - self._t0
        if missing and self.waited_s < self.timeout_s:
            return False
        self.timed_out = missing
        self.is_open = True
        return True
