"""Multi-agent Q-learning on grid MDPs (thesis eq. 3.37, §6.3).

Tabular, off-policy Q-learning (Watkins):

    Q(s, a) ← Q(s, a) + α (r + γ max_a' Q(s', a') − Q(s, a))            (eq. 3.37)

with the target's ``max`` term dropped when s' is terminal (standard; the
thesis's text says "α is proportional to the learning rate weighted by γ",
which mixes the two constants up: α is the learning rate, γ the discount,
as in Sutton & Barto eq. 6.8).

§6.3 trains one, four and five agents that share one Q-table in a world whose
door toggles between episodes. The door state is part of the MDP state
(§3.5: "S ... must encapsulate ... the state of the world (open or closed
door)"), so the shared table holds one (S_w, A) block per door state ``w``.
All agents act in the same episode; at each tick every agent picks an
ε-greedy action from the same table and all updates of the tick are applied
together. When k agents update the same state-action pair in one tick, the
pair moves towards the mean of their k targets with step 1 − (1 − α)^k: what
k sequential updates with equal targets give, and stable for any k (summing
the k updates would overshoot once kα > 2). The agents are vectorised: no
Python loop over agents.

The learner only sees sampled transitions; the known model of each world is
used only to score the greedy policy (:func:`greedy_return`,
:func:`evaluate_greedy`) against value iteration, outside the timed learning
steps.

Pure numpy; no rclpy.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from msl_planner.errors import MdpConfigError
from msl_planner.mdp import GridMDP
from msl_planner.value_iteration import ViResult, policy_evaluation, q_values


@dataclass(frozen=True)
class QLearningConfig:
    """Settings of the multi-agent Q-learning experiment.

    Attributes:
        alpha: learning rate α in (0, 1].
        gamma: discount γ in (0, 1] (1: undiscounted, goals are absorbing).
        epsilon: exploration probability of the ε-greedy behaviour policy.
        max_steps: ticks per episode before it is cut off.
        max_episodes: give up after this many episodes.
        q_init: initial Q-value (0 is optimistic with a living cost).
        start: ``"random"`` (each agent starts at a random non-terminal state
            every episode) or ``"fixed"`` (all agents start at the world's start).
        conv_tol: converged when the greedy policy's expected return from the
            start is within ``conv_tol`` reward units (2.0 = two moves' living
            cost) of the optimum J* in every world...
        patience: ... for this many consecutive episodes.
        horizon: steps of the finite-horizon evaluation of the greedy policy.
    """

    alpha: float = 0.2
    gamma: float = 1.0
    epsilon: float = 0.1
    max_steps: int = 400
    max_episodes: int = 5000
    q_init: float = 0.0
    start: str = "random"
    conv_tol: float = 2.0
    patience: int = 10
    horizon: int = 200

    def validate(self) -> None:
        """Raise :class:`MdpConfigError` naming the first bad field."""
        checks = (
            ("alpha", 0.0 < self.alpha <= 1.0, "must be in (0, 1]"),
            ("gamma", 0.0 < self.gamma <= 1.0, "must be in (0, 1]"),
            ("epsilon", 0.0 <= self.epsilon <= 1.0, "must be in [0, 1]"),
            ("max_steps", self.max_steps > 0, "must be > 0"),
            ("max_episodes", self.max_episodes > 0, "must be > 0"),
            ("q_init", np.isfinite(self.q_init), "must be finite"),
            ("start", self.start in ("random", "fixed"), "must be 'random' or 'fixed'"),
            ("conv_tol", self.conv_tol >= 0.0, "must be >= 0"),
            ("patience", self.patience > 0, "must be > 0"),
            ("horizon", self.horizon > 0, "must be > 0"),
        )
        for name, ok, msg in checks:
            if not ok:
                raise MdpConfigError(name, f"{msg}, got {getattr(self, name)!r}")


@dataclass(frozen=True, eq=False)
class EpisodeStats:
    """One episode of all agents.

    Attributes:
        steps: total agent-steps taken (learning updates).
        returns: (N,) undiscounted return of each agent.
        reached_goal: (N,) bool.
    """

    steps: int
    returns: np.ndarray
    reached_goal: np.ndarray


class EpisodeTables:
    """Lookup tables of one world for :func:`q_episode`, with an extra *sink* state.

    An agent that reaches a terminal state is moved to the sink (index S) and
    stays there: the sink's action rewards, terminal reward and Q-values are
    zero, so the agents stay vectorised without masks.
    """

    def __init__(self, mdp: GridMDP) -> None:
        s_count, a_count = mdp.n_states, mdp.n_actions
        self.sink = s_count
        self.n_actions = a_count
        self.succ = np.concatenate([mdp.succ, np.full((mdp.succ.shape[0], 1), s_count)], axis=1)
        self.reward_sa = np.zeros((s_count + 1, a_count))
        self.reward_sa[:s_count] = mdp.action_reward[None, :]
        self.term_reward = np.append(np.where(mdp.terminal, mdp.terminal_reward, 0.0), 0.0)
        self.terminal = np.append(mdp.terminal, False)
        self.goal = np.append(mdp.goal, False)
        cum = np.cumsum(mdp.weights, axis=1)  # (A, D) outcome CDF per action
        cum[:, -1] = np.inf
        self.cum = cum

    def new_table(self, q_init: float) -> np.ndarray:
        """(S + 1, A) Q-table: ``q_init`` for non-terminal states, 0 for terminals and sink."""
        q = np.full((self.sink + 1, self.n_actions), float(q_init))
        q[self.terminal | (np.arange(self.sink + 1) == self.sink)] = 0.0
        return q


def q_episode(
    tables: EpisodeTables,
    q: np.ndarray,
    starts: np.ndarray,
    cfg: QLearningConfig,
    rng: np.random.Generator,
) -> EpisodeStats:
    """Run one episode of ``len(starts)`` agents sharing ``q`` (updated in place).

    Args:
        tables: the world of this episode (:class:`EpisodeTables`); the learner only
            samples its transitions.
        q: (S + 1, A) shared Q-table of this world (last row: the sink, stays 0).
        starts: (N,) start states (non-terminal).
        cfg: learning settings.
        rng: the only randomness (exploration, tie-breaking, transition outcomes).
    """
    n_agents = int(starts.shape[0])
    a_count = tables.n_actions
    succ, reward_sa, term_r = tables.succ, tables.reward_sa, tables.term_reward
    terminal, goal, sink = tables.terminal, tables.goal, tables.sink
    agents = np.arange(n_agents)
    alpha, gamma = cfg.alpha, cfg.gamma
    qf = q.reshape(-1)  # flat view (q is C-contiguous)
    if not np.shares_memory(qf, q):
        raise MdpConfigError("q", "the Q-table must be a C-contiguous array")
    s = np.asarray(starts, dtype=np.int64).copy()
    returns = np.zeros(n_agents)
    reached = np.zeros(n_agents, dtype=bool)
    steps = 0
    block = min(cfg.max_steps, 64)
    t = block
    for _ in range(cfg.max_steps):  # loop over time; the agents are vectorised
        alive = s != sink
        n_alive = int(alive.sum())
        if n_alive == 0:
            break
        steps += n_alive
        if t == block:  # random numbers for a block of ticks
            explore = rng.random((block, n_agents, 1)) < cfg.epsilon
            # ε-greedy in one argmax: tiny noise breaks ties among greedy actions at random,
            # huge noise picks a uniformly random action for exploring agents
            noise = rng.random((block, n_agents, a_count)) * np.where(explore, 1e12, 1e-9)
            u = rng.random((block, n_agents, 1, 1))
            outcome = np.argmax(u < tables.cum[None, None], axis=-1)  # (block, N, A)
            t = 0
        qs = q[s]
        a = np.argmax(qs + noise[t], axis=1)
        s2 = succ[outcome[t, agents, a], s]
        r = reward_sa[s, a] + term_r[s2]
        future = q[s2].max(axis=1)  # 0 for terminal states and the sink
        if gamma != 1.0:
            future *= gamma
        target = r + future
        if n_agents == 1:
            q[s, a] += alpha * (target - qs[agents, a])
        else:
            # k agents on one pair this tick: mean target, step 1 - (1 - α)^k (see module doc)
            key = s * a_count + a
            count = np.bincount(key, minlength=qf.size)[key]
            mean_target = np.bincount(key, weights=target, minlength=qf.size)[key] / count
            old = qf[key]
            qf[key] = old + (1.0 - (1.0 - alpha) ** count) * (mean_target - old)
        returns += r
        reached |= goal[s2]
        s = np.where(terminal[s2], sink, s2)
        t += 1
    return EpisodeStats(steps, returns, reached)


def greedy_return(
    mdp: GridMDP, policy: np.ndarray, start: int, horizon: int, stop_below: float = -np.inf
) -> tuple[float, bool]:
    """Expected ``horizon``-step return from ``start`` of a deterministic ``policy`` under
    the true model, by propagating the state distribution forward.

    Stops early when all probability mass is absorbed (exact), or when even reaching
    the best terminal with all the remaining mass could not lift the return to
    ``stop_below`` (then the returned value is an upper bound and ``exact`` is False).

    Returns:
        (J, exact).
    """
    s_count = mdp.n_states
    w = mdp.weights
    best_terminal = float(max(0.0, mdp.terminal_reward[mdp.terminal].max(initial=0.0)))
    mass = np.zeros(s_count)
    mass[start] = 1.0
    j = 0.0
    if mdp.terminal[start]:
        return float(mdp.terminal_reward[start]), True
    gamma_t = 1.0
    for _ in range(int(horizon)):  # loop over time steps
        idx = np.flatnonzero(mass)
        if idx.size == 0:
            return j, True
        m = mass[idx]
        a = policy[idx]
        j += gamma_t * float(m @ mdp.action_reward[a])
        gamma_t *= mdp.gamma
        new = np.zeros(s_count)
        for d in range(w.shape[1]):  # ≤ 8 outcome directions
            wd = w[a, d] * m
            if wd.any():
                new += np.bincount(mdp.succ[d, idx], weights=wd, minlength=s_count)
        absorbed = mdp.terminal & (new > 0)
        j += gamma_t * float(new[absorbed] @ mdp.terminal_reward[absorbed])
        new[mdp.terminal] = 0.0
        mass = new
        remaining = float(mass.sum())
        if remaining < 1e-12:
            return j, True
        if j + gamma_t * remaining * best_terminal < stop_below:
            return j + gamma_t * remaining * best_terminal, False
    return j, True


def greedy_policy(q: np.ndarray) -> np.ndarray:
    """(S,) greedy action of a (S, A) Q-table (ties: lowest index)."""
    return np.argmax(q, axis=1).astype(np.int64)


def evaluate_greedy(mdp: GridMDP, q: np.ndarray, horizon: int) -> np.ndarray:
    """(S,) expected ``horizon``-step return of the greedy policy of ``q`` (S, A) from
    every state, under the true model of ``mdp``."""
    return policy_evaluation(mdp, greedy_policy(q), horizon=horizon)


def policy_agreement(mdp: GridMDP, q: np.ndarray, optimal: ViResult, tol: float = 1e-6) -> float:
    """Fraction of the states optimal play can be in (non-terminal, reach a goal) where
    the greedy action of ``q`` is optimal under value iteration's Q* (ties count as
    agreement)."""
    qstar = q_values(mdp, optimal.values)
    states = np.flatnonzero(~mdp.terminal & optimal.reachability.reaches_goal)
    if states.size == 0:
        return 1.0
    chosen = greedy_policy(q)[states]
    best = qstar[:, states].max(axis=0)
    return float(np.mean(qstar[chosen, states] >= best - tol * max(1.0, float(np.abs(best).max()))))


@dataclass(eq=False)
class QRun:
    """A multi-agent Q-learning run until convergence (or ``max_episodes``).

    ``curve`` columns are per episode: ``episode``, ``world``, ``cpu_s``
    (cumulative learning CPU time), ``steps`` (agent-steps), ``mean_return``,
    ``success`` (fraction of agents reaching the goal), and ``J_w`` the greedy
    policy's expected return from the start of world ``w``.
    """

    n_agents: int
    converged: bool
    episodes: int
    converged_episode: int
    cpu_to_converge_s: float
    total_steps: int
    q: list[np.ndarray]
    curve: dict[str, list[float]] = field(default_factory=dict)


def run_qlearning(
    worlds: Sequence[GridMDP],
    start_states: Sequence[int],
    optimal: Sequence[ViResult],
    n_agents: int,
    cfg: QLearningConfig,
    rng: np.random.Generator,
) -> QRun:
    """Train ``n_agents`` agents sharing one Q-table until the greedy policy is near-optimal.

    The world toggles between episodes: episode ``e`` is played in
    ``worlds[e % len(worlds)]`` (e.g. door open / closed). After every episode
    the greedy policy of each world's table is scored with the true model
    (:func:`greedy_return` from the start, not timed); the run has converged at the first
    episode from which ``J_w ≥ J*_w − conv_tol`` holds in every world for
    ``patience`` consecutive episodes. ``cpu_to_converge_s`` is the learning
    CPU time (``time.process_time``) up to that episode.

    Raises:
        MdpConfigError: bad config, mismatched sequences, or ``n_agents < 1``.
    """
    cfg.validate()
    if n_agents < 1:
        raise MdpConfigError("n_agents", f"must be >= 1, got {n_agents}")
    if not (len(worlds) == len(start_states) == len(optimal)) or not worlds:
        raise MdpConfigError("worlds", "worlds, start_states and optimal must match in length")
    tables = [EpisodeTables(w) for w in worlds]
    q_ext = [t.new_table(cfg.q_init) for t in tables]
    q = [qe[:-1] for qe in q_ext]  # views without the sink row
    targets = [float(o.values[s]) for o, s in zip(optimal, start_states, strict=True)]
    pools = [
        np.flatnonzero(~w.terminal & o.reachability.reaches_goal)
        for w, o in zip(worlds, optimal, strict=True)
    ]
    curve: dict[str, list[float]] = {
        k: [] for k in ("episode", "world", "cpu_s", "steps", "mean_return", "success")
    }
    for w in range(len(worlds)):
        curve[f"J_{w}"] = []
    cpu = 0.0
    total_steps = 0
    streak = 0
    conv_episode, conv_cpu = -1, float("nan")
    episode = 0
    last_pol: list[np.ndarray | None] = [None] * len(worlds)
    last_j = [float("-inf")] * len(worlds)
    for episode in range(1, cfg.max_episodes + 1):
        w = (episode - 1) % len(worlds)
        t0 = time.process_time()
        if cfg.start == "random":
            starts = rng.choice(pools[w], size=n_agents)
        else:
            starts = np.full(n_agents, start_states[w], dtype=np.int64)
        stats = q_episode(tables[w], q_ext[w], starts, cfg, rng)
        cpu += time.process_time() - t0
        total_steps += stats.steps
        ok = True
        for k, world in enumerate(worlds):
            pol = greedy_policy(q[k])
            if last_pol[k] is None or not np.array_equal(pol, last_pol[k]):
                last_pol[k] = pol
                last_j[k], exact = greedy_return(world, pol, int(start_states[k]),
                                                 cfg.horizon, targets[k] - cfg.conv_tol)
                if not exact:
                    last_j[k] = float("nan")  # below the threshold; not evaluated further
            curve[f"J_{k}"].append(last_j[k])
            ok &= last_j[k] >= targets[k] - cfg.conv_tol  # False for NaN
        curve["episode"].append(episode)
        curve["world"].append(w)
        curve["cpu_s"].append(cpu)
        curve["steps"].append(stats.steps)
        curve["mean_return"].append(float(stats.returns.mean()))
        curve["success"].append(float(stats.reached_goal.mean()))
        if ok:
            streak += 1
            if streak == 1:
                conv_episode, conv_cpu = episode, cpu
            if streak >= cfg.patience:
                return QRun(n_agents, True, episode, conv_episode, conv_cpu, total_steps, q, curve)
        else:
            streak = 0
            conv_episode, conv_cpu = -1, float("nan")
    return QRun(n_agents, False, episode, -1, float("nan"), total_steps, q, curve)
