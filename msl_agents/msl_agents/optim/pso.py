"""Particle swarm optimization PSO (thesis §3.2.3, eq. 3.33–3.34).

Eq. 3.33 is the original update of Kennedy & Eberhart 1995 without inertia, which is known
to diverge (the thesis itself reports PSO's "stability problem", §4.5.1). We use the
standard constricted form (Clerc & Kennedy 2002; the constants of SPSO 2007/2011):

    v ← w·v + c1·r1·(p_best − x) + c2·r2·(g_best − x),   x ← x + v       (3.33–3.34)

with w = 0.7298, c1 = c2 = 1.49618, r1, r2 ~ U(0, 1) per particle and variable, a global
best topology, velocities clamped to ±(upper − lower) and positions clipped to the bounds
(the velocity component that hits a bound is zeroed). Initial velocities are
``(U(lower, upper) − x)/2`` (SPSO 2007).
"""

from __future__ import annotations

import numpy as np

from msl_agents.optim.base import Algorithm, Evaluate, check_int
from msl_agents.optim.operators import initial_population

__all__ = ["PSO"]


class PSO(Algorithm):
    """Global-best PSO with Clerc–Kennedy constriction; ``pop_size`` particles (50)."""

    name = "PSO"

    def __init__(
        self,
        pop_size: int = 50,
        w: float = 0.7298,
        c1: float = 1.49618,
        c2: float = 1.49618,
        initial: np.ndarray | None = None,
    ) -> None:
        super().__init__()
        self.pop_size = check_int("pop_size", pop_size, 1)
        self.w = float(w)
        self.c1 = float(c1)
        self.c2 = float(c2)
        self.initial = initial

    def _run(self) -> Evaluate:
        p = self.problem
        rng = self.rng
        assert p is not None and rng is not None
        n, d = self.pop_size, p.dim
        x = initial_population(p.lower, p.upper, n, rng, self.initial)
        v = (p.sample(n, rng) - x) / 2.0
        f = yield x
        pbest, pbest_f = x.copy(), f.copy()
        vmax = p.span
        gen = 0
        while True:
            g = pbest[np.argmin(pbest_f)]
            r1 = rng.random((n, d))
            r2 = rng.random((n, d))
            v = self.w * v + self.c1 * r1 * (pbest - x) + self.c2 * r2 * (g - x)
            v = np.clip(v, -vmax, vmax)
            x_new = x + v
            x = np.clip(x_new, p.lower, p.upper)
            v = np.where(x != x_new, 0.0, v)
            f = yield x
            improved = f < pbest_f
            pbest[improved] = x[improved]
            pbest_f[improved] = f[improved]
            gen += 1
            self.info["generations"] = gen
