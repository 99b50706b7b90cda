"""Cuckoo search CK (thesis §3.2.4; Yang & Deb 2009, "Cuckoo search via Lévy flights",
and Yang's reference implementation).

One generation:

1. every nest lays a cuckoo egg by a Lévy flight (Mantegna, β = 1.5) scaled by its
   distance to the best nest: ``x' = x + α·L·(x − x_best)·N(0, 1)`` with α = 0.01 (Yang's
   code); an egg replaces its nest when it is better;
2. each nest is discovered with probability ``pa`` = 0.25 and rebuilt by a biased random
   walk ``x' = x + r·(x_i − x_j)`` (r ~ U(0, 1), i, j random nests, Yang's code), kept
   only if better.

The thesis's eq. 3.35–3.36 leave the step scale unspecified and its printed "p < 0.25" is
the abandonment fraction pa = 0.25 of the references. Candidates are clipped to the bounds.
"""

from __future__ import annotations

import numpy as np

from msl_agents.optim.base import Algorithm, Evaluate, check_int, check_prob
from msl_agents.optim.operators import initial_population, levy_mantegna, randint

__all__ = ["CK", "cuckoo_generation"]


def cuckoo_generation(
    x: np.ndarray,
    f: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    rng: np.random.Generator,
    alpha: float = 0.01,
    beta: float = 1.5,
    pa: float = 0.25,
) -> Evaluate:
    """One cuckoo-search generation on nests ``x`` (n, d) with values ``f`` (n,).

    Yields the n Lévy-flight eggs, then the rebuilt discovered nests (skipped when none is
    discovered); returns the next ``(x, f)``."""
    n, d = x.shape
    x = x.copy()
    f = f.copy()
    best = x[f.argmin()]
    step = levy_mantegna(rng, (n, d), beta)
    eggs = np.clip(x + alpha * step * (x - best) * rng.standard_normal((n, d)), lower, upper)
    fe = yield eggs
    better = fe < f
    x[better] = eggs[better]
    f[better] = fe[better]

    found = np.flatnonzero(rng.random(n) < pa)
    if found.size:
        i = randint(rng, n, found.size)
        j = randint(rng, n, found.size)
        r = rng.random((found.size, 1))
        walk = np.clip(x[found] + r * (x[i] - x[j]), lower, upper)
        fw = yield walk
        better = fw < f[found]
        x[found[better]] = walk[better]
        f[found[better]] = fw[better]
    return x, f


class CK(Algorithm):
    """Cuckoo search with ``pop_size`` nests (50), Lévy exponent ``beta`` (1.5), step scale
    ``alpha`` (0.01) and discovery probability ``pa`` (0.25). About ``(1 + pa)·pop_size``
    evaluations per generation."""

    name = "CK"

    def __init__(
        self,
        pop_size: int = 50,
        alpha: float = 0.01,
        beta: float = 1.5,
        pa: float = 0.25,
        initial: np.ndarray | None = None,
    ) -> None:
        super().__init__()
        self.pop_size = check_int("pop_size", pop_size, 2)
        self.alpha = float(alpha)
        self.beta = float(beta)
        self.pa = check_prob("pa", pa)
        self.initial = initial

    def _run(self) -> Evaluate:
        p = self.problem
        assert p is not None and self.rng is not None
        x = initial_population(p.lower, p.upper, self.pop_size, self.rng, self.initial)
        f = yield x
        gen = 0
        while True:
            x, f = yield from cuckoo_generation(
                x, f, p.lower, p.upper, self.rng, self.alpha, self.beta, self.pa
            )
            gen += 1
            self.info["generations"] = gen
