"""HYB, the thesis's hybrid framework (§4.2, Table 4.1, Fig. 4.1, ``Cga::Epoch4Major`` and
``UpdateFitnessScoresMajor`` in Addendum B).

A *schedule* is a chromosome ``[ordering, k1, k2, k3]``: one of the 3! = 6 orderings of
the metaheuristics GA, POLY and CK, and a sub-epoch count in ``[0, 5]`` for each position
(so at most 15 sub-epochs; a sub-epoch is one generation of that metaheuristic on the
working population of ``pop_size`` = 50 members). A population of ``n_schedules``
schedules evolves by major epochs:

1. every schedule drives the working population through its sub-epochs;
2. schedules are ranked by the best value they reach (ties: fewer evaluations first);
3. the best ``n_elite`` = 5 survive unchanged; the rest of the next generation are
   tournament-selected schedules (size 3, on rank) whose ordering and counts mutate
   gene-wise with probability ``schedule_mutation`` (no crossover, §4.2);
4. stop after ``max_major`` = 50 major epochs, when the best value reaches ``target``, or
   when the caller's evaluation budget runs out.

How a schedule drives the working population (``mode``):

- ``"merge"`` (default): every schedule of a major epoch starts from the same working
  population (so schedules are compared on the same task); the next working population is
  the best ``pop_size`` distinct members of everything the schedules produced (so no
  evaluation is wasted; copies are dropped because every branch carries the same elites).
- ``"branch"``: as merge, but the population of the top-ranked schedule alone becomes the
  next working population (the other schedules' evaluations only rank them).
- ``"chain"``: schedules run one after another, each continuing from the population the
  previous one left; its score is the best value at the end of its turn.
- ``"restart"``: as the thesis's code (``ResetVariables`` after every schedule): each
  schedule starts from a fresh random population.

On the 30 benchmark functions at 25,000 evaluations (10 runs each) merge solved 26 in the
median run, branch 21 (see ``docs/optbench.md``), hence the default.

The thesis's code scores a schedule with the global best so far (``m_dBestFitnessScore``
is overwritten by ``m_dGlobal_best``), which makes every later schedule look at least as
good as the earlier ones; we score each schedule by what it reached itself.

``info["winning_orderings"]`` lists the ordering of the top-ranked schedule of every major
epoch (the thesis's ``icount0..5``); ``info["best_ordering"]`` is the ordering of the
schedule during which the run's best value was found (Fig. 4.2).
"""

from __future__ import annotations

import numpy as np

from msl_agents.errors import AlgorithmConfigError
from msl_agents.optim.base import Algorithm, Evaluate, check_int, check_prob
from msl_agents.optim.cuckoo import cuckoo_generation
from msl_agents.optim.ga import GAOperators, ga_generation
from msl_agents.optim.operators import initial_population, randint

__all__ = ["HYB", "ORDERINGS", "ordering_label"]

#: The 3! orderings, indexed as in the thesis's code (``vBits[0]`` 0..5).
ORDERINGS: tuple[tuple[str, str, str], ...] = (
    ("GA", "POLY", "CK"),
    ("GA", "CK", "POLY"),
    ("POLY", "GA", "CK"),
    ("POLY", "CK", "GA"),
    ("CK", "GA", "POLY"),
    ("CK", "POLY", "GA"),
)

_MODES = ("branch", "chain", "restart", "merge")


def _best_unique(x: np.ndarray, f: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``n`` best distinct rows of ``x`` (copies only when fewer than n are distinct).

    Every branch starts from the same population and keeps its elites, so the union holds
    many copies of the same points; keeping copies would collapse the working population
    onto a few points (and cuckoo search's step, proportional to the distance to the best,
    to zero)."""
    _, first = np.unique(x, axis=0, return_index=True)
    order = first[np.argsort(f[first], kind="stable")]
    if order.size < n:
        rest = np.setdiff1d(np.arange(f.size), order, assume_unique=True)
        order = np.concatenate([order, rest[np.argsort(f[rest], kind="stable")]])
    keep = order[:n]
    return x[keep], f[keep]


def ordering_label(index: int) -> str:
    """``"GA, POLY, CK"`` for ordering ``index`` (0..5)."""
    return ", ".join(ORDERINGS[index])


class HYB(Algorithm):
    """The hybrid GA/POLY/CK framework. See the module docstring for the procedure.

    Parameters: ``pop_size`` (working population, 50), ``n_schedules`` (10),
    ``n_elite`` (5), ``tournament`` (3), ``schedule_mutation`` (0.2 per gene),
    ``max_count`` (5), ``max_major`` (50), ``mode`` ("merge"), ``target`` (stop when the
    best value is <= target; None), ``ga`` (:class:`~msl_agents.optim.ga.GAOperators` for
    the GA and POLY sub-epochs), ``ck_alpha``/``ck_beta``/``ck_pa`` (cuckoo search), and
    ``initial`` (optional starting points).
    """

    name = "HYB"

    def __init__(
        self,
        pop_size: int = 50,
        n_schedules: int = 10,
        n_elite: int = 5,
        tournament: int = 3,
        schedule_mutation: float = 0.2,
        max_count: int = 5,
        max_major: int = 50,
        mode: str = "merge",
        target: float | None = None,
        ga: GAOperators | None = None,
        ck_alpha: float = 0.01,
        ck_beta: float = 1.5,
        ck_pa: float = 0.25,
        initial: np.ndarray | None = None,
    ) -> None:
        super().__init__()
        self.pop_size = check_int("pop_size", pop_size, 2)
        self.n_schedules = check_int("n_schedules", n_schedules, 1)
        self.n_elite = check_int("n_elite", n_elite, 0, self.n_schedules)
        self.tournament = check_int("tournament", tournament, 1)
        self.schedule_mutation = check_prob("schedule_mutation", schedule_mutation)
        self.max_count = check_int("max_count", max_count, 1)
        self.max_major = check_int("max_major", max_major, 1)
        if mode not in _MODES:
            raise AlgorithmConfigError("mode", f"must be one of {_MODES}, got {mode!r}")
        self.mode = mode
        self.target = None if target is None else float(target)
        self.ga = ga or GAOperators()
        self.ck_alpha = float(ck_alpha)
        self.ck_beta = float(ck_beta)
        self.ck_pa = check_prob("ck_pa", ck_pa)
        self.initial = initial

    # ----------------------------------------------------------------- schedules
    def _random_schedules(self, n: int) -> np.ndarray:
        rng = self.rng
        assert rng is not None
        s = np.empty((n, 4), dtype=np.int64)
        s[:, 0] = rng.integers(0, len(ORDERINGS), size=n)
        s[:, 1:] = rng.integers(0, self.max_count + 1, size=(n, 3))
        return s

    def _next_schedules(self, sched: np.ndarray, order: np.ndarray) -> np.ndarray:
        """Elitism + tournament selection on rank + gene-wise mutation (no crossover)."""
        rng = self.rng
        assert rng is not None
        p = sched.shape[0]
        rank = np.empty(p, dtype=np.int64)
        rank[order] = np.arange(p)
        elite = sched[order[: self.n_elite]]
        n_child = p - elite.shape[0]
        cand = randint(rng, p, (n_child, self.tournament))
        winners = cand[np.arange(n_child), np.argmin(rank[cand], axis=1)]
        children = sched[winners].copy()
        fresh = self._random_schedules(n_child)
        mask = rng.random(children.shape) < self.schedule_mutation
        children = np.where(mask, fresh, children)
        return np.concatenate([elite, children], axis=0)

    # ----------------------------------------------------------------- sub-epochs
    def _sub_epoch(self, alg: str, x: np.ndarray, f: np.ndarray, gen: int) -> Evaluate:
        p = self.problem
        assert p is not None and self.rng is not None
        if alg == "CK":
            return (
                yield from cuckoo_generation(
                    x, f, p.lower, p.upper, self.rng, self.ck_alpha, self.ck_beta, self.ck_pa
                )
            )
        return (
            yield from ga_generation(
                x, f, p.lower, p.upper, self.rng, self.ga, alg == "POLY", gen
            )
        )

    def _track(self, f: np.ndarray, ordering: int) -> bool:
        """Record the ordering when ``f`` holds a new run-best; True once ``target`` is hit."""
        m = float(np.min(f))
        if m < self._run_best:
            self._run_best = m
            self.info["best_ordering"] = ordering
        return self.target is not None and self._run_best <= self.target

    # ----------------------------------------------------------------- main loop
    def _run(self) -> Evaluate:
        p = self.problem
        rng = self.rng
        assert p is not None and rng is not None
        x = initial_population(p.lower, p.upper, self.pop_size, rng, self.initial)
        f = yield x
        self._run_best = np.inf
        self.info.update(
            winning_orderings=[], best_ordering=-1, major_epochs=0, best_schedule=None
        )
        if self._track(f, -1):
            return
        sched = self._random_schedules(self.n_schedules)
        gen = 0
        for _major in range(self.max_major):
            scores = np.empty(self.n_schedules)
            costs = np.empty(self.n_schedules)
            pops: list[tuple[np.ndarray, np.ndarray]] = []
            for s in range(self.n_schedules):
                start = self.n_evals
                ordering = int(sched[s, 0])
                if self.mode == "restart":
                    xs = initial_population(p.lower, p.upper, self.pop_size, rng, None)
                    fs = yield xs
                    if self._track(fs, ordering):
                        return
                else:
                    xs, fs = x, f
                for pos, alg in enumerate(ORDERINGS[ordering]):
                    for _ in range(int(sched[s, 1 + pos])):
                        xs, fs = yield from self._sub_epoch(alg, xs, fs, gen)
                        gen += 1
                        if self._track(fs, ordering):
                            return
                scores[s] = float(np.min(fs))
                costs[s] = self.n_evals - start
                pops.append((xs, fs))
                if self.mode == "chain":
                    x, f = xs, fs
            order = np.lexsort((costs, scores))
            win = int(order[0])
            if self.mode == "merge":
                x, f = _best_unique(
                    np.concatenate([q[0] for q in pops] + [x]),
                    np.concatenate([q[1] for q in pops] + [f]),
                    self.pop_size,
                )
            elif self.mode != "chain":
                x, f = pops[win]
            self.info["winning_orderings"].append(int(sched[win, 0]))
            self.info["best_schedule"] = [int(v) for v in sched[win]]
            self.info["major_epochs"] = _major + 1
            sched = self._next_schedules(sched, order)
