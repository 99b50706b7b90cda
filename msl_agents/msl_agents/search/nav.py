"""Grid navigation for the search baselines: distance fields and next-cell steering.

A :class:`NavGrid` is the known obstacle map as an 8-connected graph (no
corner cutting: a diagonal move needs both side cells free, as in
:class:`msl_runtime.waypoints.GridRouter`). :meth:`NavGrid.fields` computes
shortest-path distance fields to goal cells (``scipy.sparse.csgraph.dijkstra``)
and, for every cell, the neighbour to move to next. Steering to the centre of
that neighbour is always collision-free from anywhere in the current cell
(the union of the two cells, or of the free 2 × 2 block for a diagonal, is
convex), and it works from any position, so a robot pushed off its route
(another robot, a current, a detour to a source) simply continues from where
it is. Vectorised over any number of robots.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from msl_runtime.grid import GridMap

#: (dr, dc) of the 8 moves; index 8 = stay.
_MOVES = np.array([(0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (1, -1), (-1, 1), (-1, -1)])


class NavGrid:
    """The known map as a navigation graph (cells indexed ``row * cols + col``)."""

    def __init__(self, grid: GridMap) -> None:
        self.map = grid
        self._ox, self._oy, self._res = grid.origin_x, grid.origin_y, grid.resolution
        g = np.asarray(grid.grid, dtype=bool)
        self.rows, self.cols = g.shape
        self.n = self.rows * self.cols
        free = ~g
        self.free = free.ravel()
        rr, cc = np.divmod(np.arange(self.n), self.cols)
        nbr = np.full((self.n, 8), -1, dtype=np.int64)
        for k, (dr, dc) in enumerate(_MOVES):
            r2, c2 = rr + dr, cc + dc
            ok = (r2 >= 0) & (r2 < self.rows) & (c2 >= 0) & (c2 < self.cols)
            r2c, c2c = np.clip(r2, 0, self.rows - 1), np.clip(c2, 0, self.cols - 1)
            ok &= free[rr, cc] & free[r2c, c2c]
            if dr and dc:  # no corner cutting
                ok &= free[np.clip(rr + dr, 0, self.rows - 1), cc]
                ok &= free[rr, np.clip(cc + dc, 0, self.cols - 1)]
            nbr[ok, k] = (r2c * self.cols + c2c)[ok]
        self.nbr = nbr  # (N, 8) neighbour cell or -1
        #: (N, 8) neighbours with N for "none": index a distance row padded with inf
        self.nbr_pad = np.where(nbr >= 0, nbr, self.n)
        self.step = np.hypot(_MOVES[:, 0], _MOVES[:, 1]) * grid.resolution  # (8,) m
        src, k = np.nonzero(nbr >= 0)
        self.graph = csr_matrix((self.step[k], (src, nbr[src, k])), shape=(self.n, self.n))
        self.centres = np.stack([(cc + 0.5) * grid.resolution + grid.origin_x,
                                 (rr + 0.5) * grid.resolution + grid.origin_y], axis=-1)

    # ------------------------------------------------------------ cells
    def cell_index(self, xy: np.ndarray) -> np.ndarray:
        """(...) flat cell index (row · cols + col) of points (..., 2) m; -1 off the map."""
        xy = np.asarray(xy, dtype=float)
        c = np.floor((xy[..., 0] - self._ox) / self._res)
        r = np.floor((xy[..., 1] - self._oy) / self._res)
        ok = (c >= 0) & (c < self.cols) & (r >= 0) & (r < self.rows)  # False for NaN
        return np.where(ok, np.where(ok, r, 0) * self.cols + np.where(ok, c, 0), -1).astype(
            np.int64)

    # ------------------------------------------------------------ fields
    def distances(self, goals: np.ndarray, limit: float = np.inf) -> np.ndarray:
        """(G, N) path length in m from each goal cell (G,) to every cell (inf: unreachable)."""
        goals = np.asarray(goals, dtype=np.int64).ravel()
        if goals.size == 0:
            return np.zeros((0, self.n))
        return np.atleast_2d(dijkstra(self.graph, directed=True, indices=goals, limit=limit))

    def fields(self, goals: np.ndarray, limit: float = np.inf) -> np.ndarray:
        """(G, N + 1) float32 path lengths to each goal cell (G,), padded with one inf
        column so that rows can be indexed with :attr:`nbr_pad`."""
        d = self.distances(goals, limit)
        out = np.full((d.shape[0], self.n + 1), np.inf, dtype=np.float32)
        out[:, : self.n] = d
        return out

    def next_cell(self, cell: np.ndarray, nd: np.ndarray, dc: np.ndarray) -> np.ndarray:
        """(...) the neighbour to move to from ``cell`` (...) towards a field's goal.

        ``nd`` (..., 8) the field at the cell's neighbours (``field[nbr_pad[cell]]``),
        ``dc`` (...) the field at the cell. The cell itself at the goal or where the
        goal is unreachable.
        """
        cost = nd + self.step
        best = np.argmin(cost, axis=-1)
        best_cost = cost.min(axis=-1)  # the value at argmin
        go = (best_cost <= dc + 1e-4) & (dc > 0) & np.isfinite(dc)
        nxt = self.nbr_pad[cell, best]
        return np.where(go, nxt, cell)

    def steer_target(self, cell: np.ndarray, nc: np.ndarray, goal_xy: np.ndarray) -> np.ndarray:
        """(..., 2) point to drive to: the centre of the next cell towards the goal.

        ``cell`` (...) the robots' flat cells (-1 off the map), ``nc`` (...) the
        next cell of each robot's field at its cell, ``goal_xy`` (..., 2) the
        goal point. In the goal's cell (or off the free cells) the target is
        the goal itself.
        """
        safe = np.where(cell >= 0, cell, 0)
        moving = (cell >= 0) & (nc != cell) & self.free[safe]
        return np.where(moving[..., None], self.centres[nc], goal_xy)


def frontier_mask(coverage: np.ndarray) -> np.ndarray:
    """(..., rows, cols) bool: unvisited free cells (-1) with a visited (0) 4-neighbour.

    ``coverage`` is int8 with -1 unvisited, 0 visited, 100 obstacle (Yamauchi 1997).
    """
    vis = coverage == 0
    near = np.zeros_like(vis)
    near[..., 1:, :] |= vis[..., :-1, :]
    near[..., :-1, :] |= vis[..., 1:, :]
    near[..., :, 1:] |= vis[..., :, :-1]
    near[..., :, :-1] |= vis[..., :, 1:]
    return (coverage == -1) & near


def angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Absolute angular difference in [0, π]."""
    return np.abs((a - b + math.pi) % (2 * math.pi) - math.pi)
