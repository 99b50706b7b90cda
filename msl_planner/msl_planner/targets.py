"""Reported sources as targets of the MDP agent: the queue, the report inbox, outcomes.

Pure Python (no rclpy, no numpy needed by callers).

* :class:`Target`: one reported source (position, who reported it, its stamp).
* :class:`ReportInbox`: reports wait here until the agent handles the pose stamped
  ``>= stamp + lag`` (``msl_runtime.contract.REPORT_LAG_S``), so that in lockstep
  the tick a report enters the queue depends only on its stamp, never on when it
  arrived. Reports due at the same tick are released in (stamp, robot, id) order.
* :class:`TargetQueue`: the targets to serve. ``fifo`` (the default, thesis §7.2
  "first find, first serve") takes the oldest pending report; ``nearest`` the one
  with the shortest path from the robot. A report closer than the confirm radius
  to a target already queued, being served or closed is a duplicate and is merged.
* :class:`OfferResult`, :class:`Outcome`: what happened to a report, as Enums
  (the values of ``SourceReport.status`` for outcomes).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import Enum

#: Orders in which pending targets are served.
ORDERS = ("fifo", "nearest")


class OfferResult(str, Enum):
    """What :meth:`TargetQueue.offer` did with a report."""

    QUEUED = "queued"
    DUPLICATE = "duplicate"  # merged into a target queued, served or closed
    INVALID = "invalid"  # non-finite, off the map or inside an obstacle


class Outcome(str, Enum):
    """How the agent closed a target (``SourceReport.status`` of its decision)."""

    CONFIRMED = "confirmed"  # its own sensor found the source's peak
    REJECTED = "rejected"  # its own sensor saw no (new) source there, or the report is invalid
    UNREACHABLE = "unreachable"  # no path, or no progress after repeated re-plans


@dataclass
class Target:
    """A reported source the agent should visit.

    Attributes:
        x, y: m, map frame, the reported position.
        report_robot, report_id: who reported it, and their sequence number.
        position_std: m, the report's uncertainty (0 if unknown).
        concentration: the concentration the reporter measured (0 if unknown).
        received_s: s, the report's stamp (sim time of the reading it answers).
    """

    x: float
    y: float
    report_robot: str = ""
    report_id: int = 0
    position_std: float = 0.0
    concentration: float = 0.0
    received_s: float = 0.0

    def distance(self, x: float, y: float) -> float:
        """m from (x, y)."""
        return math.hypot(self.x - x, self.y - y)

    @property
    def label(self) -> str:
        """``robot#id`` of the report (for logs and reasons)."""
        return f"{self.report_robot or '?'}#{self.report_id}"


class ReportInbox:
    """Reports held until ``stamp + lag`` (see the module docstring).

    Args:
        lag_s: s between a report's stamp and the tick it takes effect.
    """

    def __init__(self, lag_s: float) -> None:
        if not (math.isfinite(lag_s) and lag_s >= 0):
            raise ValueError(f"lag must be finite and >= 0, got {lag_s}")
        self.lag_s = float(lag_s)
        self._heap: list[tuple[float, str, int, int, Target]] = []
        self._seq = 0
        self._released_until = -math.inf
        self.late = 0  # reports that arrived after the tick they were due at

    def add(self, target: Target) -> bool:
        """Hold a report; returns False when it arrived late (it is released at the next
        :meth:`due` and the run is no longer reproducible)."""
        stamp = float(target.received_s)
        late = stamp + self.lag_s <= self._released_until + 1e-9
        self.late += late
        heapq.heappush(self._heap, (stamp, target.report_robot, int(target.report_id),
                                    self._seq, target))
        self._seq += 1
        return not late

    def due(self, t_s: float) -> list[Target]:
        """Every report with ``stamp + lag <= t_s`` (removed), in (stamp, robot, id) order."""
        out: list[Target] = []
        limit = t_s - self.lag_s + 1e-9  # stamps are tick multiples: tolerate rounding
        while self._heap and self._heap[0][0] <= limit:
            out.append(heapq.heappop(self._heap)[-1])
        self._released_until = max(self._released_until, t_s)
        return out

    def __len__(self) -> int:
        return len(self._heap)


class TargetQueue:
    """Pending targets, the one being served and the closed ones (see the module doc).

    Args:
        radius: m; a report closer than this to a known target is a duplicate.
        order: ``fifo`` or ``nearest``.
    """

    def __init__(self, radius: float, order: str = "fifo") -> None:
        if order not in ORDERS:
            raise ValueError(f"order must be one of {ORDERS}, got {order!r}")
        self.radius = float(radius)
        self.order = order
        self.pending: list[Target] = []
        self.current: Target | None = None
        self.closed: dict[Outcome, list[Target]] = {o: [] for o in Outcome}

    @property
    def confirmed(self) -> list[Target]:
        """Targets confirmed so far (at their confirmed positions)."""
        return self.closed[Outcome.CONFIRMED]

    @property
    def abandoned(self) -> list[Target]:
        """Targets rejected or given up."""
        return self.closed[Outcome.REJECTED] + self.closed[Outcome.UNREACHABLE]

    def _near(self, targets: Sequence[Target], t: Target) -> bool:
        return any(o.distance(t.x, t.y) < self.radius for o in targets)

    def offer(self, t: Target) -> tuple[OfferResult, str]:
        """Add a report: ``(QUEUED, "")`` or ``(DUPLICATE, "duplicate of ...")``."""
        if self.current is not None and self.current.distance(t.x, t.y) < self.radius:
            return OfferResult.DUPLICATE, "duplicate of the target being served"
        groups = (("a queued target", self.pending),
                  ("a confirmed source", self.closed[Outcome.CONFIRMED]),
                  ("a rejected report", self.closed[Outcome.REJECTED]),
                  ("an unreachable target", self.closed[Outcome.UNREACHABLE]))
        for name, group in groups:
            if self._near(group, t):
                return OfferResult.DUPLICATE, f"duplicate of {name}"
        self.pending.append(t)
        return OfferResult.QUEUED, ""

    def next(self, cost: Callable[[list[Target]], list[float]] | None = None) -> Target | None:
        """The target being served, taking a pending one when there is none.

        ``fifo`` takes the oldest. ``nearest`` takes the one with the smallest
        ``cost(pending)[i]`` (path length from the robot, m; ties: the older one);
        without ``cost`` it falls back to the oldest.
        """
        if self.current is None and self.pending:
            i = 0
            if self.order == "nearest" and cost is not None and len(self.pending) > 1:
                costs = cost(self.pending)
                i = min(range(len(costs)), key=lambda k: (costs[k], k))
            self.current = self.pending.pop(i)
        return self.current

    def close_current(self, outcome: Outcome, at: Target | None = None) -> Target:
        """Close the current target with ``outcome``; ``at`` replaces it in the closed
        list (e.g. the target moved to its confirmed position). Returns the original."""
        assert self.current is not None
        t, self.current = self.current, None
        self.closed[outcome].append(at if at is not None else t)
        return t

    def confirm_current(self) -> Target:
        """Mark the current target confirmed and return it."""
        return self.close_current(Outcome.CONFIRMED)

    def abandon_current(self) -> Target:
        """Give up the current target (unreachable) and return it."""
        return self.close_current(Outcome.UNREACHABLE)

    def __len__(self) -> int:
        return len(self.pending) + (self.current is not None)


#: ``SourceReport.status`` values of the outcomes (the message's constants).
STATUS_OF = {Outcome.CONFIRMED: 1, Outcome.REJECTED: 2, Outcome.UNREACHABLE: 3}


def load_resume(path: str) -> tuple[int, list[tuple[Outcome, Target]], list[Target]]:
    """Read a resume file (``msl-mission`` writes it when it restarts the agent).

    JSON ``{"next_id": int, "decisions": [row, ...], "reports": [row, ...]}``; a row
    has ``status`` (SourceReport status), ``robot``, ``id``, ``x``, ``y``,
    ``position_std``, ``concentration``, ``report_robot``, ``report_id``, ``stamp_s``.

    Returns:
        (the next decision id, the decisions as (outcome, target at the decided
        position), the reports as targets).

    Raises:
        ParameterError: ``resume_file`` unreadable or malformed.
    """
    import json

    from msl_planner.errors import ParameterError

    outcome_of = {v: k for k, v in STATUS_OF.items()}
    try:
        with open(path) as fh:
            data = json.load(fh)
        next_id = int(data.get("next_id", 0))
        closed = [(outcome_of[int(d["status"])],
                   Target(float(d["x"]), float(d["y"]), str(d["report_robot"]),
                          int(d["report_id"]), float(d["position_std"]),
                          float(d["concentration"]), float(d["stamp_s"])))
                  for d in data.get("decisions", [])]
        reports = [Target(float(r["x"]), float(r["y"]), str(r["robot"]), int(r["id"]),
                          float(r["position_std"]), float(r["concentration"]),
                          float(r["stamp_s"])) for r in data.get("reports", [])]
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ParameterError("resume_file", f"cannot read {path!r}: {exc!r}") from None
    return next_id, closed, reports
