"""Topic-level tests of the localization node: real processes on a private domain.

The simulator (no perfect localization) publishes odometry and beacons, the
localization node publishes poses, the scripted driver answers them with
``cmd_vel``: the lockstep chain. The test reads ``/<robot>/ground_truth``
(tests are evaluation tools; the node never does).
"""

from __future__ import annotations

import math
import subprocess
import time

import pytest
from conftest import spin_until

pytestmark = pytest.mark.ros

ROBOTS = ["agent_0", "agent_1", "mdp_agent"]
CELL = 1.0  # walls_30x20 resolution, m
CONVERGE_BY_S = 5.0  # sim seconds: from then on every pose is within one cell
OBSERVE_UNTIL_S = 12.0


def _qos(spec):
    from msl_runtime.ros_common import qos

    return qos(spec)


def _stamp(m) -> int:
    return int(m.header.stamp.sec) * 1_000_000_000 + int(m.header.stamp.nanosec)


@pytest.mark.slow
def test_pose_converges_to_within_one_cell_of_ground_truth(launch, ros):
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from nav_msgs.msg import Odometry

    from msl_runtime import contract as C

    truth: dict[str, dict[int, tuple[float, float]]] = {r: {} for r in ROBOTS}
    poses: dict[str, dict[int, tuple[float, float]]] = {r: {} for r in ROBOTS}

    def keep(store, robot):
        def cb(m):
            store[robot][_stamp(m)] = (m.pose.pose.position.x, m.pose.pose.position.y)
        return cb

    for r in ROBOTS:
        ros.create_subscription(Odometry, C.robot_topic(r, C.GROUND_TRUTH), keep(truth, r),
                                _qos(C.GROUND_TRUTH.qos))
        ros.create_subscription(PoseWithCovarianceStamped, C.robot_topic(r, C.POSE),
                                keep(poses, r), _qos(C.POSE.qos))
    robots = "[" + ", ".join(ROBOTS) + "]"
    loc = launch(["localization-node", "--ros-args", "-p", f"robots:={robots}",
                  "-p", "use_sim_time:=true"], name="localization")
    sim = launch(["msl-sim", "--ros-args", "-p", "scenario:=walls_30x20",
                  "-p", "perfect_localization:=false", "-p", "mode:=lockstep",
                  "-p", "write_report:=false", "-p", "start_timeout:=30.0",
                  "-p", "lockstep_timeout:=2.0", "-p", "max_ticks:=100000"], name="sim")
    # The simulator starts ticking once the driver's cmd_vel publishers appear, and the
    # chain runs at ~100 ticks/s: make sure this test already reads the simulator's
    # topics (discovery takes a moment) before the driver gives the go.
    gt_topics = [C.robot_topic(r, C.GROUND_TRUTH) for r in ROBOTS]
    assert spin_until(ros, lambda: all(ros.count_publishers(t) for t in gt_topics), timeout=30)
    spin_until(ros, lambda: False, timeout=1.0)
    drv = launch(["scripted-driver", "--ros-args", "-p", f"robots:={robots}",
                  "-p", "use_sim_time:=true"], name="driver")
    horizon_ns = int(OBSERVE_UNTIL_S * 1e9)

    def done() -> bool:
        return all(any(s >= horizon_ns for s in poses[r]) for r in ROBOTS)

    ok = spin_until(ros, done, timeout=150)
    logs = (f"\nsim:\n{sim.output()[-1500:]}\nloc:\n{loc.output()[-1500:]}"
            f"\ndrv:\n{drv.output()[-800:]}")
    assert ok, f"poses up to {OBSERVE_UNTIL_S} s did not arrive: " + str(
        {r: len(poses[r]) for r in ROBOTS}) + logs
    for r in ROBOTS:
        # every pose carries the stamp of a tick of the simulator (the reading's stamp)
        matched = sorted(s for s in poses[r] if s in truth[r] and s <= horizon_ns)
        assert len(matched) >= 0.9 * len([s for s in poses[r] if s <= horizon_ns]), (
            r, len(truth[r]), sorted(truth[r])[:3], sorted(poses[r])[:3], logs)
        assert len(matched) > 50, (r, len(matched))
        late = [s for s in matched if s >= CONVERGE_BY_S * 1e9]
        errors = [math.dist(poses[r][s], truth[r][s]) for s in late]
        first = math.dist(poses[r][matched[0]], truth[r][matched[0]])
        print(f"{r}: {len(matched)} poses matched, first error {first:.2f} m, "
              f"max error after {CONVERGE_BY_S} s {max(errors):.2f} m")
        assert late and max(errors) < CELL, (
            f"{r}: max error {max(errors):.2f} m after {CONVERGE_BY_S} s" + logs)
    assert loc.proc.poll() is None, "localization node died" + logs


def _beacons(values, stamp_s: float, model: int = 0, n: int = 4):
    from msl_interfaces.msg import BeaconRanges
    from msl_runtime.ros_common import to_time_msg

    m = BeaconRanges()
    m.header.stamp = to_time_msg(stamp_s)
    m.header.frame_id = "map"
    m.model = model
    xs, ys = [0.0, 10.0, 10.0, 0.0], [0.0, 0.0, 8.0, 8.0]
    m.beacon_ids = [f"b{i}" for i in range(n)]
    m.beacon_x, m.beacon_y = xs[:n], ys[:n]
    m.value = list(values)
    m.std = [0.1] * n
    m.max_range = 13.0
    return m


def _ranges(x: float, y: float) -> list[float]:
    return [math.dist((x, y), b) for b in ((0, 0), (10, 0), (10, 8), (0, 8))]


def test_node_survives_a_burst_of_malformed_messages(launch, ros):
    import numpy as np
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from nav_msgs.msg import OccupancyGrid, Odometry

    from msl_interfaces.msg import BeaconRanges
    from msl_runtime import contract as C
    from msl_runtime.grid import GridMap
    from msl_runtime.msgconv import grid_to_msg
    from msl_runtime.ros_common import to_time_msg

    got: list[PoseWithCovarianceStamped] = []
    ros.create_subscription(PoseWithCovarianceStamped, "/agent_0/pose", got.append,
                            _qos(C.POSE.qos))
    pub_b = ros.create_publisher(BeaconRanges, "/agent_0/beacons", _qos(C.BEACONS.qos))
    pub_ghost = ros.create_publisher(BeaconRanges, "/ghost/beacons", _qos(C.BEACONS.qos))
    pub_o = ros.create_publisher(Odometry, "/agent_0/odom", _qos(C.ODOM.qos))
    pub_i = ros.create_publisher(PoseWithCovarianceStamped, "/agent_0/initialpose",
                                 _qos(C.INITIAL_POSE.qos))
    pub_map = ros.create_publisher(OccupancyGrid, "/map", _qos(C.MAP.qos))
    # reliable: every message counts here (a best-effort reader may drop the first ones
    # while discovery completes on its side)
    loc = launch(["localization-node", "--ros-args", "-p", "robots:=[agent_0]",
                  "-p", "variant:=standard", "-p", "warn_period:=60.0",
                  "-p", "sensor_qos:=reliable"], name="localization")
    ok = spin_until(ros, lambda: pub_b.get_subscription_count() > 0
                    and pub_map.get_subscription_count() > 0, timeout=30)
    assert ok, loc.output()

    # 1. readings before the map: held (a replay's burst may overtake the latched map)
    early = [_beacons(_ranges(3.0, 3.0), 0.1 * k) for k in range(5)]
    for m in early:
        pub_b.publish(m)
    spin_until(ros, lambda: False, timeout=1.0)
    assert not got

    # 2. a malformed map, then the real one (10 m x 8 m, free inside a border wall)
    bad_map = OccupancyGrid()
    bad_map.info.width, bad_map.info.height, bad_map.info.resolution = 10, 8, 1.0
    bad_map.data = [0] * 7
    pub_map.publish(bad_map)
    # latched with depth 1: let the bad map arrive before the good one replaces it
    assert spin_until(ros, lambda: "dropping malformed /map" in loc.output(), timeout=10), (
        loc.output())
    grid = np.zeros((8, 10), dtype=bool)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = True
    pub_map.publish(grid_to_msg(GridMap(grid, 1.0)))
    spin_until(ros, lambda: "filters (re)started" in loc.output(), timeout=10)
    # ... and answered once the map is there
    assert spin_until(ros, lambda: len(got) == 5, timeout=10), loc.output()
    assert [_stamp(m) for m in got] == [_stamp(m) for m in early]
    got.clear()

    # 3. the burst: every kind of malformed input, many times
    nan = float("nan")
    bad = [
        _beacons([nan] * 4, 1.0),
        _beacons([1.0, 2.0, 3.0], 1.0),  # 3 values for 4 beacons
        _beacons([1.0, float("inf"), 3.0, 4.0], 1.0),
        _beacons([1.0, 2.0, 3.0, 4.0], 1.0, model=9),
        _beacons([0.0, 1.0, 2.0, 3.0], 1.0, model=1),
    ]
    bad[4].reference_index = 17
    for _ in range(40):
        for m in bad:
            pub_b.publish(m)
        pub_ghost.publish(_beacons(_ranges(3, 3), 1.0))  # a robot the node does not serve
        o = Odometry()
        o.header.stamp = to_time_msg(1.0)
        o.pose.pose.position.x = nan
        pub_o.publish(o)
        ip = PoseWithCovarianceStamped()
        ip.header.frame_id = "somewhere_else"
        pub_i.publish(ip)
    spin_until(ros, lambda: False, timeout=1.5)
    assert not got, "a malformed reading produced a pose"
    assert loc.proc.poll() is None, loc.output()

    # 4. valid readings still work; poses carry the readings' stamps
    stamps = []
    for k in range(20):
        t = 2.0 + 0.1 * k
        o = Odometry()
        o.header.stamp = to_time_msg(t)
        o.pose.pose.orientation.w = 1.0
        pub_o.publish(o)
        vals = _ranges(6.5, 4.5)
        if k % 3 == 0:
            vals[1] = nan  # a missed ping is fine
        pub_b.publish(_beacons(vals, t))
        stamps.append(_stamp(_beacons(vals, t)))
        spin_until(ros, lambda k=k: len(got) > k, timeout=5)
    assert len(got) == 20, loc.output()
    assert [_stamp(m) for m in got] == stamps
    last = got[-1].pose.pose.position
    assert math.dist((last.x, last.y), (6.5, 4.5)) < 0.5
    assert loc.proc.poll() is None
    out = loc.output()
    assert "dropping beacon reading" in out
    assert "dropping malformed /map" in out and "dropping odometry" in out
    assert "dropping initialpose" in out
    # throttled: far fewer warning lines than malformed messages (200+ beacons alone)
    assert out.count("WARN") < 40, out.count("WARN")


def test_invalid_parameters_exit_with_code_2(ros_env):
    for params in (["-p", "variant:=amcl"], ["-p", "n_particles:=2"], ["-p", "robots:=['a/b']"],
                   ["-p", "wait_pose_readers:=[1,2]"]):
        proc = subprocess.run(["localization-node", "--ros-args", *params], env=ros_env,
                              capture_output=True, text=True, timeout=60)
        assert proc.returncode == 2, (params, proc.stdout, proc.stderr)
        assert "localization-node:" in proc.stderr


def test_initialpose_reinitialises_around_the_given_pose(launch, ros):
    import numpy as np
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from nav_msgs.msg import OccupancyGrid

    from msl_interfaces.msg import BeaconRanges
    from msl_runtime import contract as C
    from msl_runtime.grid import GridMap
    from msl_runtime.msgconv import grid_to_msg, set_pose

    got: list[PoseWithCovarianceStamped] = []
    ros.create_subscription(PoseWithCovarianceStamped, "/agent_0/pose", got.append,
                            _qos(C.POSE.qos))
    pub_b = ros.create_publisher(BeaconRanges, "/agent_0/beacons", _qos(C.BEACONS.qos))
    pub_i = ros.create_publisher(PoseWithCovarianceStamped, "/agent_0/initialpose",
                                 _qos(C.INITIAL_POSE.qos))
    pub_map = ros.create_publisher(OccupancyGrid, "/map", _qos(C.MAP.qos))
    loc = launch(["localization-node", "--ros-args", "-p", "robots:=[agent_0]",
                  "-p", "odom_wait:=0.0"], name="localization")
    # every wait is asserted and generous: on a loaded machine each step may take seconds
    assert spin_until(ros, lambda: pub_i.get_subscription_count() > 0
                      and pub_b.get_subscription_count() > 0, timeout=90), loc.output()
    pub_map.publish(grid_to_msg(GridMap(np.zeros((8, 10), dtype=bool), 1.0)))
    assert spin_until(ros, lambda: "filters (re)started" in loc.output(), timeout=60), \
        loc.output()
    ip = PoseWithCovarianceStamped()
    ip.header.frame_id = "map"
    set_pose(ip.pose.pose, 2.0, 6.0, 1.0)  # zero covariance: the node's default applies
    pub_i.publish(ip)
    assert spin_until(ros, lambda: "re-initialised" in loc.output(), timeout=60), loc.output()
    # with beacon readings that carry almost no information (huge std), the
    # estimate stays where initialpose put it
    m = _beacons(_ranges(2.0, 6.0), 1.0)
    m.std = [50.0] * 4
    pub_b.publish(m)
    assert spin_until(ros, lambda: bool(got), timeout=60), loc.output()
    p = got[-1].pose
    assert math.dist((p.pose.position.x, p.pose.position.y), (2.0, 6.0)) < 0.5
    assert 0.05 < p.covariance[0] < 1.0  # ~ the default 0.25 m² (plus motion noise)
    time.sleep(0.1)
