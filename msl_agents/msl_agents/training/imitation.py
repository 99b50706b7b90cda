"""Seeding the ENN population by imitation of a frontier-following controller.

Evolution from random weights does not find a network that follows the
shortest path to the nearest unvisited cell through doorways and 1-cell
corridors within the training budget (docs/agents.md). So part of the
initial NSGA-II population is seeded with weights fitted to a simple
hand-written controller, :func:`teacher_outputs`, that is written in the
``frontier`` spec's own inputs (so the network can represent it):

* climb: when the strongest sample reads above ``climb_level`` (log scale,
  about 5 noise std) and some ray rises by more than ``climb_rise`` over the
  centre (``diff`` inputs, about 1.5 noise std of the difference), and no known
  source is close: turn towards the ray that rises most;
* else follow the frontier bearing (inputs 16–17: the first step of the
  shortest grid path to the nearest unvisited cell); with no frontier in range,
  head for an unvisited coverage look-ahead cell, away from walls;
* yaw ``u = clip(2·bearing, −1, 1)`` (full lock beyond 0.5 rad), thrust 2
  only when roughly on course (|bearing| < 0.3 rad), not climbing and not at
  the frontier, else thrust 1; with the ``turn_slowdown`` output mapping a
  full-lock turn is nearly on the spot;
* blocked (progress input at −1: no motion at all, e.g. pinned by another
  robot, which the inputs do not show): thrust 2 and half lock.

The fit (:func:`fit_weights`): least squares between the network's outputs
and the teacher's on recorded inputs, by bounded L-BFGS-B (weights stay in
[−bound, bound]); recorded with the teacher driving, then ``dagger`` rounds
with the fitted network driving and the teacher labelling the states it
visits (DAgger, Ross, Gordon & Bagnell 2011), on training-stream worlds only.
(Adding copies of the samples with the progress input at −1, so that the rare
escape is fitted too, made the fit worse: 10/60 shipped missions for the fit
alone; not used.)
:func:`imitation_population` returns the fitted weights plus perturbed
copies as NSGA-II's initial points; evolution then works on the two
objectives as usual.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from msl_agents.enn.net import Arch, forward, outputs_to_command, sigmoid
from msl_agents.enn.policy import Policy
from msl_agents.search.base import SearchObs
from msl_agents.search.enn import EnnStrategy

__all__ = ["ImitationStrategy", "fit_weights", "imitation_population", "teacher_outputs"]

#: ray angles of the frontier spec's inputs 0–4 and 6–15 (rad, relative to the heading)
RAY_ANGLES = np.array([-np.pi / 2, -np.pi / 4, 0.0, np.pi / 4, np.pi / 2])


def teacher_outputs(x: np.ndarray, climb_level: float = 0.15, climb_rise: float = 0.3,
                    gain: float = 2.0) -> np.ndarray:
    """The teacher's outputs ``(..., 2)`` in (0, 1) for ``frontier`` inputs ``(..., 22)``."""
    rays, s0, diff, cov = x[..., 0:5], x[..., 5], x[..., 6:11], x[..., 11:16]
    fs, fc, fd, close, side, prog = (x[..., 16 + i] for i in range(6))
    has = (np.abs(fs) + np.abs(fc)) > 0
    b_front = np.arctan2(fs, fc)
    top = np.max(rays, axis=-1)
    rise = np.max(diff, axis=-1)
    k = np.argmax(np.where(rays < 0, -9.0, diff), axis=-1)
    climb = ((top > climb_level) | (s0 > climb_level)) & (close < 0.35) & (rise > climb_rise)
    b = np.where(climb, RAY_ANGLES[k], np.where(has, b_front, 0.0))
    away = ~climb & (close > 0.35)
    b = np.where(away & ~has, -np.sign(side), b)
    u = np.clip(gain * b, -1.0, 1.0)
    score = np.where(cov > 0, 1.0, np.where(cov < 0, -1.0, 0.0)) - 0.01 * np.abs(RAY_ANGLES)
    b_free = np.where(np.max(score, axis=-1) > -0.5, RAY_ANGLES[np.argmax(score, axis=-1)],
                      np.pi / 2)
    u = np.where(~climb & ~has & ~away, np.clip(gain * b_free, -1.0, 1.0), u)
    stuck = prog < -0.97
    u = np.where(stuck, 0.5, u)
    fast = ((np.abs(b) < 0.3) & ~climb & (fd > -0.6)) | stuck
    return np.stack([np.where(fast, 0.9, 0.1), 0.5 + 0.48 * u], axis=-1)


class ImitationStrategy(EnnStrategy):
    """Records (inputs, teacher outputs) of every active robot while the teacher
    (``network=False``) or the policy's network (``network=True``) drives."""

    name: ClassVar[str] = "enn_imitation"

    def __init__(self, policy: Policy, network: bool = False) -> None:
        super().__init__(policy)
        self.network = network
        self.x: list[np.ndarray] = []
        self.y: list[np.ndarray] = []

    def act(self, obs: SearchObs) -> np.ndarray:
        """Commands of the driver; the teacher's outputs are recorded."""
        assert self.env is not None, "call reset() first"
        x = self.inputs(obs)
        teach = teacher_outputs(x)
        self.x.append(x[obs.active])
        self.y.append(teach[obs.active])
        out = forward(self.arch, self.weights[0], x) if self.network else teach
        lim = self.env.limits
        cmd = outputs_to_command(out, lim.thrust1, lim.thrust2, lim.max_omega,
                                 self.policy.output_mapping)
        return np.where(obs.active[..., None], cmd, 0.0)


def _loss_grad(w: np.ndarray, arch: Arch, x: np.ndarray, y: np.ndarray,
               scale: np.ndarray) -> tuple[float, np.ndarray]:
    w1, b1, w2, b2 = (a[0] for a in arch.unpack(w[None]))
    h = sigmoid(x @ w1 + b1)
    o = sigmoid(h @ w2 + b2)
    e = o - y
    n = x.shape[0]
    loss = 0.5 * float(np.sum(scale * e * e)) / n
    do = scale * e * o * (1.0 - o) / n
    dh = (do @ w2.T) * h * (1.0 - h)
    g = np.concatenate([(x.T @ dh).ravel(), dh.sum(0), (h.T @ do).ravel(), do.sum(0)])
    return loss, g


def fit_weights(arch: Arch, x: np.ndarray, y: np.ndarray, w0: np.ndarray,
                iters: int = 400) -> tuple[np.ndarray, float]:
    """Weights ``(D,)`` in [−bound, bound] minimising the mean squared output error
    (yaw weighted twice the thrust) on inputs ``x`` (N, F), targets ``y`` (N, 2); and the loss."""
    from scipy.optimize import minimize

    scale = np.array([0.5, 1.0])
    b = arch.bound
    res = minimize(_loss_grad, np.clip(w0, -b, b), args=(arch, x, y, scale), jac=True,
                   method="L-BFGS-B", bounds=[(-b, b)] * arch.n_params,
                   options={"maxiter": int(iters)})
    return np.asarray(res.x, dtype=float), float(res.fun)


def imitation_population(policy: Policy, worlds: list, episode_s: float, n_points: int,
                         rng: np.random.Generator, dagger: int = 2,
                         sigma: float = 0.05) -> tuple[np.ndarray, dict[str, float]]:
    """Initial points ``(n_points, D)``: the imitation fit and perturbed copies.

    Args:
        policy: gives the architecture, input spec (``frontier``) and output mapping.
        worlds: :class:`msl_sim.world.World` s to record on (training stream only).
        episode_s: s, cap on each recording episode (the world's max_time if smaller).
        n_points: rows returned (row 0 the fit itself, the others the fit plus
            N(0, ``sigma``²) noise, clipped to the bounds).
        rng: the run's Generator (start weights, perturbations, episode seeds).
        dagger: rounds with the fitted network driving.
    Returns:
        the points and a small dict of fit statistics (samples, loss).
    """
    from msl_agents.search.detector import DetectorConfig, PeakFitDetector
    from msl_agents.training.rollout import run_teams

    if policy.spec.name != "frontier":
        raise ValueError("imitation seeding needs the 'frontier' input spec")
    arch = policy.arch
    xs: list[np.ndarray] = []
    ys: list[np.ndarray] = []
    w = rng.uniform(-0.3, 0.3, arch.n_params)
    loss = float("nan")
    for rnd in range(dagger + 1):
        pol = Policy(arch, policy.spec, w, output_mapping=policy.output_mapping)
        for world in worlds:
            strat = ImitationStrategy(pol, network=rnd > 0)
            n_ticks = round(min(episode_s, world.scenario.mission.max_time) / world.dt)
            run_teams(world, strat, PeakFitDetector(DetectorConfig()), 1,
                      world.scenario.robots.search_agents, n_ticks,
                      np.random.default_rng(rng.integers(2**32)), stop_when_done=True)
            xs += strat.x
            ys += strat.y
        w, loss = fit_weights(arch, np.concatenate(xs), np.concatenate(ys), w,
                              iters=600 if rnd == 0 else 300)
    b = arch.bound
    pts = np.clip(w + sigma * rng.standard_normal((n_points, arch.n_params)), -b, b)
    pts[0] = w
    return pts, {"samples": float(sum(len(a) for a in xs)), "loss": loss}
