"""msl_runtime.grid.GridMap and msl_runtime.geometry.wrap_angle."""

import math

import numpy as np
import pytest

from msl_runtime.errors import MapError
from msl_runtime.geometry import wrap_angle, wrap_scalar
from msl_runtime.grid import GridMap


def test_cells_are_col_row_and_index_the_array_as_row_col():
    g = np.zeros((3, 4), bool)
    g[2, 1] = True  # row 2 (north), col 1
    m = GridMap(g, 0.5, origin=(-1.0, 2.0))
    assert m.cell_at(-0.7, 3.2) == (0, 2)
    assert m.cell_at(-0.2, 3.2) == (1, 2) and m.grid[2, 1]
    np.testing.assert_array_equal(m.cell_of([[-0.2, 3.2], [5.0, 5.0]]), [[1, 2], [-1, -1]])
    assert m.cell_at(math.nan, 0.0) is None
    assert m.centre(1, 2) == (-0.25, 3.25)
    np.testing.assert_allclose(m.centres([[1, 2]]), [[-0.25, 3.25]])
    assert not m.is_free([[-0.2, 3.2]])[0] and m.is_free([[-0.7, 3.2]])[0]
    assert not m.is_free([[math.nan, 0.0]])[0]


def grid_with_wall() -> GridMap:
    grid = np.zeros((4, 5), dtype=bool)  # 4 rows (y), 5 cols (x)
    grid[0, 2] = True  # cell (c=2, r=0): x in [2, 3), y in [0, 1) — the southern row
    return GridMap(grid, 1.0)


def test_map_cell_convention_row_zero_is_south() -> None:
    m = grid_with_wall()
    assert not m.is_free([2.5, 0.5])
    assert m.is_free([2.5, 3.5])  # northern-most row of the same column is free
    np.testing.assert_array_equal(
        m.cell_of([[2.5, 0.5], [4.99, 3.99], [5.0, 1.0]]), [[2, 0], [4, 3], [-1, -1]]
    )


def test_off_map_and_non_finite_positions_are_not_free() -> None:
    m = GridMap(np.zeros((3, 3), bool), 0.5, origin=(-1.0, 2.0))
    xy = np.array([[-0.9, 2.1], [0.49, 3.49], [-1.01, 2.5], [0.0, 3.5], [np.nan, 2.5], [1e9, 3]])
    np.testing.assert_array_equal(m.is_free(xy), [True, True, False, False, False, False])


def test_occupancy_grid_unknown_cells_are_not_free() -> None:
    m = GridMap.from_occupancy([0, 100, -1, 0, 0, 0], width=3, height=2, resolution=1.0)
    np.testing.assert_array_equal(m.grid, [[False, True, True], [False, False, False]])
    with pytest.raises(MapError, match="map.data"):
        GridMap.from_occupancy([0, 0, 0], width=2, height=2, resolution=1.0)


def test_uniform_samples_lie_in_free_cells() -> None:
    m = grid_with_wall()
    xy = m.sample_free(5000, np.random.default_rng(0))
    assert m.is_free(xy).all()
    # 19 free cells of 20: each free cell gets ~1/19 of the samples
    counts = np.bincount(m.cell_of(xy)[:, 1] * 5 + m.cell_of(xy)[:, 0], minlength=20)
    assert counts[2] == 0
    assert counts[np.arange(20) != 2].min() > 5000 / 19 * 0.7


def test_sampling_stays_in_free_cells():
    g = np.ones((5, 5), bool)
    g[2, 1:4] = False
    m = GridMap(g, 1.0)
    p = m.sample_free_poses(500, np.random.default_rng(0))
    assert m.is_free(p).all() and p.shape == (500, 3)


@pytest.mark.parametrize("args", [(np.zeros((0, 3)), 1.0), (np.zeros((2, 2)), 0.0),
                                  (np.ones((2, 2)), 1.0), (np.zeros((2, 2)), 1.0, (0.0, math.inf))])
def test_bad_grids_are_rejected(args):
    with pytest.raises(MapError):
        GridMap(*args)


def test_wrap_angle_is_half_open_and_identity_inside():
    a = np.array([-math.pi, math.pi, 3 * math.pi, -3 * math.pi, 0.3, 7.0, -7.0])
    w = wrap_angle(a)
    assert np.all((w > -math.pi) & (w <= math.pi))
    assert w[4] == 0.3 and w[1] == math.pi and w[0] == math.pi
    inside = np.random.default_rng(1).uniform(-math.pi, math.pi, 1000)
    inside = inside[inside > -math.pi]
    assert np.array_equal(wrap_angle(inside), inside)
    for v in np.random.default_rng(2).uniform(-40, 40, 1000):
        assert math.isclose(wrap_scalar(float(v)), float(wrap_angle(v)), abs_tol=1e-12)
