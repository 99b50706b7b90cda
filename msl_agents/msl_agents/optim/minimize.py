"""``minimize``: drive any ask/tell algorithm on a problem to an exact evaluation budget."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from msl_agents.errors import AlgorithmConfigError
from msl_agents.optim.base import Algorithm, check_int, check_rng
from msl_agents.optim.problem import Problem

__all__ = ["OptimResult", "minimize"]


@dataclass
class OptimResult:
    """Outcome of :func:`minimize`.

    Single objective: ``x`` (d,) is the best point, ``f`` its value, ``history`` (n_evals,)
    the best value seen after each evaluation (non-increasing). Multi-objective: ``x``
    (k, d) and ``f`` (k, m) are the final non-dominated set, ``history`` is ``None``.
    ``stop`` is ``"budget"``, ``"target"`` or ``"finished"`` (the algorithm ended itself).
    """

    x: np.ndarray
    f: Any
    n_evals: int
    history: np.ndarray | None
    stop: str
    algorithm: str
    info: dict[str, Any] = field(default_factory=dict)

    def evals_to_reach(self, level: float) -> int | None:
        """Evaluations until the best value first was ``<= level`` (None if never)."""
        if self.history is None:
            raise ValueError("evals_to_reach needs a single-objective result")
        hit = np.flatnonzero(self.history <= level)
        return int(hit[0]) + 1 if hit.size else None


def minimize(
    problem: Problem,
    algorithm: Algorithm,
    budget: int,
    rng: np.random.Generator,
    *,
    target: float | None = None,
) -> OptimResult:
    """Minimise ``problem`` with ``algorithm`` using exactly ``budget`` evaluations at most.

    The algorithm is set up on ``problem`` with ``rng`` (every random draw comes from it)
    and driven by ask/tell. When the next batch would exceed the budget, only its first
    ``budget − used`` candidates are evaluated (they count for the best point and the
    history) and the run stops, so ``n_evals == budget`` unless the algorithm finished
    itself or the best value reached ``target`` (checked after each batch).

    Returns an :class:`OptimResult`. Raises :class:`~msl_agents.errors.AlgorithmConfigError`
    for a non-positive budget or a ``rng`` that is not a ``numpy.random.Generator``.
    """
    budget = check_int("budget", budget, 1)
    rng = check_rng(rng)
    if not isinstance(algorithm, Algorithm):
        raise AlgorithmConfigError("algorithm", "must be an msl_agents.optim Algorithm")
    algorithm.setup(problem, rng, budget)
    single = problem.n_obj == 1
    used = 0
    chunks: list[np.ndarray] = []
    best_f = np.inf
    best_x: np.ndarray | None = None
    stop = "finished"
    while not algorithm.done:
        x = algorithm.ask()
        room = budget - used
        if x.shape[0] > room:
            part = x[:room]
            fp = problem.evaluate(part)
            used += room
            if single:
                chunks.append(fp)
                i = fp.argmin()
                if fp[i] < best_f:
                    best_f, best_x = float(fp[i]), part[i].copy()
            stop = "budget"
            break
        fx = problem.evaluate(x)
        used += x.shape[0]
        algorithm.tell(x, fx)
        if single:
            chunks.append(fx)
            if algorithm.best_f < best_f:  # tell() tracks the best told point
                best_f, best_x = algorithm.best_f, algorithm.best_x
            if target is not None and best_f <= target:
                stop = "target"
                break
        if used >= budget:
            stop = "budget"
            break
    if single:
        history = np.minimum.accumulate(np.concatenate(chunks)) if chunks else np.empty(0)
        assert best_x is not None or used == 0
        return OptimResult(
            x=best_x if best_x is not None else np.full(problem.dim, np.nan),
            f=best_f,
            n_evals=used,
            history=history,
            stop=stop,
            algorithm=algorithm.name,
            info=dict(algorithm.info),
        )
    px, pf = algorithm.pareto()  # type: ignore[attr-defined]
    return OptimResult(
        x=px, f=pf, n_evals=used, history=None, stop=stop, algorithm=algorithm.name,
        info=dict(algorithm.info),
    )
