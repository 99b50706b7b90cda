"""Report inbox (lockstep lag), queue orders and outcomes (msl_planner.targets)."""

from __future__ import annotations

import pytest

from msl_planner.agent_core import AgentConfig, MdpAgentCore
from msl_planner.targets import OfferResult, Outcome, ReportInbox, Target, TargetQueue
from msl_runtime.contract import REPORT_LAG_S
from msl_runtime.grid import GridMap


def test_inbox_releases_a_report_at_the_tick_its_lag_has_passed_in_stamp_order() -> None:
    inbox = ReportInbox(0.5)
    inbox.add(Target(1.0, 1.0, "agent_1", 0, received_s=0.3))
    inbox.add(Target(2.0, 2.0, "agent_0", 5, received_s=0.3))  # same stamp: robot name first
    inbox.add(Target(3.0, 3.0, "agent_0", 4, received_s=0.2))
    assert inbox.due(0.6) == []
    assert [t.x for t in inbox.due(0.7)] == [3.0]
    assert [(t.report_robot, t.report_id) for t in inbox.due(0.8)] == [("agent_0", 5),
                                                                        ("agent_1", 0)]
    assert len(inbox) == 0 and inbox.late == 0


def test_arrival_order_does_not_change_what_is_released_when() -> None:
    reports = [Target(float(i), 0.0, f"agent_{i % 3}", i, received_s=0.1 * (i // 2))
               for i in range(8)]
    released = []
    for order in (reports, reports[::-1], reports[3:] + reports[:3]):
        inbox = ReportInbox(REPORT_LAG_S)
        for t in order:
            inbox.add(t)
        released.append([[r.x for r in inbox.due(0.1 * k)] for k in range(15)])
    assert released[0] == released[1] == released[2]


def test_a_late_report_is_counted_and_released_at_the_next_tick() -> None:
    inbox = ReportInbox(0.5)
    assert inbox.due(2.0) == []
    assert not inbox.add(Target(1.0, 1.0, received_s=1.0))  # due at 1.5: late
    assert inbox.late == 1
    assert [t.x for t in inbox.due(2.1)] == [1.0]
    assert inbox.add(Target(2.0, 2.0, received_s=1.9))  # due at 2.4: in time
    with pytest.raises(ValueError):
        ReportInbox(-1.0)


def test_core_takes_a_received_report_into_its_queue_only_after_the_lag() -> None:
    core = MdpAgentCore(AgentConfig(verify=False))
    core.set_map(GridMap([[False] * 10] * 10, 1.0))
    assert core.receive_report(Target(8.5, 8.5, "agent_0", 0, received_s=1.0))
    out = core.step(1.5, 1.5, 0.0, 1.4)
    assert len(core.queue) == 0 and out.mode == "idle"
    out = core.step(1.5, 1.5, 0.0, 1.5)
    assert len(core.queue) == 1 and out.mode == "drive"
    assert [k for _, k, _ in out.events][:2] == ["queued", "plan"]


def test_invalid_report_released_from_the_inbox_becomes_a_rejection() -> None:
    core = MdpAgentCore(AgentConfig())
    grid = [[False] * 6 for _ in range(6)]
    grid[2][3] = True
    core.set_map(GridMap(grid, 1.0))
    core.receive_report(Target(3.5, 2.5, "agent_1", 2, received_s=0.0))  # in the obstacle
    core.receive_report(Target(3.5, 2.6, "agent_1", 3, received_s=0.0))  # same cell
    out = core.step(0.5, 0.5, 0.0, 0.5)
    assert [(d.outcome, d.target.report_id, d.reason) for d in out.decisions] == [
        (Outcome.REJECTED, 2, "inside an obstacle"), (Outcome.REJECTED, 3, "inside an obstacle")]
    assert len(core.queue) == 0


def test_queue_rejects_an_unknown_order() -> None:
    with pytest.raises(ValueError):
        TargetQueue(1.0, "random")
    q = TargetQueue(1.0, "nearest")
    q.offer(Target(0.0, 0.0, "a"))
    q.offer(Target(5.0, 0.0, "b"))
    assert q.next().report_robot == "a"  # no cost function: the oldest
    assert q.offer(Target(0.2, 0.1, "c"))[0] is OfferResult.DUPLICATE
