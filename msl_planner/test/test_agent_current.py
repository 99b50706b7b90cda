"""The MDP agent in a current: drift estimate from its own poses and commands, the
crab-angle steering, and a target upstream of a strong current (agent_sim, no ROS)."""

from __future__ import annotations

import math

import pytest
from agent_sim import box_scenario, run_agent

from msl_planner.agent_core import AgentConfig, Target
from msl_planner.drift import DriftEstimator, twist_with_current
from msl_planner.targets import Outcome

DT = 0.1


def _drive(est: DriftEstimator, current: tuple[float, float], ticks: int,
           v: float = 0.4, w: float = 0.05, t0: float = 0.0) -> tuple[float, float, float]:
    """Move a pose ``ticks`` ticks as BatchSim does (turn, then (v·heading + current)·dt)."""
    x, y, yaw = 1.0, 2.0, 0.3
    for k in range(ticks):
        est.observe(t0 + k * DT, x, y, yaw)
        est.commanded(v, w)
        yaw += w * DT
        x += (v * math.cos(yaw) + current[0]) * DT
        y += (v * math.sin(yaw) + current[1]) * DT
    return x, y, yaw


def test_drift_estimate_recovers_a_constant_current_exactly() -> None:
    est = DriftEstimator(DT, tau=2.0)
    _drive(est, (-0.3, 0.12), 200)
    assert est.vx == pytest.approx(-0.3, abs=1e-9) and est.vy == pytest.approx(0.12, abs=1e-9)
    assert est.speed == pytest.approx(math.hypot(0.3, 0.12), abs=1e-9)


def test_still_water_gives_zero_drift_even_with_aborted_moves() -> None:
    est = DriftEstimator(DT, tau=2.0)
    x, y, yaw = _drive(est, (0.0, 0.0), 50)
    for k in range(50, 80):  # pushing against a wall: commanded, but the pose stays
        est.observe(k * DT, x, y, yaw)
        est.commanded(0.5, 0.0)
    assert est.speed < 1e-9


def test_pose_gaps_and_estimate_jumps_are_not_counted_as_current() -> None:
    est = DriftEstimator(DT, tau=2.0, max_sample=1.5)
    est.observe(0.0, 0.0, 0.0, 0.0)
    est.commanded(0.0, 0.0)
    est.observe(0.5, 1.0, 0.0, 0.0)  # five ticks later: the interval's commands are unknown
    assert est.samples == 0
    est.commanded(0.0, 0.0)
    est.observe(0.6, 3.0, 0.0, 0.0)  # 2 m in one tick: a particle filter jumping modes
    assert est.samples == 0 and est.speed == 0.0


def test_crab_angle_makes_the_ground_velocity_point_at_the_waypoint() -> None:
    cfg = AgentConfig(thrust1=0.5)
    current = (0.0, -0.3)  # across the way to the waypoint (east)
    x, y, yaw = 0.0, 0.0, 0.0
    for _ in range(400):  # steer, then move as BatchSim does
        v, w = twist_with_current((x, y, yaw), (50.0, 0.0), current, cfg.thrust1, cfg.thrust2,
                                  cfg.heading_gain, cfg.max_turn_rate, cfg.turn_in_place, DT)
        yaw += w * DT
        x += (v * math.cos(yaw) + current[0]) * DT
        y += (v * math.sin(yaw) + current[1]) * DT
    assert yaw > 0.3  # heading into the current
    assert abs(y) < 0.3 and x > 15.0  # and still on the line to the waypoint


def test_no_current_steers_straight_at_the_waypoint() -> None:
    cfg = AgentConfig(thrust1=0.5)
    v, w = twist_with_current((0.0, 0.0, 0.0), (5.0, 0.0), (0.0, 0.0), 0.5, 1.5,
                              cfg.heading_gain, cfg.max_turn_rate, cfg.turn_in_place, DT)
    assert v == pytest.approx(0.5) and w == pytest.approx(0.0)


CHANNEL = "\n".join(["#" * 32] + ["#" + "." * 30 + "#"] * 6 + ["#" * 32])
UPSTREAM = [{"x": 26.5, "y": 3.5, "intensity": 1.0, "profile": "gaussian", "spread": 2.0}]


@pytest.mark.parametrize(("compensate", "outcome"), [(True, Outcome.CONFIRMED),
                                                     (False, Outcome.UNREACHABLE)])
def test_target_upstream_of_a_strong_current(compensate: bool, outcome: Outcome) -> None:
    # the current (1.5 × thrust 1 at high tide) flows west; the source is 22 m east
    scn = box_scenario(CHANNEL, UPSTREAM, (4.5, 3.5, 0.0),
                       current={"direction_deg": 180.0, "tide": "high"})
    cfg = AgentConfig(thrust1=scn.robots.thrust1, turn_step=scn.robots.turn_step, dt=scn.mission.dt,
                      confirm_radius=scn.mission.confirm_radius, current_compensation=compensate)
    run = run_agent(scn, [Target(26.5, 3.5, "agent_0", 0, 0.5, 0.9, 0.0)], cfg, ticks=8000,
                    until_decisions=1)
    assert run.outcomes() == [("agent_0", 0, outcome)]
    if compensate:
        assert any(key == "current" for _, key, _ in run.events)
        assert run.core.drift.vx == pytest.approx(-1.5 * scn.robots.thrust1, rel=0.05)
