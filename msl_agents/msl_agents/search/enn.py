"""The evolved search agents as a :class:`~msl_agents.search.base.SearchStrategy`.

Each served robot's command comes from its own network inputs only (its
readings, its pose estimate, its coverage copy, the known map and the
reported/confirmed sources: :mod:`msl_agents.enn.inputs`), so a team of
``EnnStrategy`` robots cooperates only through the shared coverage map
(oblivious cooperation, §5.2, §7.2).

One instance can run P different policies at once (training: every member of
the population on copies of one world): world ``w`` uses policy
``w // (W / P)``. The node and the benchmark use one policy (P = 1).

A network's command is a fixed function of its inputs, so a robot whose move
is impossible (pressed against a wall, a parked robot in the way) would ask
for it forever; :class:`msl_agents.search.escape.StallEscape` (on by default,
``escape=None`` turns it off, as training does) takes over for a short random
run when a robot's own estimate stops following its commands.

Where a robot's own ray fan sees a significant gradient that does not point
at a known source, a climbing reflex (:class:`msl_agents.search.gradient.Climber`,
on by default, ``homing=False`` turns it off, as training does) climbs it at
thrust 1 instead of the network: on generated worlds the evolved robots
covered more of the map than frontier explorers but passed sources by (see
docs/agents.md "The homing reflex").
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from msl_agents.enn.inputs import FeatureExtractor, InputSpec
from msl_agents.enn.net import Arch, forward, outputs_to_command
from msl_agents.enn.policy import Policy, load_policy
from msl_agents.search.base import SearchEnv, SearchObs, SearchStrategy
from msl_agents.search.escape import EscapeConfig, StallEscape
from msl_agents.search.gradient import Climber
from msl_agents.search.maps import MapStack

__all__ = ["EnnStrategy"]

#: The stall reflex of the node and the benchmark.
DEFAULT_ESCAPE = EscapeConfig()
#: s after a robot's escape from a stall in which its homing reflex stays off (robots that
#: climb one plume can jam a corridor, e.g. behind the parked MDP agent)
HOMING_HOLD_S = 15.0


class EnnStrategy(SearchStrategy):
    """Drives robots with evolved networks.

    Args:
        policy: a :class:`~msl_agents.enn.policy.Policy` (or None: the shipped one).
        weights: optional ``(P, D)`` weights that replace the policy's (training);
            the policy then only gives the architecture and input spec.
        frontier_period: ticks between frontier-field updates (see inputs).
        escape: the stall reflex's settings (default on), or None for the bare
            networks (training, and the thesis's agents).
        homing: the climbing reflex (default on; False for the bare networks, as
            training does): where the robot's own ray fan sees a significant
            gradient that does not point at a known source, the robot climbs it at
            thrust 1 (:class:`msl_agents.search.gradient.Climber`, the frontier
            strategy's homing) instead of following the network's command.
    """

    name: ClassVar[str] = "enn"
    team_coupled: ClassVar[bool] = False

    def __init__(
        self,
        policy: Policy | None = None,
        weights: np.ndarray | None = None,
        frontier_period: int = 10,
        escape: EscapeConfig | None = DEFAULT_ESCAPE,
        homing: bool = True,
    ) -> None:
        self.policy = policy if policy is not None else load_policy()
        self.arch: Arch = self.policy.arch
        self.spec: InputSpec = self.policy.spec
        w = self.policy.weights if weights is None else weights
        w = np.asarray(w, dtype=float)
        self.weights = w[None] if w.ndim == 1 else w  # (P, D)
        if self.weights.shape[1] != self.arch.n_params:
            raise ValueError(f"weights need {self.arch.n_params} columns, got {self.weights.shape}")
        self.frontier_period = int(frontier_period)
        self.env: SearchEnv | None = None
        self.features: FeatureExtractor | None = None
        self.escape = StallEscape(escape) if escape is not None else None
        self.homing = bool(homing)
        #: the climbing reflex uses the ray-fan gradient (``SearchObs.gradient``)
        self.uses_gradient = self.homing
        self.climber: Climber | None = None

    def reset(self, env: SearchEnv, rng: np.random.Generator) -> None:
        """Start a mission (the policy is deterministic; ``rng`` seeds the stall
        reflex's escape headings)."""
        p = self.weights.shape[0]
        if env.n_worlds % p:
            raise ValueError(f"{env.n_worlds} worlds cannot be split among {p} policies")
        self.env = env
        maps = MapStack.from_env(env)
        multi = not maps.single  # per-world maps: the padded stack (MapStack)
        self.features = FeatureExtractor(
            self.spec,
            maps.free if multi else maps.maps[0].free_mask,
            maps.resolution,
            env.rays.angles,
            env.rays.length,
            env.rays.noise_std,
            env.limits.thrust2 * env.limits.dt,
            env.limits.dt,
            origin=maps.origin,
            frontier_period=self.frontier_period,
            world_map=maps.world_map if multi else None,
            shapes=maps.shapes if multi else None,
        )
        if self.escape is not None:
            self.escape.reset(env, rng)
        self.climber = Climber(env) if self.homing else None
        #: ticks left in which a robot that just escaped a stall does not climb
        self._no_climb = np.zeros((env.n_worlds, env.n_robots), dtype=np.int64)
        self._escapes = np.zeros((env.n_worlds, env.n_robots), dtype=np.int64)
        self._hold_ticks = max(1, round(HOMING_HOLD_S / env.limits.dt))

    def inputs(self, obs: SearchObs) -> np.ndarray:
        """The network inputs ``(W, R, F)`` of this tick."""
        assert self.features is not None, "call reset() first"
        return self.features(obs.t, obs.pose, obs.rays, obs.ray_obstacle, obs.center,
                             obs.coverage, obs.known_sources)

    def act(self, obs: SearchObs) -> np.ndarray:
        """(W, R, 2) commands (v m/s, ω rad/s); 0 for inactive robots."""
        assert self.env is not None, "call reset() first"
        x = self.inputs(obs)
        w, r, f = x.shape
        p = self.weights.shape[0]
        out = forward(self.arch, self.weights, x.reshape(p, w // p, r, f)).reshape(w, r, -1)
        lim = self.env.limits
        cmd = outputs_to_command(out, lim.thrust1, lim.thrust2, lim.max_omega,
                                 self.policy.output_mapping)
        if self.climber is not None:
            climb, heading = self.climber.heading(obs)
            if self.escape is not None:  # a climb that ended in a stall: the network drives
                climb &= self._no_climb == 0
            if np.count_nonzero(climb):
                cmd = np.where(climb[..., None], self.climber.command(obs, climb, heading), cmd)
        if self.escape is not None:
            cmd = self.escape.filter(obs.pose, obs.active, cmd)
            if self.climber is not None:
                new = self.escape.escapes > self._escapes
                self._escapes = self.escape.escapes.copy()
                self._no_climb = np.where(new, self._hold_ticks,
                                          np.maximum(self._no_climb - obs.active, 0))
        return np.where(obs.active[..., None], cmd, 0.0)
