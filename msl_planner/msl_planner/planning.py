"""Plans of the MDP agent: value iteration on the grid, blocked cells, path lengths.

Pure numpy/scipy (no rclpy).

* :func:`check_report`: why a position cannot be a target (non-finite, off the
  map, in an obstacle).
* :class:`GridPlanner` / :class:`Plan`: the grid MDP of the current map with the
  target's cell as the goal, solved by value iteration. Cells the progress
  watchdog found blocked (a robot in the way, a pose estimate pushing into a
  wall) are planned as obstacles for that target.
* :class:`PathLengths`: shortest 8-connected path lengths (no corner cutting)
  from the robot's cell, for the ``nearest`` serving order.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from msl_planner.mdp import GridMDP, grid_mdp
from msl_planner.targets import Target
from msl_planner.value_iteration import ViResult, greedy_path, q_values, value_iteration
from msl_runtime.grid import GridMap


def check_report(grid: GridMap | None, x: float, y: float) -> str | None:
    """Why a reported position cannot be a target, or None if it is valid.

    Without a map only finiteness is checked (the rest is checked when served).
    """
    if not (math.isfinite(x) and math.isfinite(y)):
        return "non-finite position"
    if grid is None:
        return None
    cell = grid.cell_at(x, y)
    if cell is None:
        return "outside the map"
    if grid.grid[cell[1], cell[0]]:
        return "inside an obstacle"
    return None


@dataclass(eq=False)
class Plan:
    """A value-iteration plan to one goal point on one map.

    Attributes:
        grid: the map planned on (blocked cells not included).
        target: the target served.
        goal_xy: m, the point driven to (the report, or a refinement point of a look).
        goal_cell: (row, col) of the goal point's cell.
        mdp, result: the grid MDP (blocked cells as obstacles) and its solution.
        map_version: the core's map version the plan belongs to.
        blocked: (row, col) cells planned as obstacles.
        cached: the MDP and its solution came from the planner's cache (the same
            question was solved before on the same map), not a new value iteration.
    """

    grid: GridMap
    target: Target
    goal_xy: tuple[float, float]
    goal_cell: tuple[int, int]
    mdp: GridMDP
    result: ViResult
    map_version: int
    blocked: frozenset[tuple[int, int]] = frozenset()
    cached: bool = False
    _q: np.ndarray | None = None

    @property
    def q(self) -> np.ndarray:
        """(A, S) Q-values of the solution (computed on first use, for QMDP)."""
        if self._q is None:
            self._q = q_values(self.mdp, self.result.values)
        return self._q

    def state_at(self, x: float, y: float) -> int:
        """State of the cell containing (x, y); -1 off the map / in an obstacle."""
        cell = self.grid.cell_at(x, y)
        if cell is None:
            return -1
        return int(self.mdp.state_index[cell[1], cell[0]])

    def usable(self, s: int) -> bool:
        """The state can reach the goal (a finite value)."""
        return s >= 0 and bool(np.isfinite(self.result.values[s]))

    def cost_to_go(self, s: int) -> float:
        """Expected cost from state ``s`` to the goal (m with the default costs); inf if none."""
        return float(-self.result.values[s]) if self.usable(s) else math.inf

    def path_states(self, start: int) -> list[int]:
        """States along the intended moves of the policy from ``start`` (start first)."""
        if not self.usable(start):
            return []
        return [int(s) for s in greedy_path(self.mdp, self.result.policy, start)]

    def path_xy(self, start: int) -> np.ndarray:
        """(L, 2) m: cell centres along the intended moves from ``start``, then the goal."""
        pts = []
        for s in self.path_states(start):
            r, c = self.mdp.cells[s]
            pts.append(self.grid.centre(int(c), int(r)))
        pts.append(self.goal_xy)
        return np.asarray(pts, dtype=np.float64)

    def straight_ahead(self, s: int) -> float:
        """m of plan ahead of state ``s`` that keeps the direction of its first move."""
        a = int(self.result.policy[s]) if s >= 0 else -1
        if a < 0:
            return 0.0
        step = float(np.hypot(*self.mdp.moves[a])) * self.grid.resolution
        length, cur = 0.0, s
        for _ in range(self.mdp.n_states):
            if int(self.result.policy[cur]) != a:
                break
            nxt = int(self.mdp.succ[a, cur])
            if nxt == cur:
                break
            length += step
            cur = nxt
        return length

    def cells_ahead(self, s: int, distance: float) -> list[tuple[int, int]]:
        """(row, col) of the plan's cells within ``distance`` m ahead of state ``s``
        (not ``s`` itself, not the goal cell)."""
        out: list[tuple[int, int]] = []
        states = self.path_states(s)
        if not states:
            return out
        r0, c0 = (int(v) for v in self.mdp.cells[states[0]])
        res = self.grid.resolution
        for st in states[1:]:
            r, c = (int(v) for v in self.mdp.cells[st])
            if (r, c) == self.goal_cell or math.hypot(r - r0, c - c0) * res > distance:
                break
            out.append((r, c))
        return out


class GridPlanner:
    """Builds and solves the grid MDP of a map for one goal (see :class:`Plan`).

    Args:
        connectivity, p_intended, living_cost, tol, max_sweeps: as in ``AgentConfig``.
    """

    #: Solved MDPs kept for re-use (most recently used last).
    CACHE_SIZE = 8

    def __init__(self, connectivity: int = 8, p_intended: float = 0.8,
                 living_cost: float = 1.0, tol: float = 1e-6, max_sweeps: int = 100000) -> None:
        self.connectivity = connectivity
        self.p_intended = p_intended
        self.living_cost = living_cost
        self.tol = tol
        self.max_sweeps = max_sweeps
        # (id(grid), map_version, goal cell, blocked) -> (grid, mdp, result): the MDP and
        # its solution depend on nothing else, so a repeated question (the idle agent
        # drifting out of its home radius and back, a re-plan of the same target) is
        # answered with the same arrays instead of a new value iteration
        self._solved: dict[tuple, tuple[GridMap, GridMDP, ViResult]] = {}
        self.solves = 0  # value iterations run (the cache's misses)

    def plan(self, grid: GridMap, target: Target, map_version: int,
             goal_xy: tuple[float, float] | None = None,
             blocked: Iterable[tuple[int, int]] = ()) -> Plan | str:
        """A :class:`Plan` to ``goal_xy`` (default: the target) on ``grid`` with the
        ``blocked`` (row, col) cells as obstacles, or why there is none (a string)."""
        gx, gy = goal_xy if goal_xy is not None else (target.x, target.y)
        why = check_report(grid, gx, gy)
        if why is not None:
            return f"goal {why}"
        cell = grid.cell_at(gx, gy)
        assert cell is not None
        goal = (cell[1], cell[0])  # (row, col): the MDP indexes the grid array
        blocked = frozenset(b for b in blocked if b != goal)
        n = self.solves
        mdp, res = self._solve(grid, map_version, goal, blocked)
        return Plan(grid, target, (float(gx), float(gy)), goal, mdp, res, map_version, blocked,
                    cached=self.solves == n)

    def _solve(self, grid: GridMap, map_version: int, goal: tuple[int, int],
               blocked: frozenset[tuple[int, int]]) -> tuple[GridMDP, ViResult]:
        """The grid MDP to ``goal`` (row, col) with ``blocked`` cells as obstacles and its
        value-iteration solution, from the cache when the same question was solved on the
        same map (same object and version); the arrays are shared, never modified."""
        key = (id(grid), map_version, goal, blocked)
        hit = self._solved.pop(key, None)
        if hit is not None and hit[0] is grid:
            self._solved[key] = hit
            return hit[1], hit[2]
        occ = grid.grid
        if blocked:
            occ = occ.copy()
            rows, cols = zip(*blocked, strict=True)
            occ[list(rows), list(cols)] = True
        mdp = grid_mdp(occ, [goal], connectivity=self.connectivity,
                       p_intended=self.p_intended,
                       living_cost=self.living_cost * grid.resolution)
        res = value_iteration(mdp, tol=self.tol, max_sweeps=self.max_sweeps)
        self.solves += 1
        self._solved[key] = (grid, mdp, res)
        while len(self._solved) > self.CACHE_SIZE:
            self._solved.pop(next(iter(self._solved)))
        return mdp, res


class PathLengths:
    """Shortest 8-connected path lengths on a grid, m (diagonals need both side cells free).

    Built once per map; :meth:`from_point` runs one Dijkstra from the robot's cell.
    """

    def __init__(self, grid: GridMap) -> None:
        self.grid = grid
        occ = grid.grid
        rows, cols = occ.shape
        idx = np.arange(rows * cols).reshape(rows, cols)
        free = ~occ
        src, dst, w = [], [], []
        for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
            r0, r1 = max(0, -dr), rows - max(0, dr)
            c0, c1 = max(0, -dc), cols - max(0, dc)
            ok = free[r0:r1, c0:c1] & free[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
            if dr and dc:
                ok &= free[r0 + dr:r1 + dr, c0:c1] & free[r0:r1, c0 + dc:c1 + dc]
            a = idx[r0:r1, c0:c1][ok]
            b = idx[r0 + dr:r1 + dr, c0 + dc:c1 + dc][ok]
            src += [a, b]
            dst += [b, a]
            w += [np.full(a.size, math.hypot(dr, dc) * grid.resolution)] * 2
        n = rows * cols
        self._graph = csr_matrix((np.concatenate(w), (np.concatenate(src), np.concatenate(dst))),
                                 shape=(n, n))

    def from_point(self, x: float, y: float, points: Iterable[tuple[float, float]]) -> list[float]:
        """m of path from (x, y) to each point (cell to cell); inf where unreachable."""
        pts = list(points)
        start = self.grid.cell_at(x, y)
        if start is None:
            return [math.hypot(px - x, py - y) for px, py in pts]
        cols = self.grid.cols
        dist = dijkstra(self._graph, directed=True, indices=start[1] * cols + start[0])
        out = []
        for px, py in pts:
            c = self.grid.cell_at(px, py)
            out.append(math.inf if c is None else float(dist[c[1] * cols + c[0]]))
        return out


def nearest_free_point(grid: GridMap, x: float, y: float, margin: float = 0.05,
                       search: float = 3.0) -> tuple[float, float]:
    """(x, y) itself if it lies in a free cell, else the nearest point (m) of the nearest
    free cell within ``search`` m, ``margin`` m inside it (a peak estimate that a wall cut
    in half can land inside the wall; the source is in free space)."""
    cell = grid.cell_at(x, y)
    if cell is not None and not grid.grid[cell[1], cell[0]]:
        return x, y
    free = np.flatnonzero(~grid.grid.ravel())
    rows, cols = np.divmod(free, grid.cols)
    res = grid.resolution
    lo_x = grid.origin_x + cols * res
    lo_y = grid.origin_y + rows * res
    px = np.clip(x, lo_x + margin, lo_x + res - margin)
    py = np.clip(y, lo_y + margin, lo_y + res - margin)
    d = np.hypot(px - x, py - y)
    i = int(np.argmin(d))
    if d[i] > search:
        return x, y
    return float(px[i]), float(py[i])
