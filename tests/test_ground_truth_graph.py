"""Only the referee, the recorder and evaluation tools may read ground truth.

Starts the whole pipeline (simulator, localization node, a scripted driver, a
search agent and, when installed, the MDP agent) and checks the ROS graph: no node except the
simulator/referee, a recorder or this test subscribes to a ``ground_truth``
topic.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from conftest import spin_until

pytestmark = [pytest.mark.ros, pytest.mark.slow]

DATA = Path(__file__).resolve().parent / "data"
ALLOWED = {"msl_sim", "msl_bag_recorder", "recorder"}


def test_no_agent_planner_or_localization_node_reads_ground_truth(launch, ros):
    launch(["localization-node", "--ros-args", "-p", "robots:=[agent_0,agent_1,mdp_agent]",
            "-p", "use_sim_time:=true"], name="loc")
    launch(["scripted-driver", "--ros-args", "-p", "robots:=[agent_0]",
            "-p", "use_sim_time:=true"], name="driver")
    launch(["search-agent", "--ros-args", "-r", "__ns:=/agent_1", "-p", "team_size:=2",
            "-p", "strategy:=frontier", "-p", "use_sim_time:=true"], name="search_agent")
    expected = {"localization", "scripted_driver", "search_agent"}
    if shutil.which("mdp-agent"):
        launch(["mdp-agent", "--ros-args", "-r", "__ns:=/mdp_agent", "-p", "use_sim_time:=true"],
               name="mdp")
        expected.add("mdp_agent")
    launch(["msl-sim", "--ros-args", "-p", f"scenario:={DATA / 'two_rooms.yaml'}",
            "-p", "write_report:=false", "-p", "max_ticks:=100000",
            "-p", "exit_on_finish:=false"], name="sim")  # alive however fast the mission ends

    def names() -> set[str]:
        return {n for n, _ns in ros.get_node_names_and_namespaces()}

    assert spin_until(ros, lambda: expected | {"msl_sim"} <= names(), timeout=90), names()

    def subscriptions() -> dict[str, frozenset[str]]:
        out = {}
        for name, ns in ros.get_node_names_and_namespaces():
            try:
                subs = ros.get_subscriber_names_and_types_by_node(name, ns)
            except Exception:  # a node that just went away (NodeNameNonExistentError)
                continue
            out[f"{ns}/{name}"] = frozenset(t for t, _ in subs)
        return out

    def discovered() -> bool:
        # every node reads something (at least /map or its pose): an empty list means its
        # subscriptions are not discovered yet, and checking it would prove nothing
        subs = subscriptions()
        mine = {k: v for k, v in subs.items() if k.rsplit("/", 1)[-1] in expected | {"msl_sim"}}
        return (len(mine) >= len(expected) + 1 and all(mine.values())
                and "/agent_0/pose" in subs.get("//msl_sim", subs.get("/msl_sim", frozenset())))

    assert spin_until(ros, discovered, timeout=90), subscriptions()
    spin_until(ros, lambda: False, timeout=1.0)  # late endpoints of the same nodes
    checked = 0
    for name, ns in ros.get_node_names_and_namespaces():
        if name in ALLOWED or name.startswith("pytest_"):
            continue
        subs = ros.get_subscriber_names_and_types_by_node(name, ns)
        readers = [t for t, _ in subs if t.rstrip("/").endswith("ground_truth")]
        assert not readers, f"node {ns}/{name} subscribes to {readers}"
        checked += 1
    assert checked >= len(expected)
    # the search agent steers from the pose estimate and its own readings
    agent_subs = {t for t, _ in ros.get_subscriber_names_and_types_by_node("search_agent",
                                                                           "/agent_1")}
    assert {"/agent_1/pose", "/agent_1/gradient", "/coverage_map"} <= agent_subs, agent_subs
    # and the referee does read the estimates it scores
    sim_subs = {t for t, _ in ros.get_subscriber_names_and_types_by_node("msl_sim", "/")}
    assert "/agent_0/pose" in sim_subs
