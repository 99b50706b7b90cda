"""Topic selection of msl-bag record (ros2 bag record's rules)."""

from __future__ import annotations

import pytest

from msl_sim.bag.errors import BagError
from msl_sim.bag.topics import TopicFilter, is_hidden

NAMES = ["/map", "/clock", "/agent_0/odom", "/agent_1/odom", "/agent_0/gradient",
         "/rosout", "/_action/status", "/agent_0/_private"]


def test_default_records_every_visible_topic():
    assert TopicFilter().select(NAMES) == NAMES[:6]


def test_hidden_topics_need_the_flag_or_an_explicit_name():
    assert is_hidden("/agent_0/_private") and not is_hidden("/agent_0/odom")
    assert "/_action/status" in TopicFilter(include_hidden=True).select(NAMES)
    assert TopicFilter(topics=("/_action/status",)).select(NAMES) == ["/_action/status"]


def test_topic_list_accepts_relative_names():
    assert TopicFilter(topics=("map", "/clock")).select(NAMES) == ["/map", "/clock"]


def test_regex_is_searched_anywhere_in_the_name():
    assert TopicFilter(regex="odom").select(NAMES) == ["/agent_0/odom", "/agent_1/odom"]


def test_list_and_regex_add_up():
    f = TopicFilter(topics=("/map",), regex="^/agent_1/")
    assert f.select(NAMES) == ["/map", "/agent_1/odom"]


def test_exclude_removes_matches_but_not_explicitly_listed_topics():
    f = TopicFilter(topics=("/rosout",), regex="^/", exclude="^/rosout$|^/agent_0/")
    assert f.select(NAMES) == ["/map", "/clock", "/agent_1/odom", "/rosout"]
    assert TopicFilter(exclude="odom").select(NAMES) == ["/map", "/clock", "/agent_0/gradient",
                                                         "/rosout"]


def test_all_overrides_a_regex():
    assert TopicFilter(regex="odom", all_topics=True).select(NAMES) == NAMES[:6]


def test_invalid_regex_names_the_option():
    with pytest.raises(BagError, match="exclude"):
        TopicFilter(exclude="(")
