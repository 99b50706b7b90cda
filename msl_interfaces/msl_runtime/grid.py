"""The one occupancy-grid type of the stack (pure numpy, no ROS messages).

:class:`GridMap` is what every package means by "the map": the simulator's
world, the localization filters, the MDP agent's planner, the search agents'
coverage maps. ``msl_runtime.msgconv`` converts it to and from
``nav_msgs/OccupancyGrid``.

Convention (DESIGN.md "Frames and units", same as ``nav_msgs/OccupancyGrid``):
``grid`` is ``(rows, cols)``, row 0 is the southern-most row, and cell
``(col, row)`` covers ``[ox + col·res, ox + (col+1)·res) × [oy + row·res,
oy + (row+1)·res)`` with ``(ox, oy)`` the origin. Cell *coordinates* are
always ``(col, row)`` (x first, like positions); array *indexing* is
``grid[row, col]``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from msl_runtime.errors import MapError

FloatArray = NDArray[np.float64]


class GridMap:
    """An occupancy grid (read-only once built).

    Parameters
    ----------
    grid:
        ``(rows, cols)`` bool, True = obstacle (or not known to be free); row 0
        is the southern-most row.
    resolution:
        Cell size, metres (> 0).
    origin:
        Map-frame position (m) of the lower-left corner of cell (0, 0).

    Raises
    ------
    MapError: empty grid, no free cell, non-positive resolution, non-finite origin.
    """

    def __init__(
        self, grid: ArrayLike, resolution: float, origin: tuple[float, float] = (0.0, 0.0)
    ) -> None:
        g = np.array(grid, dtype=bool, copy=True)
        if g.ndim != 2 or g.shape[0] < 1 or g.shape[1] < 1:
            raise MapError("map.grid", f"must be a non-empty 2-D array, got {g.shape}")
        resolution = float(resolution)
        if not (math.isfinite(resolution) and resolution > 0.0):
            raise MapError("map.resolution", f"must be > 0, got {resolution}")
        if len(origin) != 2 or not all(math.isfinite(float(o)) for o in origin):
            raise MapError("map.origin", f"must be two finite numbers, got {origin}")
        g.setflags(write=False)
        self.grid: NDArray[np.bool_] = g
        # Free-cell lookup with a one-cell obstacle border, flattened, so that
        # off-map positions need no branch: index clip(cell, -1, n) + 1.
        self._free_padded = np.pad(~g, 1, constant_values=False).ravel()
        self.resolution = resolution
        self.origin = (float(origin[0]), float(origin[1]))
        self.rows, self.cols = g.shape
        self._origin2 = np.array(self.origin)
        self._hi2 = np.array([float(self.cols), float(self.rows)])
        # Flat indices (r * cols + c) of the free cells, for uniform sampling.
        self._free_flat = np.flatnonzero(~g.ravel())
        if self._free_flat.size == 0:
            raise MapError("map.grid", "has no free cell")

    @classmethod
    def from_occupancy(
        cls,
        data: ArrayLike,
        width: int,
        height: int,
        resolution: float,
        origin: tuple[float, float] = (0.0, 0.0),
        threshold: int = 50,
        unknown_is_obstacle: bool = True,
    ) -> GridMap:
        """Build from ``nav_msgs/OccupancyGrid`` data (row-major from the origin cell).

        Cells with a value ``>= threshold`` are obstacles; unknown cells (``< 0``)
        too unless ``unknown_is_obstacle`` is False: by default nothing believes
        in a cell it has no evidence is free.

        Raises:
            MapError: the data size is not ``width × height`` (or see the constructor).
        """
        d = np.asarray(data, dtype=np.int16)
        if width <= 0 or height <= 0 or d.size != width * height:
            raise MapError(
                "map.data", f"has {d.size} cells, expected width*height = {width}*{height}"
            )
        vals = d.reshape(height, width)
        occ = vals >= threshold
        if unknown_is_obstacle:
            occ |= vals < 0
        return cls(occ, resolution, origin)

    # ------------------------------------------------------------ geometry
    @property
    def origin_x(self) -> float:
        """x (m) of the lower-left corner of cell (0, 0)."""
        return self.origin[0]

    @property
    def origin_y(self) -> float:
        """y (m) of the lower-left corner of cell (0, 0)."""
        return self.origin[1]

    @property
    def width(self) -> float:
        """Map width, metres."""
        return self.cols * self.resolution

    @property
    def height(self) -> float:
        """Map height, metres."""
        return self.rows * self.resolution

    @property
    def diagonal(self) -> float:
        """Length of the map's diagonal, metres."""
        return math.hypot(self.width, self.height)

    @property
    def free_mask(self) -> NDArray[np.bool_]:
        """``(rows, cols)`` bool, True where the cell is free."""
        return ~self.grid

    @property
    def free_fraction(self) -> float:
        """Fraction of cells that are free."""
        return self._free_flat.size / self.grid.size

    def same_as(self, other: GridMap | None) -> bool:
        """Same geometry and content."""
        return (other is not None and self.grid.shape == other.grid.shape
                and self.resolution == other.resolution and self.origin == other.origin
                and bool(np.array_equal(self.grid, other.grid)))

    def cell_of(self, xy: ArrayLike) -> NDArray[np.int64]:
        """Cell ``(col, row)`` of positions ``(..., 2)`` m; ``(-1, -1)`` off the map or
        for non-finite input."""
        xy = np.asarray(xy, dtype=float)
        with np.errstate(invalid="ignore"):
            c = np.floor((xy[..., 0] - self.origin[0]) / self.resolution)
            r = np.floor((xy[..., 1] - self.origin[1]) / self.resolution)
            inside = (c >= 0) & (c < self.cols) & (r >= 0) & (r < self.rows)
        out = np.stack([c, r], axis=-1)
        out = np.where(inside[..., None], np.nan_to_num(out, nan=-1.0), -1.0)
        return out.astype(np.int64)

    def cell_at(self, x: float, y: float) -> tuple[int, int] | None:
        """``(col, row)`` of one point (m), None off the map or for non-finite input."""
        if not (math.isfinite(x) and math.isfinite(y)):
            return None
        c = math.floor((x - self.origin[0]) / self.resolution)
        r = math.floor((y - self.origin[1]) / self.resolution)
        if 0 <= r < self.rows and 0 <= c < self.cols:
            return (c, r)
        return None

    def centre(self, col: int, row: int) -> tuple[float, float]:
        """``(x, y)`` m of the centre of cell ``(col, row)``."""
        return (self.origin[0] + (col + 0.5) * self.resolution,
                self.origin[1] + (row + 0.5) * self.resolution)

    def centres(self, cells: ArrayLike) -> FloatArray:
        """``(..., 2)`` m centres of cells ``(..., 2)`` given as ``(col, row)``."""
        cr = np.asarray(cells, dtype=float)
        return self._origin2 + (cr + 0.5) * self.resolution

    def on_map(self, xy: ArrayLike) -> NDArray[np.bool_]:
        """``(...)`` bool: position ``(..., 2)`` lies on the map (free or not)."""
        return self.cell_of(xy)[..., 0] >= 0

    def is_free(self, xy: ArrayLike) -> NDArray[np.bool_]:
        """``(...)`` bool: position ``(..., 2)`` lies in a free cell of the map.

        Extra trailing columns (a yaw) are ignored. False off the map, in
        obstacles and for non-finite positions.
        """
        xy = np.asarray(xy, dtype=float)
        if xy.ndim == 2:  # the hot path: (N, 2) or (N, 3) particles
            q = xy[:, :2].T
            o, hi = self._origin2[:, None], self._hi2[:, None]
        else:
            q = np.moveaxis(xy[..., :2], -1, 0)  # (2, ...) view
            col = (2,) + (1,) * (q.ndim - 1)
            o, hi = self._origin2.reshape(col), self._hi2.reshape(col)
        f = q - o
        f *= 1.0 / self.resolution
        # fmax/fmin send NaN and far-away values to the obstacle border.
        np.fmax(f, -1.0, out=f)
        np.fmin(f, hi, out=f)
        np.floor(f, out=f)
        flat = (f[1] * (self.cols + 2) + f[0]).astype(np.intp)
        flat += self.cols + 3  # (r + 1)·(cols + 2) + (c + 1)
        return self._free_padded[flat]

    def sample_free(self, n: int, rng: np.random.Generator) -> FloatArray:
        """``(n, 2)`` positions uniform over the free area (uniform cell, uniform in it)."""
        flat = self._free_flat[rng.integers(0, self._free_flat.size, size=n)]
        r, c = np.divmod(flat, self.cols)
        u = rng.random((n, 2))
        x = self.origin[0] + (c + u[:, 0]) * self.resolution
        y = self.origin[1] + (r + u[:, 1]) * self.resolution
        return np.stack([x, y], axis=-1)

    def sample_free_poses(self, n: int, rng: np.random.Generator) -> FloatArray:
        """``(n, 3)`` poses uniform over the free area with uniform yaw in ``[-pi, pi)``."""
        out = np.empty((n, 3))
        out[:, :2] = self.sample_free(n, rng)
        out[:, 2] = rng.uniform(-np.pi, np.pi, size=n)
        return out

    def __repr__(self) -> str:
        return (f"GridMap({self.cols}x{self.rows} cells @ {self.resolution} m, "
                f"origin {self.origin})")
