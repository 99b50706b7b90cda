"""The MDP agent checks each report with its own gradient sensor (msl_planner.verify),
on the simulator's field (agent_sim: BatchSim in lockstep, no ROS)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from agent_sim import box_scenario, nearest_source, run_agent

from msl_planner.agent_core import AgentConfig, Target
from msl_planner.targets import Outcome
from msl_planner.verify import GradientSample, Look, VerdictKind, VerifyParams, fit_quadratic, judge

ROOM = "\n".join(["#" * 22] + ["#" + "." * 20 + "#"] * 14 + ["#" * 22])


def _src(x: float, y: float, profile: str = "gaussian", spread: float = 2.5,
         intensity: float = 1.0) -> dict:
    return {"x": x, "y": y, "intensity": intensity, "profile": profile, "spread": spread}


def test_quadratic_fit_recovers_the_peak_of_a_noiseless_paraboloid() -> None:
    rng = np.random.default_rng(0)
    pts = rng.uniform(-1.5, 1.5, (60, 2)) + np.array([4.0, 3.0])
    peak = np.array([4.3, 2.8])
    d = pts - peak
    vals = 1.0 - 0.2 * d[:, 0] ** 2 - 0.1 * d[:, 1] ** 2 + 0.05 * d[:, 0] * d[:, 1]
    fit = fit_quadratic(pts, vals, np.array([4.0, 3.0]))
    assert fit is not None and fit.peak is not None
    np.testing.assert_allclose(fit.peak, peak, atol=1e-9)
    assert fit.peak_value == pytest.approx(1.0)
    assert fit_quadratic(pts[:5], vals[:5], np.array([4.0, 3.0])) is None  # too few


def _look_at(x: float, y: float, field, noise: float = 0.0, seed: int = 0) -> Look:
    """A look turning in place at (x, y) over a field function of (N, 2) points."""
    rng = np.random.default_rng(seed)
    look = Look()
    angles = np.radians([-90.0, -45.0, 0.0, 45.0, 90.0])
    for k in range(20):
        yaw = 0.1 * k
        ends = np.stack([x + 1.5 * np.cos(yaw + angles), y + 1.5 * np.sin(yaw + angles)], 1)
        vals = field(np.vstack([[x, y], ends])) + noise * rng.standard_normal(6)
        look.add(x, y, yaw, GradientSample(float(vals[0]), vals[1:], angles, 1.5, noise))
    return look


def _gauss(cx: float, cy: float, s: float = 2.0, amp: float = 1.0):
    return lambda p: amp * np.exp(-((p[:, 0] - cx) ** 2 + (p[:, 1] - cy) ** 2) / (2 * s * s))


P = VerifyParams()


def test_judge_confirms_at_a_peak_near_the_look_and_refines_towards_a_far_one() -> None:
    near = judge(_look_at(5.0, 5.0, _gauss(5.3, 5.1)).fit(), (5.0, 5.0), 0.9, 0.01, 1, [], P)
    assert near.kind is VerdictKind.CONFIRM
    assert math.dist((near.x, near.y), (5.3, 5.1)) < 0.05
    far = judge(_look_at(5.0, 5.0, _gauss(7.5, 5.0)).fit(), (5.0, 5.0), 0.5, 0.01, 1, [], P)
    assert far.kind is VerdictKind.REFINE and far.x > 5.5  # towards the peak
    last = judge(_look_at(5.0, 5.0, _gauss(7.5, 5.0)).fit(), (5.0, 5.0), 0.5, 0.01,
                 P.max_looks, [], P)
    assert last.kind is VerdictKind.REJECT and "no peak found" in last.reason


def test_judge_rejects_a_weak_field_a_far_peak_and_a_confirmed_source() -> None:
    flat = judge(_look_at(5.0, 5.0, lambda p: np.zeros(len(p)), noise=0.01).fit(),
                 (5.0, 5.0), 0.8, 0.01, 1, [], P)
    assert flat.kind is VerdictKind.REJECT and flat.reason.startswith("field too weak")
    # the field rises towards a source 5 m away: beyond the search radius of the report
    away = judge(_look_at(7.0, 5.0, _gauss(10.0, 5.0, s=3.0)).fit(), (5.0, 5.0), 0.3, 0.01,
                 1, [], P)
    assert away.kind is VerdictKind.REJECT and "no peak within 3.0 m" in away.reason
    # an attenuated source confirmed before still has its peak: not a new source
    old = judge(_look_at(5.0, 5.0, _gauss(5.2, 5.0, amp=0.1)).fit(), (5.0, 5.0), 0.1, 0.01,
                1, [(5.1, 5.1)], P)
    assert old.kind is VerdictKind.REJECT and "is the source confirmed at" in old.reason


@pytest.mark.parametrize(("profile", "spread"), [("gaussian", 2.5), ("exponential", 2.0),
                                                 ("inverse_square", 2.5), ("geodesic", 3.0)])
def test_report_two_metres_off_is_confirmed_at_the_true_source(profile: str,
                                                               spread: float) -> None:
    scn = box_scenario(ROOM, [_src(14.3, 8.4, profile, spread)], (4.5, 4.5, 0.0))
    rep = Target(12.6, 7.3, "agent_0", 3, 0.7, 0.6, 0.0)  # 2.0 m off
    run = run_agent(scn, [rep], ticks=3000, until_decisions=1)
    assert run.outcomes() == [("agent_0", 3, Outcome.CONFIRMED)]
    d = run.decisions[0]
    assert nearest_source(scn, d.x, d.y)[1] < 0.4
    assert run.attenuated == [0]  # the simulator attenuated the true source


def test_report_where_there_is_no_source_is_rejected_with_the_reason() -> None:
    scn = box_scenario(ROOM, [_src(17.5, 11.5)], (4.5, 4.5, 0.0))
    run = run_agent(scn, [Target(6.5, 9.5, "agent_1", 0, 0.5, 0.7, 0.0)], ticks=2000,
                    until_decisions=1)
    assert run.outcomes() == [("agent_1", 0, Outcome.REJECTED)]
    assert run.decisions[0].reason.startswith("field too weak")
    assert run.attenuated == []


def test_report_beside_a_confirmed_attenuated_source_is_rejected() -> None:
    scn = box_scenario(ROOM, [_src(10.5, 7.5, spread=2.0)], (4.5, 4.5, 0.0))
    reports = [Target(10.3, 7.4, "agent_0", 0, 0.5, 0.95, 0.0),
               Target(11.9, 8.2, "agent_1", 0, 0.5, 0.08, 1.0)]  # 1.6 m away, made later
    run = run_agent(scn, reports, ticks=4000, until_decisions=2)
    assert run.outcomes() == [("agent_0", 0, Outcome.CONFIRMED),
                              ("agent_1", 0, Outcome.REJECTED)]
    assert "is the source confirmed at" in run.decisions[1].reason


def test_two_sources_are_confirmed_and_a_noise_report_rejected_with_sensor_noise() -> None:
    scn = box_scenario(ROOM, [_src(5.5, 11.5, "exponential", 2.0, 0.7),
                              _src(16.5, 4.5, "inverse_square", 2.5, 0.9)],
                       (10.5, 7.5, 0.0), noise=0.02)
    reports = [Target(16.0, 5.5, "agent_0", 0, 0.5, 0.8, 0.0),
               Target(10.5, 12.5, "agent_1", 0, 0.5, 0.12, 0.5),  # weak flank, no peak
               Target(5.0, 11.0, "agent_1", 1, 0.5, 0.6, 1.0)]
    run = run_agent(scn, reports, ticks=6000, until_decisions=3, seed=3)
    assert run.outcomes() == [("agent_0", 0, Outcome.CONFIRMED),
                              ("agent_1", 0, Outcome.REJECTED),
                              ("agent_1", 1, Outcome.CONFIRMED)]
    assert sorted(run.attenuated) == [0, 1]


def test_without_verify_the_agent_confirms_at_the_report_on_arrival() -> None:
    scn = box_scenario(ROOM, [_src(17.5, 11.5)], (4.5, 4.5, 0.0))
    cfg = AgentConfig(verify=False)
    run = run_agent(scn, [Target(6.5, 9.5, "agent_1", 0, 0.5, 0.7, 0.0)], cfg, ticks=2000,
                    until_decisions=1)
    assert run.outcomes() == [("agent_1", 0, Outcome.CONFIRMED)]
    assert (run.decisions[0].x, run.decisions[0].y) == (6.5, 9.5)
    assert run.attenuated == [-1]  # a false confirmation
