"""Unit tests of the start gate (a controller's first answer waits for its peers' endpoints)."""

import pytest

from msl_runtime.start_gate import Need, StartGate


class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_gate_without_needs_is_open_from_the_start():
    gate = StartGate([Need("publishers of /x", lambda: 0, 0)], timeout_s=5.0)
    assert gate.is_open and gate.ready() and gate.timed_out == []


def test_gate_opens_when_every_count_reaches_what_is_wanted():
    counts = {"a": 0, "b": 1}
    clock = FakeClock()
    gate = StartGate([Need("a", lambda: counts["a"], 2), Need("b", lambda: counts["b"], 1)],
                     timeout_s=5.0, clock=clock)
    assert not gate.ready()
    assert gate.missing() == ["a: 0/2"]
    counts["a"] = 1
    clock.t += 1.0
    assert not gate.ready()
    counts["a"] = 3  # more than wanted (e.g. a recorder) is fine
    clock.t += 1.0
    assert gate.ready() and gate.timed_out == [] and gate.waited_s == pytest.approx(2.0)


def test_gate_gives_up_after_the_timeout_and_says_what_was_missing():
    clock = FakeClock()
    gate = StartGate([Need("subscribers of /y", lambda: 1, 3)], timeout_s=5.0, clock=clock)
    assert not gate.ready()  # the wait starts at the first question
    clock.t += 4.9
    assert not gate.ready()
    clock.t += 0.2
    assert gate.ready()
    assert gate.timed_out == ["subscribers of /y: 1/3"]


def test_open_gate_stays_open_when_a_peer_leaves():
    counts = {"a": 1}
    gate = StartGate([Need("a", lambda: counts["a"], 1)], timeout_s=5.0, clock=FakeClock())
    assert gate.ready()
    counts["a"] = 0
    assert gate.ready() and gate.is_open


def test_negative_timeout_is_refused():
    with pytest.raises(ValueError, match="timeout_s"):
        StartGate([], timeout_s=-1.0)
