"""NSGA-II for noisy objectives, and the hybrid GA + POLY + CK variation (§7.2).

:class:`ReevalNSGA2` is :class:`msl_agents.optim.NSGA2` with one change: every
generation the parents are evaluated again together with their offspring,
on the same (fresh) worlds, before survival. Training draws new worlds every
generation, so a parent's old value came from other worlds; comparing it with
offspring values from this generation's worlds would let lucky parents
survive forever. Evaluating P_t ∪ Q_t together costs little here (one batch
simulation per world runs all 2N teams at once, and the batch's cost is
mostly per tick, not per team).

:class:`HybridVariation` makes NSGA-II's offspring with the thesis's three
metaheuristics (§4.2, §7.2: "the hybrid optimization procedure discussed in
chapter 4"): per generation a share of the children comes from each of

* GA: the thesis's blend crossover of tournament-selected pairs + uniform
  reset mutation,
* POLY: every child has a member of the current first front as one parent
  (the multi-objective "fittest", §5.3.1), blend crossover + mutation,
* CK: a cuckoo Lévy flight from the parent, scaled by its distance to a
  first-front member (Yang & Deb 2009's step, ``α·L·(x − x_best)·N(0, 1)``)
  plus the biased random walk of abandoned nests, ``r·(x_i − x_j)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from msl_agents.optim import NSGA2
from msl_agents.optim.base import Evaluate
from msl_agents.optim.ga import initial_population
from msl_agents.optim.nsga2 import binary_tournament, rank_and_crowding, survive
from msl_agents.optim.operators import BlendCrossover, UniformResetMutation, levy_mantegna

__all__ = ["HybridVariation", "ReevalNSGA2"]


@dataclass
class HybridVariation:
    """Offspring from GA, POLY and CK in the shares ``shares`` (module doc).

    ``mutation_rate`` is per variable (the thesis's 0.2 per gene resets a fifth
    of a 500-weight network, which destroys it; we use ~ a few per child).
    """

    shares: tuple[float, float, float] = (0.5, 0.25, 0.25)
    crossover: BlendCrossover = field(default_factory=lambda: BlendCrossover(0.7))
    mutation_rate: float = 0.01
    ck_alpha: float = 0.1
    ck_beta: float = 1.5
    ck_pa: float = 0.25
    front: np.ndarray | None = None  # (k, d) first-front members, set by ReevalNSGA2

    def __call__(
        self, parents: np.ndarray, lower: np.ndarray, upper: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        n, d = parents.shape
        mut = UniformResetMutation(self.mutation_rate)
        front = self.front if self.front is not None and len(self.front) else parents[:1]
        sh = np.asarray(self.shares, dtype=float)
        counts = np.floor(sh / sh.sum() * n).astype(int)
        counts[0] += n - counts.sum()
        n_ga, n_poly, n_ck = (int(v) for v in counts)
        out = []
        if n_ga:
            p = parents[:n_ga]
            k = n_ga // 2
            c1, c2 = self.crossover(p[0:2 * k:2], p[1:2 * k:2], rng)
            kids = np.concatenate([c1, c2, p[2 * k:]], axis=0)
            out.append(mut(kids, lower, upper, rng))
        if n_poly:
            p = parents[n_ga:n_ga + n_poly]
            best = front[rng.integers(0, len(front), n_poly)]
            c1, _ = self.crossover(best, p, rng)
            out.append(mut(c1, lower, upper, rng))
        if n_ck:
            p = parents[n_ga + n_poly:]
            best = front[rng.integers(0, len(front), n_ck)]
            step = levy_mantegna(rng, (n_ck, d), self.ck_beta)
            eggs = p + self.ck_alpha * step * (p - best) * rng.standard_normal((n_ck, d))
            walk = rng.random(n_ck) < self.ck_pa
            i = rng.integers(0, n, n_ck)
            j = rng.integers(0, n, n_ck)
            eggs = np.where(walk[:, None], eggs + rng.random((n_ck, 1)) * (parents[i] - parents[j]),
                            eggs)
            out.append(eggs)
        return np.clip(np.concatenate(out, axis=0), lower, upper)


class ReevalNSGA2(NSGA2):
    """NSGA-II that evaluates parents and offspring together every generation.

    Same parameters as :class:`~msl_agents.optim.NSGA2`. Each ask after the first
    returns ``2N`` candidates: the N current members (rows 0..N-1) then the N
    offspring; ``values`` always hold the latest evaluation of the population.
    ``info["generations"]`` counts completed generations.
    """

    name = "NSGA2-reeval"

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
        self.info["generations"] = 0
        while True:
            fsel = f if self.tournament == "dominance" else None
            parents = x[binary_tournament(rank, crowd, n, rng, fsel)]
            if isinstance(self.variation, HybridVariation):
                self.variation.front = x[rank == 0]
            kids = np.clip(self.variation(parents, p.lower, p.upper, rng), p.lower, p.upper)
            ax = np.concatenate([x, kids], axis=0)
            af = yield ax
            keep, rank, crowd = survive(af, n, ax)
            x, f = ax[keep], af[keep]
            self.population, self.values = x, f
            gen += 1
            self.info["generations"] = gen
