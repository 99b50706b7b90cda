"""The known maps of a strategy's batch: one shared map, or one map per world (pure numpy).

:attr:`msl_agents.search.base.SearchEnv.grid` is either one
:class:`~msl_runtime.grid.GridMap` shared by every world of the batch (the ROS
node, single-map benchmark batches) or a tuple of ``n_worlds`` GridMaps, world
``w`` using ``grid[w]`` (the same object may repeat). :class:`MapStack` is the
common view the map-using helpers build from either: the ``M`` distinct maps
padded to one shape, and which map each world uses.

Padding convention (``/work/coord/TEAM.md``, shared with the simulator and the
mission runner): the maps are padded to ``(rows_p, cols_p)`` = (max rows, max
cols) by adding rows at the top (north, higher row indices) and columns at the
right (east, higher column indices); padded cells are obstacles. Every map of a
batch has the same resolution and origin, so a point's cell ``(col, row)`` is
the same in the original and the padded map. Coverage copies of a multi-map
batch are ``(W, R, rows_p, cols_p)`` with padded cells = 100 (:func:`pad_coverage`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from msl_runtime.grid import GridMap

__all__ = ["MapStack", "pad_coverage"]


class MapStack:
    """The distinct maps of a batch, padded, and the map of each world.

    Attributes:
        maps: ``M`` distinct :class:`GridMap` (first-use order over the worlds).
        world_map: ``(W,)`` int64, index into ``maps`` of each world's map.
        free: ``(M, rows_p, cols_p)`` bool, True where a padded map's cell is free.
        shapes: ``(M, 2)`` int64 ``(rows, cols)`` of each map before padding.
        rows_p, cols_p: the padded shape (cells).
        resolution: m per cell (shared); origin: ``(x, y)`` m of cell (0, 0) (shared).
        single: True when every world uses the same map (M == 1): the helpers then
            take their single-map code path, unchanged.

    Raises:
        ValueError: a tuple whose length is not the number of worlds, or maps whose
            resolution or origin differ.
    """

    def __init__(self, grid: GridMap | Sequence[GridMap], n_worlds: int | None = None) -> None:
        if isinstance(grid, GridMap):
            grids: tuple[GridMap, ...] = (grid,)
            world_map = np.zeros(max(int(n_worlds or 1), 1), dtype=np.int64)
        else:
            grids = tuple(grid)
            if not grids:
                raise ValueError("SearchEnv.grid: an empty tuple of maps")
            if n_worlds is not None and len(grids) != int(n_worlds):
                raise ValueError(f"SearchEnv.grid has {len(grids)} maps for {n_worlds} worlds")
            world_map = np.empty(len(grids), dtype=np.int64)
        distinct: list[GridMap] = []
        ids: dict[int, int] = {}
        for w, g in enumerate(grids):
            if not isinstance(g, GridMap):
                raise ValueError(f"SearchEnv.grid[{w}] is not a GridMap: {type(g).__name__}")
            k = ids.get(id(g))
            if k is None:  # a new object: the same content as an earlier map counts as it
                k = next((i for i, d in enumerate(distinct) if d.same_as(g)), len(distinct))
                if k == len(distinct):
                    distinct.append(g)
                ids[id(g)] = k
            if not isinstance(grid, GridMap):
                world_map[w] = k
        g0 = distinct[0]
        for g in distinct[1:]:
            if g.resolution != g0.resolution or g.origin != g0.origin:
                raise ValueError(f"the maps of a batch must share resolution and origin: {g0} "
                                 f"vs {g}")
        self.maps = tuple(distinct)
        self.world_map = world_map
        self.n_worlds = int(world_map.size)
        self.resolution = g0.resolution
        self.origin = g0.origin
        self.shapes = np.array([g.grid.shape for g in distinct], dtype=np.int64)
        self.rows_p, self.cols_p = (int(v) for v in self.shapes.max(axis=0))
        free = np.zeros((len(distinct), self.rows_p, self.cols_p), dtype=bool)
        for m, g in enumerate(distinct):
            free[m, : g.rows, : g.cols] = ~g.grid
        self.free = free
        self.single = len(distinct) == 1
        # free lookups with a one-cell obstacle border, flat per map (is_free)
        self._free_bordered = np.pad(free, ((0, 0), (1, 1), (1, 1)),
                                     constant_values=False).reshape(len(distinct), -1)
        self._hi = np.array([float(self.cols_p), float(self.rows_p)])

    @classmethod
    def from_env(cls, env: object) -> MapStack:
        """The stack of ``env.grid`` for ``env.n_worlds`` worlds (a :class:`SearchEnv`)."""
        return cls(env.grid, env.n_worlds)  # type: ignore[attr-defined]

    @property
    def n_maps(self) -> int:
        """M, the number of distinct maps."""
        return len(self.maps)

    def grid_of(self, w: int) -> GridMap:
        """The (unpadded) map of world ``w``."""
        return self.maps[int(self.world_map[w])]

    def first_world(self, m: int) -> int:
        """The first world using map ``m``."""
        return int(np.flatnonzero(self.world_map == m)[0])

    def is_free(self, xy: np.ndarray, worlds: np.ndarray) -> np.ndarray:
        """``(N, P)`` bool: points ``xy`` (N, P, 2) m lie in a free cell of the map of world
        ``worlds[n]`` (N,); False off the map, in obstacles and for non-finite points
        (the same answers as :meth:`GridMap.is_free` on each unpadded map)."""
        f = (xy[..., :2] - np.asarray(self.origin)) * (1.0 / self.resolution)
        np.fmax(f, -1.0, out=f)
        np.fmin(f, self._hi, out=f)
        np.floor(f, out=f)
        flat = (f[..., 1] * (self.cols_p + 2) + f[..., 0]).astype(np.intp) + (self.cols_p + 3)
        m = self.world_map[np.asarray(worlds, dtype=np.int64)]
        return self._free_bordered[m.reshape(m.shape + (1,) * (flat.ndim - 1)), flat]


def pad_coverage(cov: np.ndarray, rows_p: int, cols_p: int) -> np.ndarray:
    """``(..., rows_p, cols_p)`` int8: coverage maps ``(..., rows, cols)`` padded at the top
    and the right with obstacle cells (100), per the padding convention."""
    rows, cols = cov.shape[-2:]
    width = [(0, 0)] * (cov.ndim - 2) + [(0, rows_p - rows), (0, cols_p - cols)]
    return np.pad(np.asarray(cov, dtype=np.int8), width, constant_values=np.int8(100))
