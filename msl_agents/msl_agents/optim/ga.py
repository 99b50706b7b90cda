"""Real-coded genetic algorithm (thesis §3.2.1, §5.2, Addendum B ``Cga::Epoch``) and its
polygamy variant POLY (§4.3, §5.3.1, ``Cga::Epoch2``).

One generation: keep the ``n_elite`` fittest unchanged (elitism, §5.2.6), fill the rest
with children of selected pairs (crossover, then mutation). Under polygamy every child has
the population's fittest member as one parent and a selected member as the other ("every
other member of the population is forced to mate with the fittest", §5.3.1); a polygamy
schedule switches it on and off inside one GA run (always, after N generations, 5:5, on
stall).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from msl_agents.errors import AlgorithmConfigError
from msl_agents.optim.base import Algorithm, Evaluate, check_int
from msl_agents.optim.operators import (
    Always,
    BlendCrossover,
    Never,
    TournamentSelection,
    UniformResetMutation,
    initial_population,  # re-exported: it lives with the other operators
)

__all__ = ["GA", "POLY", "GAOperators", "ga_generation", "initial_population"]

Selection = Callable[[np.ndarray, int, np.random.Generator, int], np.ndarray]
Crossover = Callable[
    [np.ndarray, np.ndarray, np.random.Generator], tuple[np.ndarray, np.ndarray]
]
Mutation = Callable[[np.ndarray, np.ndarray, np.ndarray, np.random.Generator], np.ndarray]
PolygamySchedule = Callable[[int, int], bool]


@dataclass(frozen=True)
class GAOperators:
    """The operators of one GA generation (shared by GA, POLY and the hybrid)."""

    selection: Selection = field(default_factory=lambda: TournamentSelection(3))
    crossover: Crossover = field(default_factory=lambda: BlendCrossover(0.7))
    mutation: Mutation = field(default_factory=lambda: UniformResetMutation(0.2))
    n_elite: int = 4


def ga_generation(
    x: np.ndarray,
    f: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    rng: np.random.Generator,
    ops: GAOperators,
    polygamy: bool,
    generation: int = 0,
) -> Evaluate:
    """One GA (``polygamy=False``) or POLY (``True``) generation on the population ``x``
    (n, d) with values ``f`` (n,). Yields the ``n − n_elite`` children for evaluation and
    returns the next population ``(x, f)``; elites keep their known values."""
    n = x.shape[0]
    order = f.argsort(kind="stable")
    n_elite = min(ops.n_elite, n - 1)
    elite = order[:n_elite]
    n_child = n - n_elite
    n_pairs = (n_child + 1) // 2
    if polygamy:
        p1 = np.repeat(x[order[:1]], n_pairs, axis=0)
        p2 = x[ops.selection(f, n_pairs, rng, generation)]
    else:
        mates = x[ops.selection(f, 2 * n_pairs, rng, generation)]
        p1, p2 = mates[:n_pairs], mates[n_pairs:]
    c1, c2 = ops.crossover(p1, p2, rng)
    children = np.concatenate([c1, c2], axis=0)[:n_child]
    children = np.minimum(np.maximum(ops.mutation(children, lower, upper, rng), lower), upper)
    fc = yield children
    return (
        np.concatenate([x[elite], children], axis=0),
        np.concatenate([f[elite], fc], axis=0),
    )


class GA(Algorithm):
    """Real-coded GA with elitism and an optional polygamy schedule.

    Parameters: ``pop_size`` (50, §4.4), ``selection`` (tournament of 3; or
    :class:`~msl_agents.optim.operators.RankRouletteSelection`,
    :class:`~msl_agents.optim.operators.BoltzmannSelection`), ``crossover`` (the thesis's
    blend crossover, rate 0.7), ``mutation`` (uniform reset, rate 0.2), ``n_elite`` (4,
    §5.2.6), ``polygamy`` (a schedule ``(generation, stall) -> bool``; default never),
    ``stall_tol`` (an improvement below ``stall_tol·max(1, |best|)`` counts as a stall
    generation), ``initial`` (optional ``(k, d)`` starting points).

    ``info["polygamy_generations"]`` counts the generations that used polygamy.
    """

    name = "GA"

    def __init__(
        self,
        pop_size: int = 50,
        selection: Selection | None = None,
        crossover: Crossover | None = None,
        mutation: Mutation | None = None,
        n_elite: int = 4,
        polygamy: PolygamySchedule | None = None,
        stall_tol: float = 1e-6,
        initial: np.ndarray | None = None,
    ) -> None:
        super().__init__()
        self.pop_size = check_int("pop_size", pop_size, 2)
        self.ops = GAOperators(
            selection=selection or TournamentSelection(3),
            crossover=crossover or BlendCrossover(0.7),
            mutation=mutation or UniformResetMutation(0.2),
            n_elite=check_int("n_elite", n_elite, 0, self.pop_size - 1),
        )
        self.polygamy = polygamy or Never()
        self.stall_tol = float(stall_tol)
        self.initial = initial

    def _run(self) -> Evaluate:
        p = self.problem
        assert p is not None and self.rng is not None
        x = initial_population(p.lower, p.upper, self.pop_size, self.rng, self.initial)
        f = yield x
        gen = 0
        stall = 0
        best = float(np.min(f))
        self.info["polygamy_generations"] = 0
        while True:
            poly = bool(self.polygamy(gen, stall))
            x, f = yield from ga_generation(
                x, f, p.lower, p.upper, self.rng, self.ops, poly, gen
            )
            gen += 1
            self.info["polygamy_generations"] += int(poly)
            new_best = float(np.min(f))
            if best - new_best > self.stall_tol * max(1.0, abs(best)):
                stall = 0
            else:
                stall += 1
            best = min(best, new_best)
            self.info["generations"] = gen


class POLY(GA):
    """GA with polygamy in every generation (§4.3): every child has the fittest member as
    a parent. Same parameters as :class:`GA` (``polygamy`` fixed to always)."""

    name = "POLY"

    def __init__(self, pop_size: int = 50, **kwargs: object) -> None:
        if "polygamy" in kwargs:
            raise AlgorithmConfigError("polygamy", "POLY always uses polygamy; use GA")
        super().__init__(pop_size=pop_size, polygamy=Always(), **kwargs)  # type: ignore[arg-type]
