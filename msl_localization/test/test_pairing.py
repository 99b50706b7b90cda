"""Pairing beacon readings with the odometry of their stamp (msl_localization.pairing)."""

import numpy as np

from msl_localization.pairing import OdomPairer


def _pose(x: float) -> np.ndarray:
    return np.array([x, 0.0, 0.0])


def test_reading_waits_for_its_odometry_in_either_arrival_order():
    p: OdomPairer[str] = OdomPairer(wait_s=0.05)
    assert p.add_reading(100, "r1", "s1", now_s=0.0) == []  # odometry of 100 not there yet
    out = p.add_odom(100, _pose(1.0))
    assert [(o.reading, o.odom[0], o.waited_out) for o in out] == [("r1", 1.0, False)]
    out = p.add_odom(200, _pose(2.0))
    assert out == []
    out = p.add_reading(200, "r2", "s2", now_s=0.1)
    assert [(o.reading, o.odom[0]) for o in out] == [("r2", 2.0)]


def test_a_burst_pairs_every_reading_with_the_odometry_of_its_stamp():
    p: OdomPairer[int] = OdomPairer(wait_s=0.05)
    out = []
    for k in range(1, 6):  # readings of a replayed burst before their odometry
        out += p.add_reading(k * 100, k, None, now_s=0.0)
    assert out == [] and p.pending == 5
    for k in range(1, 6):
        out += p.add_odom(k * 100, _pose(float(k)))
    assert [(o.reading, o.odom[0]) for o in out] == [(k, float(k)) for k in range(1, 6)]


def test_newer_odometry_releases_older_readings_with_the_odometry_of_their_stamp():
    p: OdomPairer[str] = OdomPairer(wait_s=0.05)
    p.add_odom(100, _pose(1.0))
    p.add_odom(200, _pose(2.0))
    p.add_odom(300, _pose(3.0))
    out = p.add_reading(200, "r", None, now_s=0.0)
    assert out[0].odom[0] == 2.0
    out = p.add_reading(250, "between", None, now_s=0.0)
    assert out[0].odom[0] == 2.0  # the newest odometry not after the reading


def test_missing_odometry_releases_the_reading_after_the_wait_with_the_newest_there_is():
    p: OdomPairer[str] = OdomPairer(wait_s=0.05)
    p.add_odom(100, _pose(1.0))
    assert p.add_reading(200, "r", None, now_s=10.0) == []
    assert p.flush(10.01) == []
    out = p.flush(10.06)
    assert [(o.reading, o.odom[0], o.waited_out) for o in out] == [("r", 1.0, True)]
    q: OdomPairer[str] = OdomPairer(wait_s=0.05)  # no odometry at all: zero motion
    q.add_reading(100, "r", None, now_s=0.0)
    (o,) = q.flush(1.0)
    assert o.odom is None


def test_readings_are_released_in_stamp_order_and_stale_ones_are_dropped():
    p: OdomPairer[str] = OdomPairer(wait_s=0.05)
    p.add_reading(100, "a", None, now_s=0.0)
    p.add_reading(200, "b", None, now_s=0.0)
    assert p.add_reading(150, "old", None, now_s=0.0) == []
    assert p.dropped_stale == 1
    out = p.add_odom(200, _pose(2.0))
    assert [o.reading for o in out] == ["a", "b"]
    assert p.add_reading(200, "dup", None, now_s=0.0) == [] and p.dropped_stale == 2


def test_reset_forgets_pending_readings_and_a_restarted_replay_restarts_history():
    p: OdomPairer[str] = OdomPairer(wait_s=0.05)
    p.add_odom(500, _pose(5.0))
    p.add_reading(600, "x", None, now_s=0.0)
    p.reset()
    assert p.pending == 0
    p.add_odom(100, _pose(1.0))  # stamps went back: the history starts anew
    (o,) = p.add_reading(100, "y", None, now_s=0.0)
    assert o.odom[0] == 1.0
