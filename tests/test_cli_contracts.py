"""Command-line contracts of every entry point: --help, -p checks, SIGTERM, use_sim_time."""

from __future__ import annotations

import ast
import dataclasses
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml
from conftest import spin_until

ROOT = Path(__file__).resolve().parents[1]
#: Node entry points -> (config dataclass "module:Class", node name).
NODES = {
    "msl-sim": ("msl_sim.config:SimConfig", "msl_sim"),
    "localization-node": ("msl_localization.node_config:LocalizationConfig", "localization"),
    "scripted-driver": ("msl_agents.scripted_driver:DriverConfig", "scripted_driver"),
    "mdp-agent": ("msl_planner.agent_core:AgentConfig", "mdp_agent"),
    "search-agent": ("msl_agents.search_agent.config:SearchAgentConfig", "search_agent"),
}
CMAKE_TOOLS = ["msl-topic", "msl-node"]  # installed by msl_interfaces/CMakeLists.txt


def entry_points() -> list[str]:
    """Every console script of every package (setup.py ENTRY_POINTS) plus the CMake tools."""
    names = list(CMAKE_TOOLS)
    for setup in sorted(ROOT.glob("msl_*/setup.py")):
        tree = ast.parse(setup.read_text())
        for node in ast.walk(tree):
            targets = node.targets if isinstance(node, ast.Assign) else \
                [node.target] if isinstance(node, ast.AnnAssign) else []
            if any(getattr(t, "id", "") == "ENTRY_POINTS" for t in targets):
                names += [e.value.split("=")[0].strip() for e in node.value.elts]
    assert len(names) > len(CMAKE_TOOLS), "no ENTRY_POINTS found in the setup.py files"
    return names


def config_class(spec: str) -> type:
    import importlib

    module, cls = spec.split(":")
    return getattr(importlib.import_module(module), cls)


def test_the_list_of_node_entry_points_is_complete():
    # a new node entry point must be added to NODES (and so gets the tests below)
    known_tools = {"msl-mission", "msl-scenario", "msl-bag", "msl-optbench", "msl-locbench",
                   "msl-qlearn", "msl-train", "msl-benchmark", "msl-container", *CMAKE_TOOLS}
    assert set(entry_points()) - known_tools - set(NODES) == set()


@pytest.mark.slow
@pytest.mark.parametrize("prog", entry_points())
def test_every_entry_point_answers_help_and_exits_0(prog, ros_env):
    res = subprocess.run([prog, "--help"], env=ros_env, capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.startswith("usage:"), res.stdout[:500]
    if prog in NODES:
        cls = config_class(NODES[prog][0])
        rows = {ln.split()[0]: ln for ln in res.stdout.splitlines() if ln.startswith("  ")}
        for f in dataclasses.fields(cls):
            assert f.name in rows, f"{prog} --help does not list {f.name}"
            if f.metadata.get("unit"):
                assert f"[{f.metadata['unit']}]" in rows[f.name]
        assert "use_sim_time" in rows


BAD = [
    ("localization-node", "n_particles:=abc", "n_particles"),
    ("localization-node", "n_particles:=1000.5", "n_particles"),
    ("localization-node", "robots:=agent_0", "robots"),
    ("localization-node", "bogus:=1", "bogus"),
    ("localization-node", "sensor_qos:=fast", "sensor_qos"),
    ("scripted-driver", "robots:=agent_0", "robots"),
    ("scripted-driver", "speed:=fast", "speed"),
    ("scripted-driver", "bogus:=1", "bogus"),
    ("msl-sim", "bogus:=1", "bogus"),
    ("msl-sim", "max_ticks:=1.5", "max_ticks"),
    ("mdp-agent", "bogus:=1", "bogus"),
    ("mdp-agent", "connectivity:=many", "connectivity"),
    ("search-agent", "bogus:=1", "bogus"),
    ("search-agent", "strategy:=teleport", "strategy"),
    ("search-agent", "thrust1:=-1.0", "thrust1"),
]


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize(("prog", "override", "field"), BAD)
def test_bad_parameter_exits_2_naming_the_field_without_a_traceback(prog, override, field,
                                                                   ros_env):
    res = subprocess.run([prog, "--ros-args", "-p", override], env=ros_env,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2, (res.returncode, res.stderr[-2000:])
    assert f"{field}:" in res.stderr and "Traceback" not in res.stderr, res.stderr


@pytest.mark.ros
@pytest.mark.slow
def test_int_for_a_float_parameter_is_accepted(launch, ros):
    drv = launch(["scripted-driver", "--ros-args", "-p", "speed:=1"], name="driver")
    assert spin_until(ros, lambda: "scripted_driver" in ros.get_node_names(), 60), drv.output()
    assert drv.proc.poll() is None


def _ready(ros, launched, node_name: str) -> None:
    ok = spin_until(ros, lambda: node_name in ros.get_node_names()
                    or launched.proc.poll() is not None, timeout=90)
    assert ok and launched.proc.poll() is None, launched.output()[-2000:]
    spin_until(ros, lambda: False, timeout=0.5)  # idle: nothing left to set up


def _term_seconds(launched) -> float:
    t0 = time.monotonic()
    launched.proc.send_signal(signal.SIGTERM)
    launched.proc.wait(timeout=30)
    return time.monotonic() - t0


#: A bare rclpy node that idles in ``rclpy.spin`` (the baseline of the SIGTERM test).
BARE_NODE = ("import rclpy, rclpy.node\n"
             "rclpy.init()\n"
             "node = rclpy.node.Node('term_baseline')\n"
             "try:\n"
             "    rclpy.spin(node)\n"
             "except BaseException:\n"
             "    pass\n"
             "finally:\n"
             "    node.destroy_node()\n"
             "    rclpy.try_shutdown()\n")


def _bare_node_term_seconds(launch, ros) -> float:
    """How long a bare idle rclpy node takes to end after SIGTERM, now, on this machine."""
    import sys

    bare = launch([sys.executable, "-c", BARE_NODE], name="bare_node")
    _ready(ros, bare, "term_baseline")
    return _term_seconds(bare)


def _sample_bag(tmp_path: Path) -> Path:
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    from msl_sim.bag.qos_yaml import QosProfileData
    from msl_sim.bag.writer import BagWriter

    w = BagWriter(tmp_path / "bag")
    cid = w.add_topic("/chatter", "std_msgs/msg/String", [QosProfileData(depth=0)])
    w.write(cid, serialize_message(String(data="x")), 1)
    w.close()
    return tmp_path / "bag"


#: (command, node name in the graph); every one idles, waiting for input.
IDLE = [
    (["msl-sim", "--ros-args", "-p", "write_report:=false", "-p", "start_timeout:=300.0"],
     "msl_sim"),
    (["localization-node"], "localization"),
    (["scripted-driver"], "scripted_driver"),
    (["mdp-agent"], "mdp_agent"),
    (["search-agent", "--ros-args", "-r", "__ns:=/agent_0"], "search_agent"),
    (["msl-bag", "record", "-o", "{tmp}/rec", "-e", "^/nothing$"], "msl_bag_recorder"),
    (["msl-bag", "play", "{bag}", "--keep-alive"], "msl_bag_player"),
    (["msl-topic", "echo", "/nothing", "std_msgs/msg/String"], None),
    (["msl-topic", "hz", "/nothing"], None),
]


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize(("cmd", "node_name"), IDLE, ids=[" ".join(c[:2]) for c, _ in IDLE])
def test_every_node_ends_within_a_second_of_sigterm_even_when_idle(cmd, node_name, launch,
                                                                   ros, tmp_path):
    bag = _sample_bag(tmp_path) if "{bag}" in cmd else None
    cmd = [c.format(tmp=tmp_path, bag=bag) for c in cmd]
    proc = launch(cmd, name=Path(cmd[0]).name)
    if node_name is None:  # the CLI tools' hidden node: _msl_topic_<pid>
        node_name = f"_msl_topic_{proc.proc.pid}"
    _ready(ros, proc, node_name)
    dt = _term_seconds(proc)
    assert proc.proc.returncode == 0, proc.output()[-2000:]
    if dt >= 1.0:
        # Over a second: a hang (a node waiting out a timer or a join) or a busy machine.
        # Judge it against a bare rclpy node's shutdown measured now, on the same machine:
        # on an idle machine that takes ~0.1-0.3 s, under load several times more.
        base = _bare_node_term_seconds(launch, ros)
        assert dt < 1.0 + 2.0 * base, (f"{cmd[0]} took {dt:.2f} s to end after SIGTERM "
                                       f"(a bare rclpy node: {base:.2f} s)")


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize("value", [False, True])
def test_localization_node_respects_use_sim_time(value, launch, ros, ros_env):
    loc = launch(["localization-node", "--ros-args", "-p", "robots:=[agent_0]",
                  "-p", f"use_sim_time:={'true' if value else 'false'}"], name="localization")
    _ready(ros, loc, "localization")
    dump = subprocess.run(["msl-node", "params", "/localization", "use_sim_time"],
                          env=ros_env, capture_output=True, text=True, timeout=60)
    assert dump.returncode == 0, dump.stderr
    assert yaml.safe_load(dump.stdout)["/localization"]["ros__parameters"][
        "use_sim_time"] is value
