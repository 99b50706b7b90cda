"""The 30 benchmark functions and ZDT1-3: optima, vectorisation, domains."""

import numpy as np
import pytest

from msl_agents.benchfuncs import FUNCTIONS, get_function, zdt1, zdt2, zdt3, zdt_problem

KEYS = [f.key for f in FUNCTIONS]


def test_there_are_thirty_functions_in_table_order():
    assert KEYS == [f"F{i}" for i in range(1, 31)]


@pytest.mark.parametrize("key", KEYS)
def test_every_listed_minimiser_attains_f_opt(key):
    bf = get_function(key)
    x = np.array(bf.x_opt, dtype=float)
    assert np.all(x >= np.array(bf.lower) - 1e-12) and np.all(x <= np.array(bf.upper) + 1e-12)
    f = bf(x)
    tol = 1e-6 * max(1.0, abs(bf.f_opt))
    np.testing.assert_allclose(f, bf.f_opt, rtol=0, atol=tol)


@pytest.mark.parametrize("key", KEYS)
def test_function_is_vectorised_and_matches_row_by_row(key):
    bf = get_function(key)
    rng = np.random.default_rng(1)
    x = bf.lower + rng.random((64, 2)) * (np.array(bf.upper) - np.array(bf.lower))
    f = bf(x)
    assert f.shape == (64,) and f.dtype == np.float64
    rows = np.array([bf(x[i : i + 1])[0] for i in range(64)])
    np.testing.assert_array_equal(f, rows)


@pytest.mark.parametrize("key", KEYS)
def test_no_grid_point_is_below_f_opt(key):
    bf = get_function(key)
    g1 = np.linspace(bf.lower[0], bf.upper[0], 301)
    g2 = np.linspace(bf.lower[1], bf.upper[1], 301)
    xx, yy = np.meshgrid(g1, g2)
    f = bf(np.column_stack([xx.ravel(), yy.ravel()]))
    assert np.all(np.isfinite(f))
    assert f.min() >= bf.f_opt - 1e-6 * max(1.0, abs(bf.f_opt))


def test_damavandi_evaluates_the_limit_at_its_minimiser_and_on_its_axes():
    bf = get_function("F30")
    f = bf(np.array([[2.0, 2.0], [2.0, 7.0], [7.0, 2.0]]))
    assert f[0] == 0.0
    assert np.all(np.isfinite(f))


def test_tolerance_is_relative_for_large_optima():
    assert get_function("F14").tolerance == pytest.approx(1e-4 * 24776.518342)
    assert get_function("F3").tolerance == 1e-4


def test_problem_carries_bounds_and_optimum():
    p = get_function("F28").problem()
    np.testing.assert_array_equal(p.lower, [-1, -1])
    np.testing.assert_array_equal(p.upper, [2, 1])
    assert p.f_opt == pytest.approx(-2.0218068)
    assert p.dim == 2


def test_unknown_function_key_raises():
    with pytest.raises(KeyError):
        get_function("F31")


def test_zdt_fronts_on_the_optimal_set():
    f1 = np.linspace(0, 1, 11)
    x = np.zeros((11, 30))
    x[:, 0] = f1
    np.testing.assert_allclose(zdt1(x), np.column_stack([f1, 1 - np.sqrt(f1)]))
    np.testing.assert_allclose(zdt2(x), np.column_stack([f1, 1 - f1**2]))
    h = 1 - np.sqrt(f1) - f1 * np.sin(10 * np.pi * f1)
    np.testing.assert_allclose(zdt3(x), np.column_stack([f1, h]))
    assert zdt_problem(1).n_obj == 2 and zdt_problem(3).dim == 30
