"""The MDP agent's core on the simulator's world model, without ROS (a test helper).

:func:`run_agent` steps :class:`msl_sim.batch.BatchSim` in lockstep with one
:class:`msl_planner.agent_core.MdpAgentCore` driving the scenario's last robot
(the MDP agent; other robots stand still, and the agent gets their poses as
peers): the agent gets its own gradient reading of each tick, reports are handed
in at their stamps (they take effect ``REPORT_LAG_S`` later, as in the ROS
graph), and confirmations attenuate their source ``CONFIRM_LAG_S`` after their
stamp, as the simulator node does. The agent
may plan on a different map than the world's (a blockage it does not know about).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from msl_planner.agent_core import AgentConfig, Decision, MdpAgentCore, Target
from msl_planner.targets import Outcome
from msl_planner.verify import GradientSample
from msl_runtime.contract import CONFIRM_LAG_S
from msl_runtime.grid import GridMap
from msl_sim.batch import BatchSim
from msl_sim.scenario import parse_scenario
from msl_sim.world import World


def box_scenario(map_text: str, sources: list[dict[str, Any]], start: tuple[float, float, float],
                 noise: float = 0.01, dt: float = 0.1, search_agents: int = 0,
                 starts: list[list[float]] | None = None,
                 current: dict[str, Any] | None = None) -> Any:
    """A scenario on an ASCII map ('#' obstacle, first line north) with the MDP agent;
    ``current``: the scenario's ``current`` section (direction_deg, tide)."""
    robots: dict[str, Any] = {"search_agents": search_agents, "mdp_agent": True}
    if starts is not None:
        robots["starts"] = starts
    else:
        robots["start"] = list(start)
    d: dict[str, Any] = {
        "name": "agent_sim", "seed": 1,
        "world": {"resolution": 1.0, "map": map_text},
        "sources": sources, "robots": robots,
        "sensors": {"noise_std": noise}, "mission": {"dt": dt, "max_time": 1000.0}}
    if current is not None:
        d["current"] = current
    return parse_scenario(d)


@dataclass
class AgentRun:
    """What happened in :func:`run_agent`."""

    decisions: list[Decision] = field(default_factory=list)
    decided_at: list[float] = field(default_factory=list)  # s, stamp of each decision
    attenuated: list[int] = field(default_factory=list)  # source index per confirmation (-1)
    trajectory: np.ndarray | None = None  # (T, 2) true positions of the agent
    events: list[tuple[float, str, str]] = field(default_factory=list)  # (t, key, text)
    core: MdpAgentCore | None = None

    def outcomes(self) -> list[tuple[str, int, Outcome]]:
        """(report_robot, report_id, outcome) per decision."""
        return [(d.target.report_robot, d.target.report_id, d.outcome) for d in self.decisions]


def run_agent(scn: Any, reports: list[Target], cfg: AgentConfig | None = None,
              ticks: int = 3000, agent_map: GridMap | None = None, seed: int = 0,
              pose_bias: tuple[float, float] = (0.0, 0.0),
              until_decisions: int | None = None) -> AgentRun:
    """Run the agent (see the module docstring).

    Args:
        scn: a scenario whose last robot is the MDP agent.
        reports: handed to the agent at their stamps (``received_s``).
        cfg: agent parameters (default: the scenario's limits and confirm radius).
        ticks: ticks to run at most.
        agent_map: the map the agent plans on (default: the world's).
        seed: the simulator's Generator seed (sensor and odometry noise).
        pose_bias: m, a constant error of the agent's pose estimate (localization error).
        until_decisions: stop once this many decisions were made.
    """
    world = World(scn)
    sim = BatchSim(world, 1, None, np.random.default_rng(seed))
    m = scn.mission
    cfg = cfg or AgentConfig(confirm_radius=m.confirm_radius, thrust1=scn.robots.thrust1,
                             turn_step=scn.robots.turn_step, dt=m.dt)
    core = MdpAgentCore(cfg)
    core.set_map(agent_map or world.grid_map)
    pending = sorted(reports, key=lambda r: r.received_s)
    run = AgentRun(core=core)
    confirms: list[tuple[float, float, float]] = []  # (stamp, x, y) not applied yet
    r = sim.n_robots - 1
    traj = []
    for k in range(ticks):
        t = k * m.dt
        while confirms and confirms[0][0] + CONFIRM_LAG_S <= t + 1e-9:
            _, cx, cy = confirms.pop(0)
            run.attenuated.append(sim.confirm(0, np.array([cx, cy])))
        g = sim.sense_gradient()
        reading = GradientSample(float(g.center[0, r]), g.concentration[0, r].copy(),
                                 world.ray_angles, world.ray_length, scn.sensors.noise_std)
        while pending and pending[0].received_s <= t + 1e-9:
            core.receive_report(pending.pop(0))
        for i in range(r):  # the other robots' poses (the node's /<peer>/pose)
            core.set_peer(sim.robot_names[i], t, float(sim.pose[0, i, 0]),
                          float(sim.pose[0, i, 1]))
        x, y, yaw = (float(v) for v in sim.pose[0, r])
        out = core.step(x + pose_bias[0], y + pose_bias[1], yaw, t, reading)
        run.events += [(t, key, text) for _, key, text in out.events]
        for d in out.decisions:
            run.decisions.append(d)
            run.decided_at.append(t)
            if d.outcome is Outcome.CONFIRMED:
                confirms.append((t, d.x, d.y))
        cmd = np.zeros((sim.n_robots, 2))
        cmd[r] = (out.v, out.w)
        sim.step(cmd)
        traj.append(sim.pose[0, r, :2].copy())
        if until_decisions is not None and len(run.decisions) >= until_decisions \
                and not confirms:
            break
    run.trajectory = np.asarray(traj)
    return run


def nearest_source(scn: Any, x: float, y: float) -> tuple[int, float]:
    """(index, distance m) of the true source nearest to (x, y)."""
    d = [math.hypot(s.x - x, s.y - y) for s in scn.sources]
    i = int(np.argmin(d))
    return i, float(d[i])
