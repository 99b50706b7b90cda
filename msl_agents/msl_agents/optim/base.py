"""The ask/tell core shared by every optimizer.

An algorithm is configured by its constructor (plain parameters and operator objects, so it
pickles and can be shipped to a process pool), then bound to a problem by :meth:`setup`.
After that, :meth:`ask` returns a batch of candidates ``(k, d)`` and :meth:`tell` takes
their objective values; nothing else is needed to drive it, so an outer loop can evaluate a
batch any way it likes (a batch simulation, a process pool, ...).

Internally each algorithm is written as a Python generator (``_run``) that yields the
candidates it wants evaluated and receives their values: ``f = yield x``. This keeps
multi-phase algorithms (cuckoo search's two evaluations per generation, the hybrid's
schedules of sub-epochs) as straight-line code while exposing a stepwise interface.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import Any

import numpy as np

from msl_agents.errors import AlgorithmConfigError, ObjectiveError, OptimError
from msl_agents.optim.problem import Problem

__all__ = ["Algorithm", "Evaluate", "check_int", "check_prob", "check_rng"]

#: The generator type of an algorithm's body: yields ``(k, d)`` candidates, receives their
#: values (``(k,)`` or ``(k, m)``), returns nothing.
Evaluate = Generator[np.ndarray, np.ndarray, Any]


def check_rng(rng: object) -> np.random.Generator:
    """Return ``rng`` if it is a :class:`numpy.random.Generator`, else raise."""
    if not isinstance(rng, np.random.Generator):
        raise AlgorithmConfigError(
            "rng", f"must be a numpy.random.Generator, got {type(rng).__name__}"
        )
    return rng


def check_int(name: str, value: object, minimum: int, maximum: int | None = None) -> int:
    """``value`` as an int within ``[minimum, maximum]``, else AlgorithmConfigError."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise AlgorithmConfigError(name, f"must be an integer, got {value!r}")
    v = int(value)
    if v < minimum or (maximum is not None and v > maximum):
        hi = "" if maximum is None else f" and <= {maximum}"
        raise AlgorithmConfigError(name, f"must be >= {minimum}{hi}, got {v}")
    return v


def check_prob(name: str, value: object) -> float:
    """``value`` as a float in [0, 1], else AlgorithmConfigError."""
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise AlgorithmConfigError(name, f"must be a number in [0, 1], got {value!r}") from None
    if not 0.0 <= v <= 1.0:
        raise AlgorithmConfigError(name, f"must be in [0, 1], got {v}")
    return v


class Algorithm:
    """Base class of the ask/tell optimizers.

    Subclasses implement :meth:`_run` as a generator. The base class tracks the number of
    evaluations told, the best point (single objective) and whether the algorithm has
    finished (its generator returned: e.g. the hybrid after its 50 major epochs).
    """

    #: Short label used in benchmark tables.
    name: str = "ALG"

    def __init__(self) -> None:
        self._gen: Evaluate | None = None
        self._pending: np.ndarray | None = None
        self.problem: Problem | None = None
        self.rng: np.random.Generator | None = None
        self.budget: int | None = None
        self.n_evals = 0
        self.best_x: np.ndarray | None = None
        self.best_f = np.inf
        self.done = False
        #: Algorithm-specific run information (e.g. the hybrid's winning orderings).
        self.info: dict[str, Any] = {}

    # ------------------------------------------------------------------ public interface
    def setup(
        self, problem: Problem, rng: np.random.Generator, budget: int | None = None
    ) -> Algorithm:
        """Bind to ``problem`` and reset all state. ``budget`` (evaluations) is an optional
        hint some algorithms use for their schedules (simulated annealing's cooling); the
        algorithm never stops itself because of it. Returns ``self``."""
        if not isinstance(problem, Problem):
            raise AlgorithmConfigError("problem", "must be a msl_agents.optim.Problem")
        self.problem = problem
        self.rng = check_rng(rng)
        self.budget = None if budget is None else check_int("budget", budget, 1)
        self.n_evals = 0
        self.best_x = None
        self.best_f = np.inf
        self.done = False
        self.info = {}
        self._check_problem(problem)
        self._gen = self._run()
        self._advance(None)
        return self

    def ask(self) -> np.ndarray:
        """The next batch of candidates to evaluate, shape ``(k, d)`` (``k`` >= 1).

        Calling ``ask`` again before ``tell`` returns the same batch."""
        if self._gen is None:
            raise OptimError(f"{self.name}: call setup() before ask()")
        if self.done or self._pending is None:
            raise OptimError(f"{self.name}: the algorithm has finished; nothing to ask")
        return self._pending

    def tell(self, x: np.ndarray, f: np.ndarray) -> None:
        """Report the objective values ``f`` (``(k,)``, or ``(k, m)`` for multi-objective)
        of the batch ``x`` returned by the last :meth:`ask`."""
        if self._pending is None:
            raise OptimError(f"{self.name}: tell() without a pending ask()")
        x = np.asarray(x, dtype=float)
        if x.shape != self._pending.shape:
            raise OptimError(
                f"{self.name}: told {x.shape} candidates, asked {self._pending.shape}"
            )
        assert self.problem is not None
        f = np.asarray(f, dtype=float)
        want = (x.shape[0],) if self.problem.n_obj == 1 else (x.shape[0], self.problem.n_obj)
        if f.shape != want:
            raise ObjectiveError(f"{self.name}: values of shape {f.shape}, expected {want}")
        if np.isnan(f).any():
            f = np.where(np.isnan(f), np.inf, f)
        self.n_evals += x.shape[0]
        if self.problem.n_obj == 1:
            i = f.argmin()
            if f[i] < self.best_f:
                self.best_f = float(f[i])
                self.best_x = x[i].copy()
        self._advance(f)

    # ------------------------------------------------------------------ for subclasses
    def _run(self) -> Evaluate:  # pragma: no cover - abstract
        raise NotImplementedError
        yield np.empty((0, 0))

    def _check_problem(self, problem: Problem) -> None:
        """Reject problems the algorithm cannot handle (default: single objective only)."""
        if problem.n_obj != 1:
            raise AlgorithmConfigError(
                "problem.n_obj", f"{self.name} minimises one objective, got {problem.n_obj}"
            )

    # ------------------------------------------------------------------ internals
    def _advance(self, f: np.ndarray | None) -> None:
        assert self._gen is not None
        self._pending = None
        try:
            x = next(self._gen) if f is None else self._gen.send(f)
        except StopIteration:
            self.done = True
            return
        x = np.asarray(x, dtype=float)
        if x.ndim != 2 or x.shape[0] == 0:
            raise OptimError(f"{self.name}: internal error, asked for {x.shape} candidates")
        self._pending = x
