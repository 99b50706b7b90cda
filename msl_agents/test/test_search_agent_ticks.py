"""Gradient/pose pairing by stamp: every tick released exactly once, in stamp order."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from msl_agents.search_agent.ticks import TickPairer

MS = 1_000_000  # ns


def _feed(pairer, events):
    out = []
    for kind, r, stamp in events:
        add = pairer.add_gradient if kind == "g" else pairer.add_pose
        out += add(r, stamp, (kind, r, stamp))
    return out


def test_gradient_first_or_pose_first_gives_the_same_single_tick():
    for order in (["g", "p"], ["p", "g"]):
        p = TickPairer(1)
        ticks = _feed(p, [(k, 0, 100 * MS) for k in order])
        assert len(ticks) == 1
        t = ticks[0]
        assert t.stamp_ns == 100 * MS and t.complete == (True,)
        assert t.gradients[0] == ("g", 0, 100 * MS) and t.poses[0] == ("p", 0, 100 * MS)


def test_a_tick_is_never_answered_twice_and_stale_messages_are_dropped():
    p = TickPairer(1)
    assert len(_feed(p, [("g", 0, 1), ("p", 0, 1)])) == 1
    assert _feed(p, [("g", 0, 1), ("p", 0, 1)]) == []  # repeats of a released tick
    assert p.stale == 2
    assert _feed(p, [("p", 0, 0)]) == []  # older than the released tick
    assert p.stale == 3


def test_the_pose_of_another_stamp_does_not_answer_a_reading():
    p = TickPairer(1)
    assert _feed(p, [("g", 0, 2 * MS), ("p", 0, 1 * MS)]) == []  # pose of an older tick
    ticks = _feed(p, [("p", 0, 2 * MS)])
    # the 1 ms slot had no gradient: given up (incomplete) when 2 ms arrived, then 2 ms pairs
    assert [(t.stamp_ns, t.complete) for t in ticks] == [(1 * MS, (False,)), (2 * MS, (True,))]
    assert ticks[1].poses[0] == ("p", 0, 2 * MS)


def test_a_tick_whose_pose_never_came_is_given_up_when_the_next_tick_arrives():
    p = TickPairer(1)
    assert _feed(p, [("g", 0, 1)]) == []
    ticks = _feed(p, [("g", 0, 2)])
    assert [(t.stamp_ns, t.complete) for t in ticks] == [(1, (False,))]
    ticks = _feed(p, [("p", 0, 2)])
    assert [(t.stamp_ns, t.complete) for t in ticks] == [(2, (True,))]


def test_team_tick_waits_for_every_robot():
    p = TickPairer(3)
    assert _feed(p, [("g", 0, 5), ("g", 1, 5), ("g", 2, 5), ("p", 2, 5), ("p", 0, 5)]) == []
    ticks = _feed(p, [("p", 1, 5)])
    assert len(ticks) == 1 and ticks[0].complete == (True, True, True)


def test_a_robot_without_poses_does_not_stall_its_team():
    p = TickPairer(2)
    # tick 1: robot 1's pose never comes; the simulator moves on to tick 2
    assert _feed(p, [("g", 0, 1), ("g", 1, 1), ("p", 0, 1)]) == []
    ticks = _feed(p, [("g", 0, 2)])
    assert [(t.stamp_ns, t.complete) for t in ticks] == [(1, (True, False))]
    assert p.absent == [False, True]
    # tick 2: robot 1 is not awaited any more, robot 0 acts as soon as its pair is there
    ticks = _feed(p, [("g", 1, 2), ("p", 0, 2)])
    assert [(t.stamp_ns, t.complete) for t in ticks] == [(2, (True, False))]
    # tick 3: robot 1 has a full pair before robot 0: it is back
    assert _feed(p, [("g", 1, 3), ("p", 1, 3), ("g", 0, 3)]) == []
    ticks = _feed(p, [("p", 0, 3)])
    assert [(t.stamp_ns, t.complete) for t in ticks] == [(3, (True, True))]
    assert p.absent == [False, False]


def test_pending_ticks_are_bounded():
    p = TickPairer(1, max_pending=4)
    ticks = _feed(p, [("p", 0, s) for s in range(10, 0, -1)])  # newest first: all pending
    assert p.pending <= 4 and p.overflow >= 1
    assert all(not t.any_complete for t in ticks)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 3), st.integers(1, 6), st.randoms(use_true_random=False))
def test_lockstep_any_arrival_order_within_a_tick_answers_each_tick_once(n_robots, n_ticks,
                                                                          rnd):
    """In lockstep a tick's parts all arrive before the next tick's: whatever their order,
    every tick is released once, complete, in stamp order."""
    p = TickPairer(n_robots)
    released = []
    for k in range(n_ticks):
        parts = [(kind, r, (k + 1) * 100 * MS) for kind, r in
                 itertools.product("gp", range(n_robots))]
        rnd.shuffle(parts)
        released += _feed(p, parts)
    assert [t.stamp_ns for t in released] == [(k + 1) * 100 * MS for k in range(n_ticks)]
    assert all(all(t.complete) for t in released)
    for t in released:
        assert [g[1:] for g in t.gradients] == [(r, t.stamp_ns) for r in range(n_robots)]
        assert [q[1:] for q in t.poses] == [(r, t.stamp_ns) for r in range(n_robots)]


def test_bad_robot_index_is_an_error():
    with pytest.raises(IndexError):
        TickPairer(2).add_pose(2, 1, np.zeros(3))
