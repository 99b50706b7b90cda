"""msl-topic and msl-node against real node processes on a private domain."""

from __future__ import annotations

import json
import math
import subprocess
import time
from pathlib import Path

import pytest
import yaml
from conftest import PYTHON

pytestmark = [pytest.mark.ros, pytest.mark.slow]

HELPER = Path(__file__).resolve().parent / "helpers" / "bag_publisher.py"


def run(env: dict[str, str], *cmd: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run(list(cmd), env=env, capture_output=True, text=True, timeout=timeout)


def docs(text: str) -> list[object]:
    """The YAML documents of echo's output (separated by ---)."""
    return [yaml.safe_load(d) for d in text.split("---\n") if d.strip()]


def progress(launched) -> list[dict]:
    out = []
    for line in launched.output().splitlines():
        if line.startswith('{"event": "progress"'):
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                pass
    return out


@pytest.fixture
def publisher(launch):
    """The bag helper publishing odom / beacons / gradient at 50 Hz and a latched /map."""
    pub = launch([PYTHON, str(HELPER), "--forever", "--rate", "50", "--late-after", "-1"],
                 name="publisher")
    deadline = time.monotonic() + 60
    while not progress(pub):
        assert time.monotonic() < deadline and pub.proc.poll() is None, pub.output()[-2000:]
        time.sleep(0.1)
    return pub


def test_topic_list_info_and_echo_work_on_any_message_type(publisher, ros_env):
    ls = run(ros_env, "msl-topic", "list", "-t", "--spin-time", "5")
    assert ls.returncode == 0, ls.stderr
    lines = ls.stdout.splitlines()
    assert "/agent_0/odom [nav_msgs/msg/Odometry]" in lines
    assert "/agent_0/beacons [msl_interfaces/msg/BeaconRanges]" in lines
    assert "/map [nav_msgs/msg/OccupancyGrid]" in lines
    count = run(ros_env, "msl-topic", "list", "-c", "--spin-time", "5")
    assert int(count.stdout) == len(lines)

    info = run(ros_env, "msl-topic", "info", "/agent_0/odom", "-v", "--spin-time", "5")
    assert info.returncode == 0, info.stderr
    assert "Type: nav_msgs/msg/Odometry" in info.stdout
    assert "Publisher count: 1" in info.stdout and "Node name: bag_test_publisher" in info.stdout
    assert "Topic type hash: RIHS01_" in info.stdout and "Reliability: RELIABLE" in info.stdout

    # a custom message, NaN kept; the type comes from discovery
    beacons = run(ros_env, "msl-topic", "echo", "/agent_0/beacons", "--once", timeout=60)
    assert beacons.returncode == 0, beacons.stderr
    (b,) = docs(beacons.stdout)
    assert b["header"]["frame_id"].startswith("seq:") and b["beacon_ids"] == ["b0", "b1", "b2"]
    assert math.isnan(b["value"][1])

    # latched /map: the compatible QoS is transient local, so the history arrives
    grid = run(ros_env, "msl-topic", "echo", "/map", "--once", "--timeout", "20")
    assert grid.returncode == 0, grid.stderr
    assert docs(grid.stdout)[0]["data"][:6] == [0, 0, 0, 0, 0, 100]
    # ... and a volatile request (ros2's --qos-durability) does not get it
    vol = run(ros_env, "msl-topic", "echo", "/map", "--qos-durability", "volatile",
              "--timeout", "3")
    assert vol.returncode == 1 and "no message" in vol.stderr

    three = run(ros_env, "msl-topic", "echo", "/agent_0/odom", "-n", "3", "--field",
                "header.frame_id", "--qos-reliability", "best_effort")
    assert three.returncode == 0, three.stderr
    seqs = [int(d.split(":")[1]) for d in docs(three.stdout)]
    assert len(seqs) == 3 and seqs == sorted(seqs)

    gone = run(ros_env, "msl-topic", "info", "/nope", "--spin-time", "1")
    assert gone.returncode == 1 and "unknown topic" in gone.stderr
    absent = run(ros_env, "msl-topic", "echo", "/nope", "nav_msgs/msg/Odometry",
                 "--timeout", "2")
    assert absent.returncode == 1


def test_topic_hz_matches_the_publishers_own_rate(publisher, ros_env):
    before = progress(publisher)[-1]
    hz = run(ros_env, "msl-topic", "hz", "/agent_0/gradient", "--duration", "6", timeout=90)
    after = progress(publisher)[-1]
    assert hz.returncode == 0, hz.stderr
    rates = [float(line.split(":")[1]) for line in hz.stdout.splitlines()
             if line.startswith("average rate:")]
    assert rates, hz.stdout + hz.stderr
    n = after["published"]["/agent_0/gradient"] - before["published"]["/agent_0/gradient"]
    actual = n / (after["t"] - before["t"])  # what the publisher achieved meanwhile
    assert abs(rates[-1] - actual) < 0.25 * actual, (rates, actual)


def test_node_list_info_and_params_dump_a_parameter_file_the_node_accepts(launch, ros_env,
                                                                         tmp_path):
    from msl_agents.scripted_driver import DriverConfig
    from msl_runtime.params import load_param_file

    drv = launch(["scripted-driver", "--ros-args", "-r", "__ns:=/agent_3", "-p",
                  "speed:=0.7", "-p", "waypoints:=[1.0, 2.0, 3.0, 4.0]"], name="driver")
    deadline = time.monotonic() + 60
    while True:
        ls = run(ros_env, "msl-node", "list", "--spin-time", "3")
        if "/agent_3/scripted_driver" in ls.stdout.splitlines():
            break
        assert time.monotonic() < deadline and drv.proc.poll() is None, drv.output()[-2000:]
    info = run(ros_env, "msl-node", "info", "/agent_3/scripted_driver", "--spin-time", "5")
    assert "    /agent_3/cmd_vel: geometry_msgs/msg/TwistStamped" in info.stdout, info.stdout
    assert "    /agent_3/pose: geometry_msgs/msg/PoseWithCovarianceStamped" in info.stdout

    dump = run(ros_env, "msl-node", "params", "/agent_3/scripted_driver")
    assert dump.returncode == 0, dump.stderr
    params = yaml.safe_load(dump.stdout)["/agent_3/scripted_driver"]["ros__parameters"]
    assert params["speed"] == 0.7 and params["waypoints"] == [1.0, 2.0, 3.0, 4.0]
    assert params["use_sim_time"] is False and params["pattern"] == "lawnmower"
    # the dump is a parameter file: feed it back (qos_overrides & co. are ROS's own)
    f = tmp_path / "dump.yaml"
    f.write_text(dump.stdout.replace("/agent_3/scripted_driver:", "scripted_driver:"))
    assert load_param_file(f, DriverConfig, "scripted_driver").speed == 0.7

    one = run(ros_env, "msl-node", "params", "/agent_3/scripted_driver", "speed", "tolerance")
    assert yaml.safe_load(one.stdout) == {"/agent_3/scripted_driver": {"ros__parameters": {
        "speed": 0.7, "tolerance": 0.3}}}
    nobody = run(ros_env, "msl-node", "params", "/nobody", "--timeout", "2")
    assert nobody.returncode == 1 and "no answer" in nobody.stderr
