"""NSGA-II (thesis §3.3.2; Deb, Pratap, Agarwal & Meyarivan 2002) with pluggable variation.

Each generation: binary tournament on (rank, crowding distance) picks ``pop_size``
parents, a *variation* makes ``pop_size`` offspring Q_t, parents P_t and offspring are
merged into R_t (2N), sorted into non-dominated fronts, and the next population is filled
front by front, the last front cut by descending crowding distance (elitist survival).

The variation is any callable ``variation(parents (n, d), lower (d,), upper (d,), rng) ->
offspring (n, d)``; rows are paired as (0, 1), (2, 3), ... The default is SBX + polynomial
mutation (the paper's and pymoo's operators); :class:`GAVariation` lets the thesis's GA
operators (blend crossover, uniform reset mutation, as in the hybrid) drive it instead.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from msl_agents.errors import AlgorithmConfigError
from msl_agents.optim.base import Algorithm, Evaluate, check_int
from msl_agents.optim.operators import (
    BlendCrossover,
    PolynomialMutation,
    SBXCrossover,
    UniformResetMutation,
    initial_population,
    randint,
)

__all__ = [
    "NSGA2",
    "GAVariation",
    "SBXPolynomial",
    "crowding_distance",
    "dominates",
    "hypervolume_2d",
    "non_dominated_sort",
    "rank_and_crowding",
]

Variation = Callable[[np.ndarray, np.ndarray, np.ndarray, np.random.Generator], np.ndarray]


def dominates(fa: np.ndarray, fb: np.ndarray) -> np.ndarray:
    """Pairwise Pareto dominance for minimisation: ``fa`` (n, m), ``fb`` (k, m) ->
    ``(n, k)`` bool, True where row i of fa dominates row j of fb (no worse in every
    objective and strictly better in at least one, §3.3.1)."""
    a = fa[:, None, :]
    b = fb[None, :, :]
    return np.all(a <= b, axis=2) & np.any(a < b, axis=2)


def non_dominated_sort(f: np.ndarray) -> np.ndarray:
    """Fast non-dominated sorting (Deb et al. 2002): front index per row of ``f`` (n, m),
    0 for the non-dominated set, 1 for the set non-dominated once front 0 is removed, ...
    Vectorised with an (n, n) dominance matrix; the loop runs over fronts only."""
    n = f.shape[0]
    dom = dominates(f, f)
    count = dom.sum(axis=0)  # how many dominate j
    rank = np.full(n, -1, dtype=np.int64)
    current = np.flatnonzero(count == 0)
    r = 0
    while current.size:
        rank[current] = r
        count = count - dom[current].sum(axis=0)
        count[rank >= 0] = -1
        current = np.flatnonzero(count == 0)
        r += 1
    return rank


def crowding_distance(f: np.ndarray) -> np.ndarray:
    """Crowding distance of the members of one front ``f`` (n, m) (Deb et al. 2002): the
    sum over objectives of the normalised gap between each member's two neighbours;
    the extreme members of every objective get ``inf``. Fronts of <= 2 members: all inf."""
    n, m = f.shape
    if n <= 2:
        return np.full(n, np.inf)
    order = np.argsort(f, axis=0, kind="stable")
    fs = np.take_along_axis(f, order, axis=0)
    span = fs[-1] - fs[0]
    gap = np.empty((n, m))
    gap[1:-1] = (fs[2:] - fs[:-2]) / np.where(span > 0, span, 1.0)
    gap[0] = np.inf
    gap[-1] = np.inf
    dist = np.zeros((n, m))
    np.put_along_axis(dist, order, gap, axis=0)
    return dist.sum(axis=1)


def rank_and_crowding(f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Front rank and crowding distance (within each front) of every row of ``f``."""
    rank = non_dominated_sort(f)
    crowd = np.empty(f.shape[0])
    for r in range(int(rank.max()) + 1 if rank.size else 0):
        idx = np.flatnonzero(rank == r)
        crowd[idx] = crowding_distance(f[idx])
    return rank, crowd


def hypervolume_2d(f: np.ndarray, ref: np.ndarray | tuple[float, float]) -> float:
    """Hypervolume dominated by the 2-objective points ``f`` (n, 2) and bounded by the
    reference point ``ref`` (minimisation). Points not strictly better than ``ref`` in both
    objectives are ignored."""
    ref = np.asarray(ref, dtype=float)
    f = np.asarray(f, dtype=float)
    f = f[np.all(f < ref, axis=1)]
    if f.shape[0] == 0:
        return 0.0
    f = f[np.lexsort((f[:, 1], f[:, 0]))]
    best2 = np.minimum.accumulate(f[:, 1])
    keep = np.concatenate([[True], best2[1:] < best2[:-1]])
    pts = f[keep]
    f2 = np.minimum.accumulate(pts[:, 1])
    widths = np.diff(np.concatenate([pts[:, 0], [ref[0]]]))
    return float(np.sum(widths * (ref[1] - f2)))


def _mate_pairs(parents: np.ndarray,
                cross: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
                ) -> np.ndarray:
    """Cross parents (n, d) pairwise (0 with 1, 2 with 3, ...) into n children; an odd
    last parent is passed through unchanged."""
    n = parents.shape[0]
    p1, p2 = parents[0::2], parents[1::2]
    k = min(p1.shape[0], p2.shape[0])
    c1, c2 = cross(p1[:k], p2[:k])
    return np.concatenate([c1, c2, parents[2 * k :]], axis=0)[:n]


@dataclass(frozen=True)
class SBXPolynomial:
    """SBX crossover (η = 15, p = 0.9) then polynomial mutation (η = 20, p = 1/d)."""

    crossover: SBXCrossover = field(default_factory=SBXCrossover)
    mutation: PolynomialMutation = field(default_factory=PolynomialMutation)

    def __call__(
        self, parents: np.ndarray, lower: np.ndarray, upper: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        kids = _mate_pairs(
            parents, lambda a, b: self.crossover.cross_bounded(a, b, lower, upper, rng))
        return self.mutation(kids, lower, upper, rng)


@dataclass(frozen=True)
class GAVariation:
    """Any GA crossover + mutation as an NSGA-II variation (default: the thesis's blend
    crossover and uniform reset mutation, the operators the hybrid uses)."""

    crossover: Callable = field(default_factory=BlendCrossover)
    mutation: Callable = field(default_factory=UniformResetMutation)

    def __call__(
        self, parents: np.ndarray, lower: np.ndarray, upper: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        kids = _mate_pairs(parents, lambda a, b: self.crossover(a, b, rng))
        return np.clip(self.mutation(kids, lower, upper, rng), lower, upper)


def binary_tournament(
    rank: np.ndarray,
    crowd: np.ndarray,
    k: int,
    rng: np.random.Generator,
    f: np.ndarray | None = None,
) -> np.ndarray:
    """``k`` winners of binary tournaments between uniformly drawn pairs.

    With ``f`` (n, m) given (pymoo's default "comp_by_dom_and_crowding"), a member that
    Pareto-dominates its opponent wins; otherwise (``f`` None: Deb et al. 2002's
    crowded-comparison operator) the lower front rank wins. Remaining ties go to the larger
    crowding distance, then to a coin flip."""
    n = rank.shape[0]
    a = randint(rng, n, k)
    b = randint(rng, n, k)
    if f is None:
        a_first = rank[a] < rank[b]
        b_first = rank[b] < rank[a]
    else:
        fa, fb = f[a], f[b]
        a_first = np.all(fa <= fb, axis=1) & np.any(fa < fb, axis=1)
        b_first = np.all(fb <= fa, axis=1) & np.any(fb < fa, axis=1)
    by_crowd = (crowd[a] > crowd[b]) | ((crowd[a] == crowd[b]) & (rng.random(k) < 0.5))
    a_wins = a_first | (~b_first & by_crowd)
    return np.where(a_wins, a, b)


def survive(
    f: np.ndarray, n: int, x: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ``n`` survivors of ``f`` (2N, m): whole fronts in rank order, the last one cut by
    descending crowding distance. Returns ``(indices, rank, crowding)`` of the survivors
    (rank and crowding as computed on the merged set, as in Deb et al. 2002).

    When ``x`` (2N, d) is given, repeated candidates compete only once (their copies go
    last, with rank +inf), so copies of one point cannot crowd a front out (pymoo
    eliminates duplicates for the same reason)."""
    m = f.shape[0]
    if x is None:
        first = np.arange(m)
    else:
        _, first = np.unique(x, axis=0, return_index=True)
    rank_all = np.full(m, np.iinfo(np.int64).max, dtype=np.int64)
    crowd_all = np.zeros(m)
    rank, crowd = rank_and_crowding(f[first])
    rank_all[first] = rank
    crowd_all[first] = crowd
    order = np.lexsort((-crowd_all, rank_all))[:n]
    return order, rank_all[order], crowd_all[order]


class NSGA2(Algorithm):
    """NSGA-II for ``(n, d) -> (n, m)`` problems. Parameters: ``pop_size`` (100),
    ``variation`` (SBX + polynomial mutation), ``tournament`` (``"dominance"``: pymoo's
    default, Pareto dominance then crowding; ``"rank"``: Deb et al.'s crowded comparison,
    rank then crowding), ``initial`` (optional starting points).

    Both tournaments reach the same hypervolumes on ZDT1–3 on average, but on ZDT3 the
    rank-first tournament occasionally loses a segment of the disconnected front (1 of 16
    seeds at 20,000 evaluations against 0 of 16), hence the default.

    After a run, :meth:`pareto` returns the non-dominated members of the population and
    ``population`` / ``values`` hold the last population ``(N, d)`` and its values."""

    name = "NSGA2"

    def __init__(
        self,
        pop_size: int = 100,
        variation: Variation | None = None,
        tournament: str = "dominance",
        initial: np.ndarray | None = None,
    ) -> None:
        super().__init__()
        self.pop_size = check_int("pop_size", pop_size, 4)
        self.variation = variation or SBXPolynomial()
        if tournament not in ("dominance", "rank"):
            raise AlgorithmConfigError(
                "tournament", f"must be 'dominance' or 'rank', got {tournament!r}"
            )
        self.tournament = tournament
        self.initial = initial
        self.population: np.ndarray | None = None
        self.values: np.ndarray | None = None

    def _check_problem(self, problem: object) -> None:
        if getattr(problem, "n_obj", 1) < 2:
            raise AlgorithmConfigError("problem.n_obj", "NSGA2 needs >= 2 objectives")

    def pareto(self) -> tuple[np.ndarray, np.ndarray]:
        """The current non-dominated set: ``(x (k, d), f (k, m))``."""
        if self.population is None or self.values is None:
            raise AlgorithmConfigError("pareto", "no population yet: run the algorithm first")
        rank = non_dominated_sort(self.values)
        return self.population[rank == 0].copy(), self.values[rank == 0].copy()

    def _run(self) -> Evaluate:
        p = self.problem
        rng = self.rng
        assert p is not None and rng is not None
        n = self.pop_size
        x = initial_population(p.lower, p.upper, n, rng, self.initial)
        f = yield x
        self.population, self.values = x, f
        rank, crowd = rank_and_crowding(f)
        gen = 0
        while True:
            fsel = f if self.tournament == "dominance" else None
            parents = x[binary_tournament(rank, crowd, n, rng, fsel)]
            kids = np.clip(self.variation(parents, p.lower, p.upper, rng), p.lower, p.upper)
            fk = yield kids
            ax = np.concatenate([x, kids], axis=0)
            af = np.concatenate([f, fk], axis=0)
            keep, rank, crowd = survive(af, n, ax)
            x, f = ax[keep], af[keep]
            self.population, self.values = x, f
            gen += 1
            self.info["generations"] = gen
