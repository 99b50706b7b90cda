"""Map helpers of scenario files: map text, cells, free regions, robot placement."""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from msl_sim.errors import ScenarioError

#: Map characters (``spec`` re-exports them): obstacle and free cell.
OBSTACLE_CHAR = "#"
FREE_CHAR = "."


def parse_map(text: str, field: str = "world.map", origin: str | None = None) -> tuple[str, ...]:
    """Split map text into rows (file order), checking it is rectangular and uses ``#``/``.``.

    Leading/trailing blank lines and trailing whitespace on each line are
    ignored. Raises :class:`ScenarioError` for an empty or ragged map or an
    unknown character.
    """
    lines = [ln.rstrip() for ln in text.splitlines()]
    while lines and not lines[0]:
        lines.pop(0)
    while lines and not lines[-1]:
        lines.pop()
    if not lines:
        raise ScenarioError(field, "the map is empty", origin)
    width = len(lines[0])
    for i, ln in enumerate(lines):
        if len(ln) != width:
            raise ScenarioError(
                field,
                f"ragged map: line {i + 1} has {len(ln)} characters, line 1 has {width}",
                origin,
            )
        for j, ch in enumerate(ln):
            if ch not in (OBSTACLE_CHAR, FREE_CHAR):
                raise ScenarioError(
                    field,
                    f"unknown map character {ch!r} at line {i + 1}, column {j + 1} "
                    f"(use '{OBSTACLE_CHAR}' for obstacles, '{FREE_CHAR}' for free cells)",
                    origin,
                )
    return tuple(lines)


def cell_index(grid: np.ndarray, resolution: float, x: float, y: float) -> tuple[int, int] | None:
    """(col, row) of the cell holding point (x, y) in m, or None off the map."""
    rows, cols = grid.shape
    if not (0.0 <= x < cols * resolution and 0.0 <= y < rows * resolution):
        return None
    c, r = math.floor(x / resolution), math.floor(y / resolution)
    return min(c, cols - 1), min(r, rows - 1)


def free_region(grid: np.ndarray, col: int, row: int) -> np.ndarray:
    """(rows, cols) bool: the 4-connected free region containing cell (col, row)."""
    labels, _ = ndimage.label(~grid)  # default structure = 4-connectivity
    lab = labels[row, col]
    if lab == 0:
        return np.zeros_like(grid, dtype=bool)
    return labels == lab


def spread_poses(
    grid: np.ndarray,
    resolution: float,
    start: tuple[float, float, float],
    n: int,
    min_separation: float,
) -> np.ndarray:
    """Place ``n`` robots around one start pose, at least ``min_separation`` m apart.

    Robot 0 sits at ``start``; the others go, greedily and deterministically,
    to the centres of the free cells of the start's 4-connected region nearest
    to the start (ties broken by row, then column) that keep the separation.
    All keep the start yaw. Returns (n, 3); raises ``ValueError`` if the region
    is too small.
    """
    x0, y0, yaw0 = (float(v) for v in start)
    cell = cell_index(grid, resolution, x0, y0)
    if cell is None or grid[cell[1], cell[0]]:
        raise ValueError(f"start ({x0:g}, {y0:g}) is not in a free cell")
    poses = [(x0, y0, yaw0)]
    if n > 1:
        region = free_region(grid, *cell)
        rr, cc = np.nonzero(region)
        cx, cy = (cc + 0.5) * resolution, (rr + 0.5) * resolution
        d = np.hypot(cx - x0, cy - y0)
        order = np.lexsort((cc, rr, np.round(d, 9)))
        sep = min_separation + 1e-9
        for k in order:
            if len(poses) == n:
                break
            px, py = float(cx[k]), float(cy[k])
            if all(math.hypot(px - q[0], py - q[1]) >= sep for q in poses):
                poses.append((px, py, yaw0))
    if len(poses) < n:
        raise ValueError(
            f"cannot place {n} robots at least {min_separation:g} m apart around "
            f"({x0:g}, {y0:g}): the free region is too small"
        )
    return np.array(poses[:n], dtype=float)
