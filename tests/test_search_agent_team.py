"""Three search agents share one coverage map; one is SIGKILLed mid-run.

With the real simulator (lockstep, perfect localization, so an agent's pose
estimate is its true pose and the cells it marks are known to the test):

* the two survivors keep answering every tick and keep publishing /coverage_map;
* nothing the dead agent marked is lost: every map published after the merge lag
  contains the cells the dead agent stood on up to its last publication, including
  cells no survivor came near (so only the dead agent's map can have put them there);
* the survivors' copies converge: once nobody marks anything new, both publish the
  same map, the union of everything published after the kill.

/coverage_map carries no sender, so convergence is read from the maps themselves:
an agent publishes only when its copy changed, so the final union U can appear at
most once per agent; it appears exactly twice if and only if both survivors reached it.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import spin_until
from test_search_agent import Probe, agent_cmd, check_every_tick_answered_once, sim_cmd

pytestmark = [pytest.mark.ros, pytest.mark.slow]

HALL = """\
name: agent_hall
seed: 11
world:
  resolution: 1.0
  map: |
    ################################
    #..............................#
    #..............................#
    #..............................#
    #..............................#
    #..............................#
    #..............................#
    ################################
sources:
  - {x: 15.5, y: 6.5, intensity: 0.2, profile: gaussian, spread: 1.0}
robots:
  search_agents: 3
  mdp_agent: false
  starts: [[3.5, 2.5, 0.0], [3.5, 5.5, 0.0], [27.5, 3.5, 3.14]]  # agent_2 alone at the far end
mission:
  dt: 0.1
  max_time: 200.0
  coverage_goal: 1.0
"""
TICKS = 800
KILL_AT = 80  # ticks answered by agent_2 before it is killed
DT_NS = 100_000_000


def _cells(xy: np.ndarray) -> set[tuple[int, int]]:
    """(row, col) cells of positions (N, 2) m (resolution 1 m, origin 0)."""
    return {(int(np.floor(y)), int(np.floor(x))) for x, y in xy}


def test_survivors_keep_the_dead_agents_map_and_converge(launch, ros, tmp_path):
    from nav_msgs.msg import OccupancyGrid

    from msl_runtime import contract as C
    from msl_runtime.msgconv import msg_to_values
    from msl_runtime.ros_common import qos, stamp_ns

    scenario = tmp_path / "hall.yaml"
    scenario.write_text(HALL)
    robots = ["agent_0", "agent_1", "agent_2"]
    probe = Probe(ros, robots)
    truth: dict[str, list[tuple[int, float, float]]] = {r: [] for r in robots}
    from nav_msgs.msg import Odometry

    for r in robots:
        ros.create_subscription(
            Odometry, C.robot_topic(r, C.GROUND_TRUTH),
            lambda m, r=r: truth[r].append((stamp_ns(m.header.stamp), m.pose.pose.position.x,
                                            m.pose.pose.position.y)),
            qos(C.SENSOR_SUB_RELIABLE))
    maps: list[tuple[int, np.ndarray]] = []
    ros.create_subscription(
        OccupancyGrid, C.COVERAGE_MAP.name,
        lambda m: maps.append((stamp_ns(m.header.stamp), msg_to_values(m).copy())),
        qos(C.QosSpec(C.Reliability.RELIABLE, C.Durability.TRANSIENT_LOCAL, 1000)))
    agents = [launch(agent_cmd(r, 3, "strategy:=frontier", "seed:=2"), name=r) for r in robots]
    assert probe.wait_for_agents(), [a.output()[-2000:] for a in agents]
    out = tmp_path / "run"
    sim = launch(sim_cmd(scenario, out, f"max_ticks:={TICKS}", "wait_subscribers:=1",
                         "lockstep_timeout:=0.2", "lost_after:=3"), name="sim")
    assert spin_until(ros, lambda: len(probe.cmd["agent_2"]) >= KILL_AT
                      or sim.proc.poll() is not None, timeout=240), agents[2].output()[-3000:]
    assert sim.proc.poll() is None, sim.output()[-3000:]
    agents[2].proc.kill()  # SIGKILL: no clean shutdown, its transient-local maps vanish
    agents[2].proc.wait(timeout=30)
    t_kill = max(s for s, _, _ in probe.cmd["agent_2"])
    assert spin_until(ros, lambda: sim.proc.poll() is not None, timeout=300), \
        sim.output()[-3000:]
    spin_until(ros, lambda: False, timeout=1.0)
    rep = json.loads((out / "report.json").read_text())
    assert rep["ticks"] == TICKS and rep["lost_robots"] == ["agent_2"], rep
    for r in ("agent_0", "agent_1"):
        check_every_tick_answered_once(probe, r, TICKS)
        assert agents[robots.index(r)].proc.poll() is None

    lag = round((C.COVERAGE_LAG_S + C.COVERAGE_PERIOD_S) * 1e9)
    after = [(s, m) for s, m in maps if s > t_kill]
    assert any(s > t_kill + 2 * lag for s, _ in after), "survivors stopped publishing"
    # the dead agent's cells: where it stood up to its last publication (>= t_kill - period)
    safe = t_kill - round(C.COVERAGE_PERIOD_S * 1e9) - DT_NS
    dead = _cells(np.array([(x, y) for s, x, y in truth["agent_2"] if s <= safe]))
    check_from = t_kill + lag + 2 * DT_NS
    near = np.array([(x, y) for r in ("agent_0", "agent_1") for s, x, y in truth[r]
                     if s <= check_from + 10 * DT_NS])
    only_dead = {c for c in dead
                 if np.min(np.hypot(near[:, 0] - (c[1] + 0.5), near[:, 1] - (c[0] + 0.5))) > 2.5}
    assert len(only_dead) >= 3, "the test needs cells only the dead agent saw"
    checked = [(s, m) for s, m in after if s >= check_from]
    assert checked
    for s, m in checked:
        lost = [c for c in dead if m[c] != 0]
        assert not lost, f"map stamped {s * 1e-9:.1f} s lost the dead agent's cells {lost}"
    union = after[0][1]
    for _, m in after:
        union = np.maximum(union, m)
    equal = [s for s, m in after if np.array_equal(m, union)]
    last_change = max(s for s, m in after if not np.array_equal(m, union)) if len(equal) < len(
        after) else 0
    assert len(equal) == 2, (f"{len(equal)} maps equal the union (stamps {equal}, last other "
                             f"map {last_change * 1e-9:.1f} s): the survivors did not converge")
