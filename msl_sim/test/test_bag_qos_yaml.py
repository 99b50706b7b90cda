"""Offered QoS profiles as rosbag2 stores them, and the record / replay QoS rules."""

from __future__ import annotations

import pytest

from msl_runtime import contract
from msl_sim.bag.errors import BagError
from msl_sim.bag.qos_yaml import (
    INFINITE,
    QosProfileData,
    QosTime,
    contract_depth,
    dump_profiles,
    from_spec,
    load_profiles,
    replay_profile,
    request_for_offers,
    to_spec,
)

# What rosbag2 (Jazzy, bag version 9) writes into the MCAP channel metadata for a
# publisher seen through discovery (history is not discoverable: unknown / 0).
ROSBAG2_TEXT = """\
- history: unknown
  depth: 0
  reliability: reliable
  durability: transient_local
  deadline:
    sec: 9223372036
    nsec: 854775807
  lifespan:
    sec: 9223372036
    nsec: 854775807
  liveliness: automatic
  liveliness_lease_duration:
    sec: 9223372036
    nsec: 854775807
  avoid_ros_namespace_conventions: false"""

LATCHED_OFFER = QosProfileData(history="unknown", depth=0, durability="transient_local")
VOLATILE_OFFER = QosProfileData(history="unknown", depth=0)


def test_dump_matches_rosbag2_channel_metadata_text():
    assert dump_profiles([LATCHED_OFFER]) == ROSBAG2_TEXT


def test_load_inverts_dump_for_several_publishers():
    offers = [LATCHED_OFFER, QosProfileData(reliability="best_effort", depth=5,
                                            lifespan=QosTime(1, 500))]
    assert load_profiles(dump_profiles(offers)) == offers
    assert dump_profiles([]) == "" and load_profiles("") == []


def test_version_8_integer_enums_are_read_as_names():
    text = ROSBAG2_TEXT.replace("history: unknown", "history: 1").replace(
        "reliability: reliable", "reliability: 2").replace(
        "durability: transient_local", "durability: 1").replace(
        "liveliness: automatic", "liveliness: 1")
    (p,) = load_profiles(text)
    assert (p.history, p.reliability, p.durability, p.liveliness) == (
        "keep_last", "best_effort", "transient_local", "automatic")


def test_invalid_profiles_raise_bag_error():
    with pytest.raises(BagError, match="offered_qos_profiles"):
        load_profiles("- history: keep_last\n  depth: 1\n")  # no reliability
    with pytest.raises(BagError, match="invalid YAML"):
        load_profiles("- [unclosed")


def test_recorder_requests_transient_local_only_if_every_publisher_offers_it():
    assert request_for_offers([LATCHED_OFFER]) == (True, True)
    assert request_for_offers([LATCHED_OFFER, VOLATILE_OFFER]) == (True, False)
    best_effort = QosProfileData(reliability="best_effort")
    assert request_for_offers([VOLATILE_OFFER, best_effort]) == (False, False)
    assert request_for_offers([]) == (True, False)


def test_latched_map_is_replayed_transient_local_with_the_contract_depth():
    p = replay_profile("/map", [LATCHED_OFFER])
    assert (p.reliability, p.durability, p.depth) == ("reliable", "transient_local", 1)
    p = replay_profile("/sources/confirmed", [LATCHED_OFFER])
    assert p.depth == contract.SOURCES_CONFIRMED.qos.depth == 50


def test_unknown_latched_topic_gets_rosbag2_default_depth_and_volatile_gets_deep_queue():
    assert replay_profile("/foo/bar/baz", [LATCHED_OFFER]).depth == 10
    p = replay_profile("/agent_0/odom", [VOLATILE_OFFER])
    assert (p.durability, p.depth, p.history) == ("volatile", 1000, "keep_last")


def test_mixed_offers_replay_with_rosbag2_default_offer():
    p = replay_profile("/x", [LATCHED_OFFER, QosProfileData(reliability="best_effort")])
    assert (p.reliability, p.durability) == ("reliable", "volatile")


def test_recorded_depth_is_kept_when_known():
    offer = QosProfileData(depth=7, durability="transient_local")
    assert replay_profile("/map", [offer]).depth == 7


def test_contract_depth_matches_per_robot_topics_inside_any_namespace():
    assert contract_depth("/agent_3/plan") == contract.PLAN.qos.depth
    assert contract_depth("/mission/status") == contract.MISSION_STATUS.qos.depth
    assert contract_depth("/agent_3/unknown") is None


def test_contract_spec_round_trips_through_profile_data():
    for spec in (contract.LATCHED, contract.SENSOR, contract.BEST_EFFORT, contract.CONFIRMED):
        assert to_spec(from_spec(spec)) == spec
    assert from_spec(contract.LATCHED).deadline == INFINITE
