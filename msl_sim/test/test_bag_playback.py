"""Playback order (publish vs log time), the monotone /clock and topic selection (pure)."""

from __future__ import annotations

import pytest

from msl_sim.bag.errors import BagError
from msl_sim.bag.mcapfile import BagMessage
from msl_sim.bag.options import PlayOptions
from msl_sim.bag.playback import MonotoneClock, Reorder, pace_ns
from msl_sim.bag.topics import select_for_playback

S = 1_000_000_000


def msg(topic: str, log: int, pub: int) -> BagMessage:
    return BagMessage(topic, log, pub, b"", 0, 0)


def test_reorder_undoes_a_lagging_recorder_that_gave_a_burst_one_log_time():
    # 36 readings published 0.1 s apart, all taken by the recorder at one log time
    burst = [msg("/r", 48 * S, int(44.8 * S) + k * S // 10) for k in range(36)]
    # ... interleaved in log order with a topic the recorder kept up with
    other = [msg("/o", int(44.8 * S) + k * S // 10, int(44.8 * S) + k * S // 10 + 1)
             for k in range(36)]
    stream = sorted(burst + other, key=lambda m: m.log_time_ns)
    r = Reorder(10 * S)
    out = list(r(stream))
    assert [m.publish_time_ns for m in out] == sorted(m.publish_time_ns for m in stream)
    assert r.late == 0
    assert len(out) == 72


def test_reorder_counts_what_is_displaced_beyond_the_window():
    stream = [msg("/a", 0, 10 * S), msg("/a", 1, 20 * S), msg("/a", 2, 1 * S)]
    r = Reorder(5 * S)
    out = [m.publish_time_ns for m in r(stream)]
    assert out == [10 * S, 1 * S, 20 * S] and r.late == 1


def test_equal_publish_times_keep_the_stream_order():
    stream = [msg(f"/{k}", k, 5) for k in range(5)]
    assert [m.topic for m in Reorder(S)(stream)] == [f"/{k}" for k in range(5)]


def test_pace_time_is_publish_time_for_sent_and_log_time_for_received():
    m = msg("/a", 7, 3)
    assert (pace_ns(m, "sent"), pace_ns(m, "received")) == (3, 7)


def test_clock_never_goes_back_even_for_a_latched_message_before_the_offset():
    c = MonotoneClock()
    assert c.advance(50 * S) == 50 * S
    assert c.advance(0) is None  # the map recorded at 0.0, republished at the start
    assert c.advance(50 * S) is None
    assert c.advance(51 * S) == 51 * S


NAMES = ["/map", "/clock", "/agent_0/odom", "/agent_0/particles", "/agent_1/odom", "/tf"]


@pytest.mark.parametrize(("kw", "expected"), [
    ({}, NAMES),
    ({"topics": ["/map", "agent_1/odom"]}, ["/map", "/agent_1/odom"]),
    ({"regex": "^/agent_0/"}, ["/agent_0/odom", "/agent_0/particles"]),
    ({"topics": ["/map"], "regex": "odom$"}, ["/map", "/agent_0/odom", "/agent_1/odom"]),
    ({"exclude_regex": "particles$"}, [n for n in NAMES if "particles" not in n]),
    ({"exclude_topics": ["/clock", "tf"]}, ["/map", "/agent_0/odom", "/agent_0/particles",
                                            "/agent_1/odom"]),
    ({"regex": "agent", "exclude_regex": "_1/"}, ["/agent_0/odom", "/agent_0/particles"]),
])
def test_playback_selection_follows_ros2_bag_play(kw, expected):
    assert select_for_playback(NAMES, **kw) == expected


def test_bad_regex_and_remap_name_the_option():
    with pytest.raises(BagError, match="exclude_regex"):
        select_for_playback(NAMES, exclude_regex="(")
    with pytest.raises(BagError, match="remap"):
        PlayOptions(bag="x", remap=["/a=/b"]).validate()
    assert PlayOptions(bag="x", remap=["a:=/b/c"]).remappings() == {"/a": "/b/c"}
    with pytest.raises(BagError, match="message_order"):
        PlayOptions(bag="x", message_order="random").validate()
