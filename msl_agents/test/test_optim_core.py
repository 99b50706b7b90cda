"""Problem, the ask/tell core and minimize(): budgets, determinism, vectorised calls, errors."""

import numpy as np
import pytest

from msl_agents.errors import AlgorithmConfigError, ObjectiveError, OptimError, ProblemError
from msl_agents.optim import CK, GA, HYB, POLY, PSO, SA, Problem, minimize

ALGOS = {"GA": GA, "POLY": POLY, "CK": CK, "SA": SA, "PSO": PSO, "HYB": HYB}


def sphere(x):
    return np.sum(x**2, axis=1)


def sphere_problem(d=2):
    return Problem(sphere, lower=np.full(d, -5.0), upper=np.full(d, 5.0), name="sphere")


# --------------------------------------------------------------------------- Problem
def test_problem_rejects_inverted_bounds_naming_the_variable():
    with pytest.raises(ProblemError) as e:
        Problem(sphere, lower=[0, 1], upper=[1, 1])
    assert e.value.field == "upper[1]"


def test_problem_rejects_mismatched_and_infinite_bounds():
    with pytest.raises(ProblemError):
        Problem(sphere, lower=[0, 0], upper=[1, 1, 1])
    with pytest.raises(ProblemError):
        Problem(sphere, lower=[0, -np.inf], upper=[1, 1])


def test_problem_evaluate_checks_shape_and_maps_nan_to_inf():
    p = Problem(lambda x: np.where(x[:, 0] > 0, np.nan, 1.0), lower=[-1, -1], upper=[1, 1])
    f = p.evaluate(np.array([[0.5, 0], [-0.5, 0]]))
    assert f[0] == np.inf and f[1] == 1.0
    bad = Problem(lambda x: np.zeros((x.shape[0], 3)), lower=[-1, -1], upper=[1, 1])
    with pytest.raises(ObjectiveError):
        bad.evaluate(np.zeros((4, 2)))
    with pytest.raises(ObjectiveError):
        p.evaluate(np.zeros((4, 3)))


# --------------------------------------------------------------------------- budgets
@pytest.mark.parametrize("name", list(ALGOS))
@pytest.mark.parametrize("budget", [1, 37, 1234])
def test_minimize_stops_exactly_at_the_budget(name, budget):
    res = minimize(sphere_problem(), ALGOS[name](), budget, np.random.default_rng(3))
    assert res.n_evals == budget
    assert res.stop == "budget"
    assert res.history.shape == (budget,)
    assert np.all(np.diff(res.history) <= 0)
    assert res.history[-1] == res.f
    assert sphere(res.x[None])[0] == pytest.approx(res.f)


@pytest.mark.parametrize("name", list(ALGOS))
def test_same_seed_gives_the_same_run_and_another_seed_another(name):
    p = sphere_problem(3)
    a = minimize(p, ALGOS[name](), 800, np.random.default_rng(11))
    b = minimize(p, ALGOS[name](), 800, np.random.default_rng(11))
    c = minimize(p, ALGOS[name](), 800, np.random.default_rng(12))
    np.testing.assert_array_equal(a.history, b.history)
    np.testing.assert_array_equal(a.x, b.x)
    assert not np.array_equal(a.history, c.history)


@pytest.mark.parametrize("name", list(ALGOS))
def test_algorithms_never_touch_global_random_state(name):
    np.random.seed(0)  # noqa: NPY002 - the legacy global state is what we watch
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    minimize(sphere_problem(), ALGOS[name](), 300, np.random.default_rng(0))
    np.testing.assert_array_equal(np.random.get_state()[1], before)  # noqa: NPY002


@pytest.mark.parametrize("name", ["GA", "POLY", "SA", "PSO"])
def test_objective_receives_the_whole_population_in_one_call(name):
    shapes = []

    def obj(x):
        shapes.append(x.shape)
        return sphere(x)

    p = Problem(obj, lower=np.full(162, -1.0), upper=np.full(162, 1.0))
    minimize(p, ALGOS[name](), 500, np.random.default_rng(0))
    assert shapes[0] == (50, 162)
    assert all(s[1] == 162 for s in shapes)
    # whole generations per call (GA/POLY re-evaluate only the 46 children, the 4 elites
    # keep their values); only the last call is cut to the remaining budget
    assert all(s[0] in (46, 50) for s in shapes[:-1])
    assert sum(s[0] for s in shapes) == 500
    assert len(shapes) <= 11


def test_target_stops_the_run_early():
    res = minimize(sphere_problem(), PSO(), 20000, np.random.default_rng(0), target=1e-3)
    assert res.stop == "target"
    assert res.f <= 1e-3
    assert res.n_evals < 20000
    assert res.evals_to_reach(1e-3) <= res.n_evals


# --------------------------------------------------------------------------- errors
def test_minimize_rejects_a_legacy_random_state_and_bad_budgets():
    with pytest.raises(AlgorithmConfigError) as e:
        minimize(sphere_problem(), GA(), 100, np.random.RandomState(0))
    assert e.value.field == "rng"
    with pytest.raises(AlgorithmConfigError):
        minimize(sphere_problem(), GA(), 0, np.random.default_rng(0))
    with pytest.raises(AlgorithmConfigError):
        minimize(sphere_problem(), GA(), 10.5, np.random.default_rng(0))


def test_ask_tell_misuse_raises():
    ga = GA(pop_size=6)
    with pytest.raises(OptimError):
        ga.ask()
    ga.setup(sphere_problem(), np.random.default_rng(0))
    x = ga.ask()
    assert ga.ask() is x  # asking twice returns the same batch
    with pytest.raises(OptimError):
        ga.tell(x[:3], sphere(x[:3]))
    with pytest.raises(ObjectiveError):
        ga.tell(x, sphere(x)[:3])
    ga.tell(x, sphere(x))
    with pytest.raises(OptimError):
        ga.tell(x, sphere(x))


def test_ask_tell_loop_matches_minimize():
    p = sphere_problem()
    ga = GA().setup(p, np.random.default_rng(5), budget=1000)
    used = 0
    while used < 1000:
        x = ga.ask()
        if used + len(x) > 1000:
            break
        ga.tell(x, p.evaluate(x))
        used += len(x)
    res = minimize(p, GA(), 1000, np.random.default_rng(5))
    assert ga.best_f >= res.f  # minimize also counts the final partial batch
    assert ga.n_evals == used


def test_single_objective_algorithms_reject_multi_objective_problems():
    p = Problem(lambda x: np.column_stack([x[:, 0], x[:, 1]]), lower=[0, 0], upper=[1, 1], n_obj=2)
    with pytest.raises(AlgorithmConfigError):
        minimize(p, GA(), 100, np.random.default_rng(0))


def test_invalid_parameters_name_the_field():
    with pytest.raises(AlgorithmConfigError) as e:
        GA(pop_size=1)
    assert e.value.field == "pop_size"
    with pytest.raises(AlgorithmConfigError) as e:
        CK(pa=1.5)
    assert e.value.field == "pa"
    with pytest.raises(AlgorithmConfigError) as e:
        HYB(mode="sideways")
    assert e.value.field == "mode"
    with pytest.raises(AlgorithmConfigError):
        POLY(polygamy=None)


def test_initial_population_is_used_and_padded():
    p = sphere_problem()
    start = np.zeros((3, 2))
    res = minimize(p, GA(initial=start), 50, np.random.default_rng(0))
    assert res.f == 0.0
    assert res.evals_to_reach(0.0) == 1


def test_package_docstring_example_runs():
    import doctest

    import msl_agents.optim

    assert doctest.testmod(msl_agents.optim).failed == 0
