"""Grid Markov decision processes built from occupancy grids (thesis §3.5).

A :class:`GridMDP` is the tuple ⟨S, A, T, R⟩ of §3.5 for a robot on a grid:

* **S**: the free cells of an occupancy grid (obstacles are not states).
* **A**: the 4 or 8 compass moves, counter-clockwise from east
  (``E, N, W, S`` or ``E, NE, N, NW, W, SW, S, SE``).
* **T**: the intended move succeeds with probability ``p_intended``; otherwise
  the robot slips to one of the two neighbouring directions (±90° with 4
  moves, ±45° with 8), each with probability ``(1 − p_intended) / 2``. A move
  into an obstacle or off the map leaves the robot where it is; so does a
  diagonal move that would cut the corner of an obstacle (unless
  ``corner_cutting``).
* **R**: every action costs ``living_cost`` (times the move length, 1 or √2,
  with ``metric_costs``); entering a terminal state ends the episode with its
  reward: goals (``goal_reward``) and absorbing penalty cells
  (``penalty_reward``). Several goals at once are allowed.
* **γ** ≤ 1: §3.5 uses γ = 1 because goals are absorbing (finite horizon).

The transitions are stored compactly: ``succ[d, s]`` is the state reached from
``s`` when the *outcome* is direction ``d`` (``s`` itself when blocked), and
``weights[a, d]`` is P(outcome d | action a), the same for every state. So

    T(s, a, s') = Σ_d weights[a, d] · [succ[d, s] = s'].

Cell convention (as ``msl_sim.world``): ``occupied[row, col]``, row 0 is the
southern-most row, a move (dcol, drow) = (1, 0) goes east.

Pure numpy/scipy; no rclpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from msl_planner.errors import MdpConfigError

#: (dcol, drow) of the 4 moves, counter-clockwise from east: E, N, W, S.
MOVES4 = np.array([(1, 0), (0, 1), (-1, 0), (0, -1)], dtype=np.int64)
#: (dcol, drow) of the 8 moves, counter-clockwise from east: E, NE, N, NW, W, SW, S, SE.
MOVES8 = np.array(
    [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)], dtype=np.int64
)
MOVE_NAMES4 = ("E", "N", "W", "S")
MOVE_NAMES8 = ("E", "NE", "N", "NW", "W", "SW", "S", "SE")


@dataclass(frozen=True, eq=False)
class GridMDP:
    """A grid MDP (see the module docstring). Build it with :func:`grid_mdp`.

    Attributes:
        occupied: (rows, cols) bool, True = obstacle.
        state_index: (rows, cols) int64, the state of each cell, -1 for obstacles.
        cells: (S, 2) int64, (row, col) of each state, row-major order.
        moves: (D, 2) int64, (dcol, drow) of each move direction.
        succ: (D, S) intp, successor of each state for each outcome direction
            (the state itself when the move is blocked, and for terminal states).
        weights: (A, D) float64, P(outcome d | action a); rows sum to one; A == D.
        action_reward: (A,) float64, reward of taking each action (≤ 0, a cost).
        terminal: (S,) bool, absorbing states (goals and penalty cells).
        terminal_reward: (S,) float64, value of each terminal state (0 elsewhere).
        goal: (S,) bool, the goal states (a subset of ``terminal``).
        gamma: discount factor in (0, 1].
        p_intended: probability that the intended move is the outcome.
        corner_cutting: whether diagonal moves may cut obstacle corners.
    """

    occupied: np.ndarray
    state_index: np.ndarray
    cells: np.ndarray
    moves: np.ndarray
    succ: np.ndarray
    weights: np.ndarray
    action_reward: np.ndarray
    terminal: np.ndarray
    terminal_reward: np.ndarray
    goal: np.ndarray
    gamma: float
    p_intended: float
    corner_cutting: bool

    @property
    def n_states(self) -> int:
        """Number of states S (free cells)."""
        return int(self.cells.shape[0])

    @property
    def n_actions(self) -> int:
        """Number of actions A (4 or 8)."""
        return int(self.weights.shape[0])

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) of the grid."""
        return (int(self.occupied.shape[0]), int(self.occupied.shape[1]))

    @property
    def headings(self) -> np.ndarray:
        """(A,) heading of each move, rad counter-clockwise from east."""
        return np.arctan2(self.moves[:, 1], self.moves[:, 0]).astype(np.float64)

    @property
    def goal_states(self) -> np.ndarray:
        """(G,) indices of the goal states, ascending."""
        return np.flatnonzero(self.goal)

    def state_of(self, row: np.ndarray | int, col: np.ndarray | int) -> np.ndarray:
        """State index of cells (row, col), any matching shapes; -1 off the map or in obstacles."""
        r = np.asarray(row, dtype=np.int64)
        c = np.asarray(col, dtype=np.int64)
        rows, cols = self.shape
        inb = (r >= 0) & (r < rows) & (c >= 0) & (c < cols)
        out = np.full(np.broadcast(r, c).shape, -1, dtype=np.int64)
        rb, cb = np.broadcast_arrays(r, c)
        out[inb] = self.state_index[rb[inb], cb[inb]]
        return out

    def transition_matrix(self) -> sp.csr_array:
        """T as a sparse (A·S, S) matrix: row ``a·S + s`` is T(s, a, ·).

        Outcomes that land on the same state (e.g. two blocked moves) are summed,
        so every row sums to one.
        """
        a_count, d_count = self.weights.shape
        s_count = self.n_states
        rows = (np.arange(a_count)[:, None, None] * s_count + np.arange(s_count)[None, None, :])
        rows = np.broadcast_to(rows, (a_count, d_count, s_count))
        cols = np.broadcast_to(self.succ[None, :, :], (a_count, d_count, s_count))
        data = np.broadcast_to(self.weights[:, :, None], (a_count, d_count, s_count))
        keep = data > 0
        mat = sp.coo_array(
            (data[keep], (rows[keep], cols[keep])), shape=(a_count * s_count, s_count)
        ).tocsr()
        mat.sum_duplicates()
        return mat

    def transition_probs(self, state: int, action: int) -> dict[int, float]:
        """T(state, action, ·) as ``{next_state: probability}`` (for inspection and tests)."""
        out: dict[int, float] = {}
        for d in range(self.weights.shape[1]):
            w = float(self.weights[action, d])
            if w > 0.0:
                nxt = int(self.succ[d, state])
                out[nxt] = out.get(nxt, 0.0) + w
        return out


def slip_weights(n_moves: int, p_intended: float) -> np.ndarray:
    """(A, D) outcome probabilities: the intended move with ``p_intended``, each
    neighbouring direction (index ±1, cyclic) with ``(1 − p_intended) / 2``."""
    w = np.zeros((n_moves, n_moves), dtype=np.float64)
    idx = np.arange(n_moves)
    slip = 0.5 * (1.0 - p_intended)
    w[idx, idx] += p_intended
    w[idx, (idx + 1) % n_moves] += slip
    w[idx, (idx - 1) % n_moves] += slip
    return w


def _cells_arg(name: str, value: object, shape: tuple[int, int]) -> np.ndarray:
    """Cells given as a (rows, cols) bool mask or a (N, 2) list of (row, col) -> (N, 2) int64."""
    if value is None:
        return np.zeros((0, 2), dtype=np.int64)
    arr = np.asarray(value)
    if arr.dtype == bool and arr.shape == shape:
        return np.argwhere(arr).astype(np.int64)
    if arr.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if arr.ndim == 1 and arr.shape[0] == 2:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 2 or not np.issubdtype(arr.dtype, np.integer):
        raise MdpConfigError(name, f"expected a {shape} bool mask or (N, 2) integer (row, col)s")
    rows, cols = shape
    bad = (arr[:, 0] < 0) | (arr[:, 0] >= rows) | (arr[:, 1] < 0) | (arr[:, 1] >= cols)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise MdpConfigError(f"{name}[{i}]", f"cell {tuple(arr[i])} is outside the {shape} grid")
    return arr.astype(np.int64)


def _rewards_arg(name: str, value: float | np.ndarray, n: int) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=np.float64), (n,)) if n else np.zeros(0)
    if not np.all(np.isfinite(arr)):
        raise MdpConfigError(name, "must be finite")
    return np.array(arr, dtype=np.float64)


def grid_mdp(
    occupied: np.ndarray,
    goals: np.ndarray | list,
    *,
    penalties: np.ndarray | list | None = None,
    connectivity: int = 8,
    p_intended: float = 0.8,
    living_cost: float = 1.0,
    metric_costs: bool = True,
    goal_reward: float | np.ndarray = 0.0,
    penalty_reward: float | np.ndarray = -100.0,
    gamma: float = 1.0,
    corner_cutting: bool = False,
) -> GridMDP:
    """Build a :class:`GridMDP` from an occupancy grid.

    Args:
        occupied: (rows, cols) bool, True = obstacle; row 0 is the southern-most row.
        goals: goal cells, a (rows, cols) bool mask or (G, 2) integer (row, col)s; free cells.
        penalties: absorbing penalty cells (same forms), free and not goals; optional.
        connectivity: 4 or 8 moves.
        p_intended: probability in [0, 1] that the intended move is the outcome.
        living_cost: cost (≥ 0) of every action, in reward units per move
            (per cell length with ``metric_costs``: diagonal moves cost √2 times more).
        metric_costs: scale the action cost by the move length.
        goal_reward: reward of reaching a goal, scalar or (G,) in the order of ``goals``.
        penalty_reward: reward (usually negative) of falling into a penalty cell.
        gamma: discount factor in (0, 1]; 1 is fine because terminals are absorbing.
        corner_cutting: allow diagonal moves past an obstacle corner.

    Raises:
        MdpConfigError: any invalid argument (``field`` names it).
    """
    occ = np.asarray(occupied)
    if occ.ndim != 2 or occ.shape[0] == 0 or occ.shape[1] == 0:
        raise MdpConfigError("occupied", f"expected a non-empty 2-D grid, got shape {occ.shape}")
    occ = occ.astype(bool)
    if connectivity not in (4, 8):
        raise MdpConfigError("connectivity", f"must be 4 or 8, got {connectivity!r}")
    if not (0.0 <= p_intended <= 1.0):
        raise MdpConfigError("p_intended", f"must be in [0, 1], got {p_intended!r}")
    if not (0.0 < gamma <= 1.0):
        raise MdpConfigError("gamma", f"must be in (0, 1], got {gamma!r}")
    if not (np.isfinite(living_cost) and living_cost >= 0.0):
        raise MdpConfigError("living_cost", f"must be finite and >= 0, got {living_cost!r}")
    shape = (int(occ.shape[0]), int(occ.shape[1]))
    goal_cells = _cells_arg("goals", goals, shape)
    pen_cells = _cells_arg("penalties", penalties, shape)
    for name, cells in (("goals", goal_cells), ("penalties", pen_cells)):
        in_obstacle = occ[cells[:, 0], cells[:, 1]]
        if in_obstacle.any():
            i = int(np.flatnonzero(in_obstacle)[0])
            raise MdpConfigError(f"{name}[{i}]", f"cell {tuple(cells[i])} is an obstacle")
    goal_r = _rewards_arg("goal_reward", goal_reward, len(goal_cells))
    pen_r = _rewards_arg("penalty_reward", penalty_reward, len(pen_cells))

    rows, cols = shape
    free = ~occ
    state_index = np.full(shape, -1, dtype=np.int64)
    cells = np.argwhere(free).astype(np.int64)  # row-major
    n_states = int(cells.shape[0])
    state_index[cells[:, 0], cells[:, 1]] = np.arange(n_states)

    terminal = np.zeros(n_states, dtype=bool)
    goal = np.zeros(n_states, dtype=bool)
    terminal_reward = np.zeros(n_states, dtype=np.float64)
    pen_states = state_index[pen_cells[:, 0], pen_cells[:, 1]]
    goal_states = state_index[goal_cells[:, 0], goal_cells[:, 1]]
    if np.intersect1d(pen_states, goal_states).size:
        raise MdpConfigError("penalties", "a cell cannot be both a goal and a penalty cell")
    terminal[pen_states] = True
    terminal_reward[pen_states] = pen_r
    terminal[goal_states] = True
    goal[goal_states] = True
    terminal_reward[goal_states] = goal_r

    moves = MOVES4 if connectivity == 4 else MOVES8
    n_moves = len(moves)
    rr, cc = cells[:, 0], cells[:, 1]
    own = np.arange(n_states, dtype=np.intp)
    succ = np.empty((n_moves, n_states), dtype=np.intp)
    padded = np.ones((rows + 2, cols + 2), dtype=bool)  # obstacle ring around the map
    padded[1:-1, 1:-1] = occ
    pidx = np.full((rows + 2, cols + 2), -1, dtype=np.int64)
    pidx[1:-1, 1:-1] = state_index
    for d, (dc, dr) in enumerate(moves):  # loop over ≤ 8 directions; cells are vectorised
        r2, c2 = rr + dr + 1, cc + dc + 1
        ok = ~padded[r2, c2]
        if dc != 0 and dr != 0 and not corner_cutting:
            ok &= ~padded[rr + 1, c2] & ~padded[r2, cc + 1]
        succ[d] = np.where(ok, pidx[r2, c2], own)
    succ[:, terminal] = own[terminal]

    lengths = np.hypot(moves[:, 0], moves[:, 1]) if metric_costs else np.ones(n_moves)
    action_reward = -float(living_cost) * lengths.astype(np.float64)
    return GridMDP(
        occupied=occ,
        state_index=state_index,
        cells=cells,
        moves=moves.copy(),
        succ=succ,
        weights=slip_weights(n_moves, float(p_intended)),
        action_reward=action_reward,
        terminal=terminal,
        terminal_reward=terminal_reward,
        goal=goal,
        gamma=float(gamma),
        p_intended=float(p_intended),
        corner_cutting=bool(corner_cutting),
    )


def parse_ascii_grid(text: str) -> dict[str, np.ndarray]:
    """Parse an ASCII world (first line = northern-most row) into masks.

    Characters: ``#`` obstacle, ``.`` free, ``G`` goal, ``X`` absorbing penalty
    cell, ``D`` door, ``S`` start (all but ``#`` are free cells).

    Returns:
        ``{"occupied", "goal", "penalty", "door", "start"}``, each (rows, cols) bool
        with row 0 = southern-most row.

    Raises:
        MdpConfigError: ragged lines or unknown characters.
    """
    lines = [ln.strip() for ln in text.strip("\n").splitlines() if ln.strip()]
    if not lines:
        raise MdpConfigError("map", "empty map")
    width = len(lines[0])
    for i, ln in enumerate(lines):
        if len(ln) != width:
            raise MdpConfigError(f"map[{i}]", f"line has {len(ln)} cells, expected {width}")
        bad = set(ln) - set("#.GXDS")
        if bad:
            raise MdpConfigError(f"map[{i}]", f"unknown characters {sorted(bad)}")
    chars = np.array([list(ln) for ln in reversed(lines)])
    return {
        "occupied": chars == "#",
        "goal": chars == "G",
        "penalty": chars == "X",
        "door": chars == "D",
        "start": chars == "S",
    }
