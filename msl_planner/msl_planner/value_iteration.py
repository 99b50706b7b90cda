"""Value iteration on grid MDPs (thesis eq. 3.40) and policy extraction (eq. 3.41).

The Bellman backup used here is the action-reward form

    V(s) ← max_a [ R(s, a) + γ Σ_s' T(s, a, s') V(s') ]          (eq. 3.40)
    π(s)  = argmax_a [ R(s, a) + γ Σ_s' T(s, a, s') V(s') ]        (eq. 3.41)

with V fixed to the terminal reward at goals and absorbing penalty cells. The
thesis writes ``U(s) = R(s) + γ max_a Σ T U`` with a state reward and drops
R from the argmax; that is the same thing when the reward does not depend on
the action. With ``metric_costs`` a diagonal move costs √2 times more, so R
depends on the action and must stay inside the max (standard form, Sutton &
Barto eq. 4.10; Russell & Norvig §17.2).

Three solvers give identical sweeps (a test checks it):

* :func:`value_iteration`: whole-array numpy. One sweep gathers the successor
  values of every state for every outcome direction into a (D, S) matrix and
  combines them with the slip structure (intended move + two neighbouring
  directions) under a running max over actions (see :class:`_SweepKernel`;
  a general weight matrix uses ``[γ·weights | R(a)] @ [gathered; 1]``). No
  Python loop over cells.
* :func:`value_iteration_sparse`: the (A·S, S) ``scipy.sparse`` transition
  matrix times V.
* :func:`value_iteration_naive`: a per-cell Python loop, the baseline of the
  benchmark.

Before iterating, every solver finds the states that cannot reach any terminal
state (closed regions without a goal or penalty cell). With γ = 1 and a living
cost their value is −∞ and value iteration would never converge on them, so
they are reported (``ViResult.reachability``) and left out instead of looped
on; goals that the start state cannot reach are reported the same way.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from msl_planner.errors import MdpConfigError, UnreachableGoalError
from msl_planner.mdp import GridMDP, slip_weights


@dataclass(frozen=True, eq=False)
class Reachability:
    """Which states can reach which terminal states (with positive probability).

    Attributes:
        component: (S,) int64, connected component of each non-terminal state in
            the move graph (moves between non-terminal states are symmetric);
            -1 for terminal states.
        can_reach_terminal: (S,) bool, the state can reach some terminal state
            (terminal states themselves: True).
        reaches_goal: (S,) bool, the state can reach some goal (goals: True).
        pairs: (P, 2) int64, unique (component, terminal state) pairs such that a
            state of the component moves into the terminal state in one step.
    """

    component: np.ndarray
    can_reach_terminal: np.ndarray
    reaches_goal: np.ndarray
    pairs: np.ndarray

    def goals_reachable_from(self, mdp: GridMDP, state: int) -> np.ndarray:
        """(G,) bool: whether each goal of ``mdp`` (order of ``mdp.goal_states``) can be
        reached from ``state``."""
        goals = mdp.goal_states
        if mdp.terminal[state]:
            return goals == state
        comp = self.component[state]
        hit = self.pairs[self.pairs[:, 0] == comp, 1]
        return np.isin(goals, hit)


def reachability(mdp: GridMDP) -> Reachability:
    """Compute :class:`Reachability` for ``mdp`` (scipy.sparse.csgraph, no Python loop)."""
    s_count = mdp.n_states
    own = np.arange(s_count)
    nonterm = ~mdp.terminal
    # Every direction is the outcome of some action with positive probability
    # (intended move or a slip), so the one-step move graph is the reachability graph.
    src = np.broadcast_to(own, mdp.succ.shape).ravel()
    dst = mdp.succ.ravel()
    moving = dst != src
    src, dst = src[moving], dst[moving]
    inner = nonterm[src] & nonterm[dst]
    graph = sp.coo_array(
        (np.ones(int(inner.sum()), dtype=np.int8), (src[inner], dst[inner])),
        shape=(s_count, s_count),
    ).tocsr()
    _, labels = connected_components(graph, directed=False)
    component = np.where(nonterm, labels, -1).astype(np.int64)
    into_term = nonterm[src] & mdp.terminal[dst]
    pairs = np.unique(np.stack([component[src[into_term]], dst[into_term]], axis=1), axis=0)
    if pairs.size == 0:
        pairs = np.zeros((0, 2), dtype=np.int64)
    n_comp = int(labels.max()) + 1 if s_count else 0
    comp_term = np.zeros(n_comp + 1, dtype=bool)
    comp_goal = np.zeros(n_comp + 1, dtype=bool)
    comp_term[pairs[:, 0]] = True
    comp_goal[pairs[mdp.goal[pairs[:, 1]], 0]] = True
    can_reach = np.where(nonterm, comp_term[component], True)
    reaches_goal = np.where(nonterm, comp_goal[component], mdp.goal)
    return Reachability(component, can_reach, reaches_goal, pairs.astype(np.int64))


@dataclass(frozen=True, eq=False)
class ViResult:
    """Outcome of value iteration.

    Attributes:
        values: (S,) float64, V(s); terminal reward at terminals; −∞ (γ = 1) for
            states that cannot reach any terminal.
        policy: (S,) int64, greedy action (eq. 3.41); -1 at terminals and at
            states that cannot reach any terminal.
        sweeps: number of full sweeps done.
        residual: max |V_k − V_{k−1}| of the last sweep (0 when nothing to do).
        converged: ``residual <= tol`` within ``max_sweeps``.
        reachability: which states reach which terminals.
        goal_reachable: (G,) bool per goal (order of ``mdp.goal_states``):
            reachable from ``start`` when given, else from at least one other state.
        solve_time_s: wall time of the sweeps (without the reachability analysis).
        total_time_s: wall time of the whole call.
    """

    values: np.ndarray
    policy: np.ndarray
    sweeps: int
    residual: float
    converged: bool
    reachability: Reachability
    goal_reachable: np.ndarray
    solve_time_s: float
    total_time_s: float

    @property
    def backups(self) -> int:
        """Number of state backups done (sweeps × updated states)."""
        return self.sweeps * self.n_updated

    @property
    def n_updated(self) -> int:
        """Number of states updated per sweep."""
        return int(np.count_nonzero(self.policy >= 0))

    @property
    def any_goal_reachable(self) -> bool:
        """At least one goal is reachable (from ``start`` when it was given)."""
        return bool(self.goal_reachable.any())


@dataclass(frozen=True, eq=False)
class _Compact:
    """States reordered as [updated (active) | terminal | left out], with compact successors."""

    active: np.ndarray  # (na,) original indices of the updated states
    term: np.ndarray  # (nt,) original indices of the terminal states
    succ: np.ndarray  # (D, na) intp into [0, na + nt)
    v_term: np.ndarray  # (nt,) terminal values


def _validate_run(tol: float, max_sweeps: int) -> None:
    if not (np.isfinite(tol) and tol >= 0.0):
        raise MdpConfigError("tol", f"must be finite and >= 0, got {tol!r}")
    if max_sweeps < 0:
        raise MdpConfigError("max_sweeps", f"must be >= 0, got {max_sweeps!r}")


def _compact(mdp: GridMDP, reach: Reachability) -> _Compact:
    if mdp.gamma < 1.0:
        active_mask = ~mdp.terminal
    else:
        active_mask = ~mdp.terminal & reach.can_reach_terminal
    active = np.flatnonzero(active_mask)
    term = np.flatnonzero(mdp.terminal)
    pos = np.full(mdp.n_states, -1, dtype=np.intp)
    pos[active] = np.arange(active.size)
    pos[term] = active.size + np.arange(term.size)
    succ = pos[mdp.succ[:, active]]
    if succ.size and succ.min() < 0:  # cannot happen: successors of active states are active
        raise AssertionError("successor outside the updated set")
    return _Compact(active, term, np.ascontiguousarray(succ), mdp.terminal_reward[term])


def _init_values(mdp: GridMDP, c: _Compact, init: np.ndarray | None, dtype: type) -> np.ndarray:
    v = np.zeros(c.active.size + c.term.size, dtype=dtype)
    if init is not None:
        init = np.asarray(init, dtype=np.float64)
        if init.shape != (mdp.n_states,):
            raise MdpConfigError("init", f"expected shape ({mdp.n_states},), got {init.shape}")
        start = init[c.active]
        v[: c.active.size] = np.where(np.isfinite(start), start, 0.0)
    v[c.active.size :] = c.v_term
    return v


def _finish(
    mdp: GridMDP,
    c: _Compact,
    reach: Reachability,
    v: np.ndarray,
    sweeps: int,
    residual: float,
    tol: float,
    start: int | None,
    t_solve: float,
    t_total0: float,
) -> ViResult:
    values = np.full(mdp.n_states, -np.inf if mdp.gamma >= 1.0 else np.nan)
    values[c.active] = v[: c.active.size]
    values[c.term] = c.v_term
    policy = np.full(mdp.n_states, -1, dtype=np.int64)
    if c.active.size:
        q = _q_compact(mdp, c, v.astype(np.float64))
        policy[c.active] = _argmax_ties_low(q)
    if start is not None:
        goal_reachable = reach.goals_reachable_from(mdp, int(start))
    else:
        goal_reachable = np.isin(mdp.goal_states, reach.pairs[:, 1])
    return ViResult(
        values=values,
        policy=policy,
        sweeps=sweeps,
        residual=float(residual),
        converged=bool(residual <= tol),
        reachability=reach,
        goal_reachable=goal_reachable,
        solve_time_s=t_solve,
        total_time_s=time.perf_counter() - t_total0,
    )


def _argmax_ties_low(q: np.ndarray, rel: float = 1e-12) -> np.ndarray:
    """(S,) argmax over axis 0 of (A, S) Q-values, taking the lowest action among those
    within rounding (``rel`` × magnitude) of the best, so that solvers whose values
    differ by rounding pick the same action."""
    best = q.max(axis=0)
    slack = rel * np.maximum(1.0, np.abs(np.where(np.isfinite(best), best, 0.0)))
    return np.argmax(q >= best - slack, axis=0).astype(np.int64)


def _backup_matrix(mdp: GridMDP, dtype: type) -> np.ndarray:
    """(A, D+1) matrix [γ·weights | R(a)] used by the vectorised sweep."""
    return np.ascontiguousarray(
        np.concatenate([mdp.gamma * mdp.weights, mdp.action_reward[:, None]], axis=1), dtype=dtype
    )


def _q_compact(mdp: GridMDP, c: _Compact, v: np.ndarray) -> np.ndarray:
    """(A, na) Q-values of the updated states for compact values ``v``."""
    gathered = np.ones((mdp.succ.shape[0] + 1, c.active.size))
    np.take(v, c.succ, out=gathered[:-1], mode="clip")
    return _backup_matrix(mdp, np.float64) @ gathered


def _check_start(mdp: GridMDP, start: int | None) -> None:
    if start is not None and not (0 <= int(start) < mdp.n_states):
        raise MdpConfigError("start", f"state {start} outside [0, {mdp.n_states})")


def _prepare(
    mdp: GridMDP, tol: float, max_sweeps: int, start: int | None
) -> tuple[Reachability, _Compact]:
    """What every solver does first: validate the run, then reachability and the
    compact state order."""
    _validate_run(tol, max_sweeps)
    _check_start(mdp, start)
    reach = reachability(mdp)
    return reach, _compact(mdp, reach)


class _SweepKernel:
    """One Jacobi sweep over the updated states with whole-array operations.

    The successor values of every updated state are gathered for every outcome
    direction into ``g`` (D, na). For the slip model of :func:`grid_mdp`
    (intended move p, each neighbouring direction q = (1 − p)/2) the kernel
    uses the structure instead of a dense (A, D) product:

        Q(s, a) = γ p [g_a + (q/p)(g_{a−1} + g_{a+1})] + R(a)

    with a running maximum over the actions (actions grouped by equal R(a), so
    R is added once per group), never storing Q. Other weight matrices fall
    back to ``[γ·weights | R] @ [g; 1]`` and a max over actions. No Python loop
    over cells: the loops run over ≤ 8 actions.
    """

    def __init__(self, mdp: GridMDP, succ: np.ndarray, dtype: type) -> None:
        self.succ = succ
        d_count, na = succ.shape
        self.d_count = d_count
        p = mdp.p_intended
        self.structured = p > 0.0 and np.allclose(
            mdp.weights, slip_weights(d_count, p), rtol=0.0, atol=1e-15
        )
        if self.structured:
            self.g = np.empty((d_count, na), dtype=dtype)
            self.tmp = np.empty(na, dtype=dtype)
            self.best = np.empty(na, dtype=dtype)
            self.k = 0.5 * (1.0 - p) / p
            self.scale = mdp.gamma * p
            rewards = mdp.action_reward
            self.groups = [
                (float(rho), np.flatnonzero(rewards == rho).tolist()) for rho in np.unique(rewards)
            ]
        else:
            self.bmat = _backup_matrix(mdp, dtype)
            self.g = np.ones((d_count + 1, na), dtype=dtype)
            self.q = np.empty((self.bmat.shape[0], na), dtype=dtype)

    def __call__(self, v: np.ndarray, out: np.ndarray) -> None:
        """Write the backed-up values of the updated states into ``out`` (na,)."""
        g, d_count = self.g, self.d_count
        np.take(v, self.succ, out=g[:d_count], mode="clip")  # indices are in range
        if not self.structured:
            np.matmul(self.bmat, g, out=self.q)
            np.max(self.q, axis=0, out=out)
            return
        tmp, best, k = self.tmp, self.best, self.k
        for gi, (rho, actions) in enumerate(self.groups):
            for j, a in enumerate(actions):
                if k > 0.0:
                    np.add(g[(a + 1) % d_count], g[(a - 1) % d_count], out=tmp)
                    np.multiply(tmp, k, out=tmp)
                    np.add(tmp, g[a], out=tmp)
                    src = tmp
                else:
                    src = g[a]
                if j == 0:
                    np.copyto(best, src)
                else:
                    np.maximum(best, src, out=best)
            np.multiply(best, self.scale, out=best)
            np.add(best, rho, out=best)
            if gi == 0:
                np.copyto(out, best)
            else:
                np.maximum(out, best, out=out)


def value_iteration(
    mdp: GridMDP,
    *,
    tol: float = 1e-6,
    max_sweeps: int = 100_000,
    start: int | None = None,
    init: np.ndarray | None = None,
    dtype: type = np.float64,
) -> ViResult:
    """Solve ``mdp`` by (Jacobi) value iteration with whole-array operations.

    Args:
        mdp: the grid MDP.
        tol: stop when max |V_k − V_{k−1}| ≤ tol (value units).
        max_sweeps: give up after this many sweeps (``converged`` is then False).
        start: optional start state; ``goal_reachable`` is then relative to it.
        init: optional (S,) initial values (non-finite entries start at 0).
        dtype: float type of the sweeps (float64, or float32 for speed; with float32
            keep ``tol`` well above the rounding of the values, e.g. 1e-3).

    Returns:
        :class:`ViResult` with values, greedy policy, sweeps and residual.

    Raises:
        MdpConfigError: bad ``tol``, ``max_sweeps``, ``start`` or ``init``.
    """
    t0 = time.perf_counter()
    reach, c = _prepare(mdp, tol, max_sweeps, start)
    na = c.active.size
    v = _init_values(mdp, c, init, dtype)
    v_next = v.copy()
    kernel = _SweepKernel(mdp, c.succ, dtype)
    diff = np.empty(na, dtype=dtype)
    sweeps, residual = 0, 0.0
    t1 = time.perf_counter()
    if na:
        residual = np.inf
        while sweeps < max_sweeps and residual > tol:
            kernel(v, v_next[:na])
            np.subtract(v_next[:na], v[:na], out=diff)
            np.abs(diff, out=diff)
            residual = float(diff.max())
            v, v_next = v_next, v
            sweeps += 1
    t_solve = time.perf_counter() - t1
    return _finish(mdp, c, reach, v, sweeps, residual, tol, start, t_solve, t0)


def sparse_backup_operator(mdp: GridMDP, c: _Compact | None = None) -> sp.csr_array:
    """The (A·na, na+nt) sparse matrix γ·T restricted to the updated states (compact order)."""
    if c is None:
        c = _compact(mdp, reachability(mdp))
    na = c.active.size
    a_count, d_count = mdp.weights.shape
    rows = np.arange(a_count)[:, None, None] * na + np.arange(na)[None, None, :]
    rows = np.broadcast_to(rows, (a_count, d_count, na))
    cols = np.broadcast_to(c.succ[None], (a_count, d_count, na))
    data = np.broadcast_to(mdp.gamma * mdp.weights[:, :, None], (a_count, d_count, na))
    keep = data > 0
    mat = sp.coo_array(
        (data[keep], (rows[keep], cols[keep])), shape=(a_count * na, na + c.term.size)
    ).tocsr()
    mat.sum_duplicates()
    return mat


def value_iteration_sparse(
    mdp: GridMDP,
    *,
    tol: float = 1e-6,
    max_sweeps: int = 100_000,
    start: int | None = None,
    init: np.ndarray | None = None,
) -> ViResult:
    """Value iteration with a ``scipy.sparse`` (A·S, S) transition matrix (same sweeps
    as :func:`value_iteration`; a reference formulation for the benchmark)."""
    t0 = time.perf_counter()
    reach, c = _prepare(mdp, tol, max_sweeps, start)
    na = c.active.size
    a_count = mdp.n_actions
    op = sparse_backup_operator(mdp, c)
    r = mdp.action_reward[:, None]
    v = _init_values(mdp, c, init, np.float64)
    sweeps, residual = 0, 0.0
    t1 = time.perf_counter()
    if na:
        residual = np.inf
        while sweeps < max_sweeps and residual > tol:
            q = (op @ v).reshape(a_count, na) + r
            new = q.max(axis=0)
            residual = float(np.abs(new - v[:na]).max())
            v[:na] = new
            sweeps += 1
    t_solve = time.perf_counter() - t1
    return _finish(mdp, c, reach, v, sweeps, residual, tol, start, t_solve, t0)


def value_iteration_naive(
    mdp: GridMDP,
    *,
    tol: float = 1e-6,
    max_sweeps: int = 100_000,
    start: int | None = None,
    init: np.ndarray | None = None,
) -> ViResult:
    """Value iteration with a plain per-cell Python loop: the benchmark's baseline.

    Same (Jacobi) sweeps as :func:`value_iteration`; deliberately unvectorised.
    """
    t0 = time.perf_counter()
    reach, c = _prepare(mdp, tol, max_sweeps, start)
    na = c.active.size
    succ = c.succ.T.tolist()  # per state: list of D successors
    gamma = mdp.gamma
    outcomes = [
        [(d, gamma * float(w)) for d, w in enumerate(row) if w > 0] for row in mdp.weights
    ]
    rewards = [float(x) for x in mdp.action_reward]
    acts = list(zip(rewards, outcomes, strict=True))
    v = _init_values(mdp, c, init, np.float64).tolist()
    sweeps, residual = 0, 0.0
    t1 = time.perf_counter()
    if na:
        residual = float("inf")
        while sweeps < max_sweeps and residual > tol:
            new = v[:]
            residual = 0.0
            for s in range(na):
                nxt = succ[s]
                best = -float("inf")
                for r, outs in acts:
                    q = r
                    for d, w in outs:
                        q += w * v[nxt[d]]
                    if q > best:
                        best = q
                new[s] = best
                delta = abs(best - v[s])
                if delta > residual:
                    residual = delta
            v = new
            sweeps += 1
    t_solve = time.perf_counter() - t1
    return _finish(mdp, c, reach, np.asarray(v), sweeps, residual, tol, start, t_solve, t0)


def q_values(mdp: GridMDP, values: np.ndarray) -> np.ndarray:
    """(A, S) Q(s, a) = R(s, a) + γ Σ_s' T(s, a, s') V(s') for every state.

    Non-finite successor values (states that cannot reach a terminal) propagate;
    terminal states get their terminal reward for every action.
    """
    v = np.asarray(values, dtype=np.float64)
    gathered = v[mdp.succ]  # (D, S)
    q = mdp.gamma * np.tensordot(mdp.weights, gathered, axes=(1, 0)) + mdp.action_reward[:, None]
    q[:, mdp.terminal] = mdp.terminal_reward[mdp.terminal]
    return q


def extract_policy(mdp: GridMDP, values: np.ndarray) -> np.ndarray:
    """(S,) greedy policy of eq. 3.41 for ``values``; -1 at terminals and where no action
    has a finite value."""
    q = q_values(mdp, values)
    finite = np.isfinite(q)
    q = np.where(finite, q, -np.inf)
    policy = _argmax_ties_low(q)
    policy[mdp.terminal | ~finite.any(axis=0)] = -1
    return policy


def policy_evaluation(
    mdp: GridMDP, policy: np.ndarray, *, horizon: int, init: np.ndarray | None = None
) -> np.ndarray:
    """(S,) expected return of a deterministic ``policy`` over ``horizon`` steps.

    Whole-array backups ``V ← R(s, π(s)) + γ Σ_d w[π(s), d] V(succ[d, s])``; states
    with ``policy == -1`` (and terminals) keep their terminal reward / 0. Used to
    score a learned greedy policy against the optimum (finite horizon, so improper
    policies that never reach a terminal get a finite, very low value).
    """
    pol = np.asarray(policy, dtype=np.int64)
    if pol.shape != (mdp.n_states,):
        raise MdpConfigError("policy", f"expected shape ({mdp.n_states},), got {pol.shape}")
    acting = (pol >= 0) & ~mdp.terminal
    idx = np.flatnonzero(acting)
    a = pol[idx]
    w = mdp.gamma * mdp.weights[a].T  # (D, n)
    keep = np.flatnonzero(w.any(axis=1))  # outcome directions with weight somewhere
    w = np.ascontiguousarray(w[keep])
    r = mdp.action_reward[a]
    succ = np.ascontiguousarray(mdp.succ[np.ix_(keep, idx)])  # (D', n)
    v = np.where(mdp.terminal, mdp.terminal_reward, 0.0) if init is None else np.array(init)
    for _ in range(int(horizon)):  # loop over time steps; states are vectorised
        v[idx] = r + (w * v[succ]).sum(axis=0)
    return v


def greedy_path(
    mdp: GridMDP,
    policy: np.ndarray,
    start: int,
    *,
    max_len: int | None = None,
    require_goal: bool = False,
) -> np.ndarray:
    """States visited from ``start`` taking the *intended* outcome of the policy's move.

    Stops at a terminal state, a state without an action (-1), a repeated state
    (a blocked intended move) or after ``max_len`` moves.

    Returns:
        (L,) int64 states, starting with ``start``.

    Raises:
        UnreachableGoalError: ``require_goal`` and the path does not end at a goal.
    """
    limit = mdp.n_states if max_len is None else int(max_len)
    path = [int(start)]
    seen = {int(start)}
    s = int(start)
    for _ in range(limit):
        a = int(policy[s])
        if a < 0 or mdp.terminal[s]:
            break
        nxt = int(mdp.succ[a, s])
        if nxt in seen:
            break
        path.append(nxt)
        seen.add(nxt)
        s = nxt
    if require_goal and not mdp.goal[path[-1]]:
        raise UnreachableGoalError(f"no goal reachable from state {start} along the policy")
    return np.asarray(path, dtype=np.int64)
