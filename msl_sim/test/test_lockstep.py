"""The lockstep gate and the lagged event queue, without DDS."""

import math

import numpy as np
import pytest

from msl_sim.lockstep import LockstepGate, Offer, StampedEvents


def test_tick_closes_with_the_answers_stamped_for_it_and_zero_for_missing():
    g = LockstepGate(3, lost_after=5)
    g.open(100)
    assert g.waiting().tolist() == [True, True, True]
    assert g.offer(0, 100, 0.5, 0.1) == Offer.ACCEPTED
    assert g.offer(2, 100, -0.2, 0.0) == Offer.ACCEPTED
    assert g.waiting().tolist() == [False, True, False]
    out = g.close()
    np.testing.assert_array_equal(out.cmds, [[0.5, 0.1], [0.0, 0.0], [-0.2, 0.0]])
    assert out.missing.tolist() == [False, True, False] and out.newly_lost == []


def test_stale_and_non_finite_commands_do_not_answer_the_tick():
    g = LockstepGate(2, lost_after=5)
    g.open(200)
    assert g.offer(0, 100, 1.0, 0.0) == Offer.STALE
    assert g.offer(1, 200, math.nan, 0.0) == Offer.NON_FINITE
    assert g.offer(5, 200, 0.0, 0.0) == Offer.UNKNOWN_ROBOT
    assert g.waiting().all()
    np.testing.assert_array_equal(g.close().cmds, np.zeros((2, 2)))


def test_silent_robot_is_lost_after_n_ticks_then_not_waited_for_until_it_speaks():
    g = LockstepGate(2, lost_after=3)
    lost_at = []
    for k in range(5):
        g.open(k)
        g.offer(0, k, 0.1, 0.0)
        out = g.close()
        lost_at += [(k, r) for r in out.newly_lost]
    assert lost_at == [(2, 1)]  # missed ticks 0, 1, 2
    g.open(5)
    g.offer(0, 5, 0.1, 0.0)
    assert not g.waiting().any()  # robot 1 is lost: the tick may close at once
    assert g.offer(1, 4, 0.0, 0.0) == Offer.REVIVED  # a stale answer still revives it
    assert g.waiting().tolist() == [False, True]
    assert g.offer(1, 5, 0.3, 0.0) == Offer.ACCEPTED
    assert g.close().cmds[1, 0] == 0.3


def test_when_every_robot_is_lost_all_are_awaited_again():
    g = LockstepGate(2, lost_after=2)
    for k in range(2):
        g.open(k)
        g.close()
    assert g.lost.all()
    g.open(2)
    assert g.waiting().tolist() == [True, True]  # the tick waits its timeout
    assert g.offer(0, 2, 0.1, 0.0) == Offer.REVIVED
    assert g.waiting().tolist() == [False, False]  # robot 1 is lost, robot 0 answered


def test_an_answer_resets_the_silence_count():
    g = LockstepGate(1, lost_after=2)
    for k, answer in enumerate([False, True, False, True, False]):
        g.open(k)
        if answer:
            g.offer(0, k, 0.0, 0.0)
        assert g.close().newly_lost == []


def test_realtime_latest_command_wins_and_nothing_is_awaited():
    g = LockstepGate(2, lost_after=2, lockstep=False)
    g.open(0)
    assert not g.waiting().any()
    g.offer(0, 999, 0.2, 0.0)  # any stamp
    g.offer(0, 3, 0.4, 0.1)
    np.testing.assert_array_equal(g.close().cmds, [[0.4, 0.1], [0.0, 0.0]])
    g.open(1)
    np.testing.assert_array_equal(g.close().cmds[0], [0.4, 0.1])  # kept between ticks
    assert g.lost.sum() == 0


def test_bad_sizes_are_rejected():
    with pytest.raises(ValueError):
        LockstepGate(0, 3)
    with pytest.raises(ValueError):
        LockstepGate(2, 0)
    with pytest.raises(ValueError):
        StampedEvents(-1.0)


def test_events_are_released_a_lag_after_their_stamp_in_stamp_order():
    q: StampedEvents[str] = StampedEvents(0.5)
    q.offer(1.0, "b")
    q.offer(0.2, "a")
    q.offer(1.0, "c")
    assert q.due(0.6) == []
    assert q.due(0.7) == [(0.2, "a")]  # 0.2 + 0.5 <= 0.7 (with rounding of tick times)
    assert q.due(1.5) == [(1.0, "b"), (1.0, "c")]  # ties keep arrival order
    assert len(q) == 0 and q.late == 0


def test_an_event_arriving_after_its_lag_is_released_next_and_counted_late():
    q: StampedEvents[int] = StampedEvents(0.5)
    assert q.due(2.0) == []
    q.offer(1.0, 7)
    assert q.late == 1
    assert q.due(2.1) == [(1.0, 7)]
    q.offer(2.0, 8)  # due at 2.5, not late
    assert q.late == 1


def test_awaiting_the_first_tick_resends_its_readings_until_every_robot_answered():
    from msl_sim.lockstep import await_answers

    g = LockstepGate(2, lost_after=5)
    g.open(0)
    clock = [0.0]
    sent = []

    def spin(timeout: float) -> None:
        clock[0] += timeout
        if len(sent) == 3:  # both answer after the third re-send
            g.offer(0, 0, 0.1, 0.0)
            g.offer(1, 0, 0.2, 0.0)

    assert await_answers(g, spin, lambda: sent.append(clock[0]), 20.0, 0.5,
                         clock=lambda: clock[0])
    assert sent == [0.5, 1.0, 1.5]
    g.open(1)
    assert not await_answers(g, spin, lambda: None, 0.5, clock=lambda: clock[0])
    assert clock[0] == 2.5  # gave up 0.5 s after it opened (at 2.0)


def test_answers_queued_at_the_deadline_are_taken_before_the_tick_times_out():
    from msl_sim.lockstep import await_answers

    g = LockstepGate(3, lost_after=5)
    g.open(0)
    clock = [0.0]
    queue: list[int] = []

    def spin(timeout: float) -> None:
        if clock[0] < 5.0:  # the process is not scheduled for the whole timeout...
            clock[0] = 6.0
            queue.extend([0, 1, 2])  # ...and finds every answer queued at once
            return
        if queue:  # one callback per spin, as Executor.spin_once
            g.offer(queue.pop(0), 0, 0.1, 0.0)
        else:
            clock[0] += timeout

    assert await_answers(g, spin, lambda: None, 5.0, clock=lambda: clock[0])
    assert not g.waiting().any()


def test_a_robot_that_never_answers_still_times_out_after_the_drain():
    from msl_sim.lockstep import await_answers

    g = LockstepGate(2, lost_after=5)
    g.open(0)
    clock = [0.0]
    spins: list[float] = []

    def spin(timeout: float) -> None:
        spins.append(timeout)
        clock[0] += timeout
        if len(spins) == 1:
            g.offer(0, 0, 0.1, 0.0)

    assert not await_answers(g, spin, lambda: None, 1.0, clock=lambda: clock[0])
    assert g.waiting().tolist() == [False, True]
    assert clock[0] == 1.0 and spins.count(0.0) >= 1  # bounded drain, no waiting


def test_realtime_loop_steps_once_per_period_and_publishes_after_each_step():
    from msl_sim.lockstep import run_realtime

    clock = {"t": 0.0}
    events: list[tuple[str, float]] = []

    def spin(timeout: float) -> None:
        assert 0 < timeout <= 0.1
        clock["t"] += timeout

    def advance() -> None:
        events.append(("advance", round(clock["t"], 6)))

    def publish() -> None:
        events.append(("publish", round(clock["t"], 6)))

    run_realtime(0.25, spin, publish, advance,
                 ok=lambda: sum(e[0] == "advance" for e in events) < 3,
                 clock=lambda: clock["t"])
    assert [e[0] for e in events] == ["publish", "advance", "publish", "advance", "publish",
                                      "advance"]  # no publish once the mission is over
    steps = [t for kind, t in events if kind == "advance"]
    assert steps == pytest.approx([0.25, 0.5, 0.75])


def test_once_per_scores_a_key_once_and_forgets_the_oldest():
    from msl_sim.lockstep import OncePer

    seen = OncePer(2)
    assert seen.first((0, 10)) and not seen.first((0, 10))
    assert seen.first((1, 10)) and seen.first((0, 20))  # (0, 10) is forgotten now
    assert seen.first((0, 10))
