"""Simulated annealing SA (thesis §3.2.2, eq. 3.31–3.32), as independent parallel chains.

The thesis's eq. 3.31 (``v_new = d·v_old``) does not define a neighbourhood; we follow the
standard form (Kirkpatrick, Gelatt & Vecchi 1983; Haupt & Haupt 2004 §1.4): each chain
proposes ``x' = x + σ_k·(upper − lower)·N(0, I)`` (clipped to the bounds) and accepts it by
the Metropolis rule of eq. 3.32, ``r <= exp((f(x) − f(x')) / T_k)``, r ~ U(0, 1).
Temperature and step both fall geometrically ("a percentage-wise reduction of d", §3.2.2):
``T_k = T0·ratio_T^(k/K)``, ``σ_k = σ0·(σ_end/σ0)^(k/K)``, where K is the number of steps
the evaluation budget allows (or ``steps`` when no budget is given). ``T0`` defaults to the
standard deviation of f over the initial chains and ``ratio_T`` = 1e-10, so the final
temperature is negligible against the objective's own scale and the run ends as a greedy
descent ("reduces the T value until it gets close to zero", §3.2.2). ``n_chains`` chains
run at once, so one step is one batch of ``n_chains`` evaluations.
"""

from __future__ import annotations

import numpy as np

from msl_agents.errors import AlgorithmConfigError
from msl_agents.optim.base import Algorithm, Evaluate, check_int
from msl_agents.optim.operators import initial_population

__all__ = ["SA"]


class SA(Algorithm):
    """Parallel-chain simulated annealing with geometric cooling and step shrinking."""

    name = "SA"

    def __init__(
        self,
        n_chains: int = 50,
        t0: float | None = None,
        t_ratio: float = 1e-10,
        sigma0: float = 0.1,
        sigma_end: float = 1e-5,
        steps: int = 500,
        initial: np.ndarray | None = None,
    ) -> None:
        super().__init__()
        self.n_chains = check_int("n_chains", n_chains, 1)
        if t0 is not None and not t0 > 0:
            raise AlgorithmConfigError("t0", f"must be > 0, got {t0}")
        for name, v in (("t_ratio", t_ratio), ("sigma0", sigma0), ("sigma_end", sigma_end)):
            if not v > 0:
                raise AlgorithmConfigError(name, f"must be > 0, got {v}")
        self.t0 = t0
        self.t_ratio = float(t_ratio)
        self.sigma0 = float(sigma0)
        self.sigma_end = float(sigma_end)
        self.steps = check_int("steps", steps, 1)
        self.initial = initial

    def _run(self) -> Evaluate:
        p = self.problem
        rng = self.rng
        assert p is not None and rng is not None
        n = self.n_chains
        x = initial_population(p.lower, p.upper, n, rng, self.initial)
        f = yield x
        if self.budget is not None:
            n_steps = max(1, (self.budget - n) // n)
        else:
            n_steps = self.steps
        finite = f[np.isfinite(f)]
        t0 = self.t0 if self.t0 is not None else float(np.std(finite)) if finite.size else 1.0
        if not t0 > 0:
            t0 = 1.0
        k = 0
        while True:
            frac = min(k / n_steps, 1.0)
            temp = t0 * self.t_ratio**frac
            sigma = self.sigma0 * (self.sigma_end / self.sigma0) ** frac
            prop = np.clip(x + sigma * p.span * rng.standard_normal(x.shape), p.lower, p.upper)
            fp = yield prop
            with np.errstate(over="ignore", invalid="ignore"):
                accept = (fp <= f) | (rng.random(n) <= np.exp((f - fp) / temp))
            x = np.where(accept[:, None], prop, x)
            f = np.where(accept, fp, f)
            k += 1
            self.info["temperature"] = temp
            self.info["steps"] = k
