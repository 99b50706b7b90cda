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
from collections.abc import Sequence

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from msl_agents.search.maps import MapStack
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

    # ------------------------------------------------------------ the NavStack interface
    def neighbours(self, cell: np.ndarray) -> np.ndarray:
        """(..., 8) :attr:`nbr_pad` rows of cells ``cell`` (...) (>= 0)."""
        return self.nbr_pad[cell]

    def centre(self, cell: np.ndarray) -> np.ndarray:
        """(..., 2) m centres of cells ``cell`` (...) (>= 0)."""
        return self.centres[cell]

    def for_world(self, w: int) -> NavGrid:
        """The navigation grid of world ``w``'s map: this one (shared by every world)."""
        return self

    def local_mask(self, mask: np.ndarray, w: int) -> np.ndarray:
        """(N,) a ``(rows, cols)`` cell mask of world ``w`` as flat cells of its map."""
        return mask.ravel()


class NavStack:
    """Per-world maps as navigation graphs, with :class:`NavGrid`'s per-tick interface.

    One :class:`NavGrid` per distinct map of a
    :class:`~msl_agents.search.maps.MapStack` (on the unpadded map: cells are local,
    ``row * cols + col`` of that map, so a world navigates exactly as a single-map
    instance on its map would). Arrays passed to :meth:`cell_index`,
    :meth:`neighbours`, :meth:`next_cell`, :meth:`steer_target` and :meth:`centre`
    have the world (W) as leading axis. Fields have ``n + 1`` columns with ``n`` the
    largest map's cell count; column ``n`` (and every column past a smaller map's
    cells) is the "no neighbour" column, to be kept at inf.
    """

    def __init__(self, stack: MapStack) -> None:
        self.stack = stack
        self.navs = [NavGrid(g) for g in stack.maps]
        self.world_map = stack.world_map
        n = max(nv.n for nv in self.navs)
        self.n = n
        M = len(self.navs)
        nbr = np.full((M, n + 1, 8), n, dtype=np.int64)
        free = np.zeros((M, n + 1), dtype=bool)
        centres = np.zeros((M, n + 1, 2))
        for m, nv in enumerate(self.navs):
            nbr[m, : nv.n] = np.where(nv.nbr >= 0, nv.nbr, n)
            free[m, : nv.n] = nv.free
            centres[m, : nv.n] = nv.centres
        self._nbr = nbr.reshape(-1, 8)
        self._free = free.ravel()
        self._centres = centres.reshape(-1, 2)
        self._off = self.world_map * (n + 1)  # (W,) first flat row of each world's map
        self._rows = stack.shapes[self.world_map, 0].astype(float)  # (W,)
        self._cols = stack.shapes[self.world_map, 1].astype(float)
        self._ox, self._oy = stack.origin
        self._res = stack.resolution
        self.step = self.navs[0].step

    def _o(self, a: np.ndarray) -> np.ndarray:
        """The world offsets broadcast against ``a`` (W, ...)."""
        return self._off.reshape(self._off.shape + (1,) * (np.ndim(a) - 1))

    def cell_index(self, xy: np.ndarray) -> np.ndarray:
        """(W, ...) local flat cell of points (W, ..., 2) m in their world's map; -1 off it."""
        xy = np.asarray(xy, dtype=float)
        shape = self._cols.shape + (1,) * (xy.ndim - 2)
        cols, rows = self._cols.reshape(shape), self._rows.reshape(shape)
        c = np.floor((xy[..., 0] - self._ox) / self._res)
        r = np.floor((xy[..., 1] - self._oy) / self._res)
        ok = (c >= 0) & (c < cols) & (r >= 0) & (r < rows)  # False for NaN
        return np.where(ok, np.where(ok, r, 0) * cols + np.where(ok, c, 0), -1).astype(np.int64)

    def neighbours(self, cell: np.ndarray) -> np.ndarray:
        """(W, ..., 8) neighbour cells (``n`` for none) of cells (W, ...) (>= 0)."""
        return self._nbr[self._o(cell) + cell]

    def centre(self, cell: np.ndarray) -> np.ndarray:
        """(W, ..., 2) m centres of cells (W, ...) (>= 0)."""
        return self._centres[self._o(cell) + cell]

    def next_cell(self, cell: np.ndarray, nd: np.ndarray, dc: np.ndarray) -> np.ndarray:
        """:meth:`NavGrid.next_cell` with per-world maps (``cell`` (W, ...))."""
        cost = nd + self.step
        best = np.argmin(cost, axis=-1)
        best_cost = cost.min(axis=-1)
        go = (best_cost <= dc + 1e-4) & (dc > 0) & np.isfinite(dc)
        nxt = self._nbr[self._o(cell) + cell, best]
        return np.where(go, nxt, cell)

    def steer_target(self, cell: np.ndarray, nc: np.ndarray, goal_xy: np.ndarray) -> np.ndarray:
        """:meth:`NavGrid.steer_target` with per-world maps (``cell`` (W, ...))."""
        o = self._o(cell)
        safe = np.where(cell >= 0, cell, 0)
        moving = (cell >= 0) & (nc != cell) & self._free[o + safe]
        return np.where(moving[..., None], self._centres[o + nc], goal_xy)

    def for_world(self, w: int) -> NavGrid:
        """The navigation grid (local cells) of world ``w``'s map."""
        return self.navs[int(self.world_map[w])]

    def local_mask(self, mask: np.ndarray, w: int) -> np.ndarray:
        """(N_w,) a padded ``(rows_p, cols_p)`` cell mask of world ``w`` as the flat
        cells of its own map."""
        nv = self.for_world(w)
        return mask[: nv.rows, : nv.cols].ravel()


def make_nav(grid: GridMap | Sequence[GridMap] | MapStack, n_worlds: int | None = None
             ) -> NavGrid | NavStack:
    """A :class:`NavGrid` when every world uses the same map, else a :class:`NavStack`."""
    stack = grid if isinstance(grid, MapStack) else (
        None if isinstance(grid, GridMap) else MapStack(grid, n_worlds))
    if stack is None:
        return NavGrid(grid)
    return NavGrid(stack.maps[0]) if stack.single else NavStack(stack)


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
