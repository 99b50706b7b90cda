"""Injectable genetic operators (pymoo-style callables), all vectorised over the population.

Signatures (``n`` population size, ``k`` number drawn, ``d`` variables; lower f is better):

- selection: ``select(f (n,), k, rng, generation) -> (k,) int indices``
- crossover: ``cross(p1 (k, d), p2 (k, d), rng) -> (c1 (k, d), c2 (k, d))``
- mutation:  ``mutate(x (k, d), lower (d,), upper (d,), rng) -> (k, d)`` (new array)
- polygamy schedule: ``use_polygamy(generation, stall) -> bool``, where ``stall`` is the
  number of consecutive generations without a significant improvement of the best value.

Any callable with the matching signature can replace the classes below.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from msl_agents.errors import AlgorithmConfigError

__all__ = [
    "Always",
    "BlendCrossover",
    "BoltzmannSelection",
    "GaussianMutation",
    "Never",
    "OnStall",
    "PolygamyAfter",
    "PolygamyAlternate",
    "PolynomialMutation",
    "RankRouletteSelection",
    "SBXCrossover",
    "TournamentSelection",
    "UniformResetMutation",
    "initial_population",
    "levy_mantegna",
    "randint",
]


def randint(rng: np.random.Generator, n: int, size: int | tuple[int, ...]) -> np.ndarray:
    """Uniform integers in ``[0, n)`` of shape ``size``. ``floor(U·n)`` from
    ``rng.random``: same distribution as ``rng.integers`` and several times cheaper for the
    small arrays of a generation (``Generator.integers`` has a large fixed cost)."""
    return (rng.random(size) * n).astype(np.intp)


def _positive(name: str, v: float) -> float:
    v = float(v)
    if not v > 0 or not math.isfinite(v):
        raise AlgorithmConfigError(name, f"must be a positive number, got {v}")
    return v


def _prob(name: str, v: float) -> float:
    v = float(v)
    if not 0.0 <= v <= 1.0:
        raise AlgorithmConfigError(name, f"must be in [0, 1], got {v}")
    return v


# ======================================================================= selection
@dataclass(frozen=True)
class TournamentSelection:
    """Tournament selection (thesis §5.2.7, ``TournamentSelection`` in Addendum B): draw
    ``size`` members uniformly with replacement, keep the fittest. The thesis uses 3–5."""

    size: int = 3

    def __post_init__(self) -> None:
        if int(self.size) < 1:
            raise AlgorithmConfigError("selection.size", "must be >= 1")

    def __call__(
        self, f: np.ndarray, k: int, rng: np.random.Generator, generation: int = 0
    ) -> np.ndarray:
        cand = randint(rng, f.shape[0], (k, int(self.size)))
        return cand[np.arange(k), f[cand].argmin(axis=1)]


@dataclass(frozen=True)
class RankRouletteSelection:
    """Roulette-wheel selection on linear ranks, as the thesis's code does it
    (``RouletteWheelSelection`` over ``iRank = 2·(n − position)``): the fittest of n has
    weight n, the worst weight 1, so the selection pressure does not depend on the scale
    of the objective (which may be negative)."""

    def __call__(
        self, f: np.ndarray, k: int, rng: np.random.Generator, generation: int = 0
    ) -> np.ndarray:
        n = f.shape[0]
        order = np.argsort(f, kind="stable")
        weights = np.empty(n)
        weights[order] = np.arange(n, 0, -1, dtype=float)
        cdf = np.cumsum(weights)
        return np.searchsorted(cdf, rng.random(k) * cdf[-1], side="right").clip(0, n - 1)


@dataclass(frozen=True)
class BoltzmannSelection:
    """Boltzmann-scaled roulette selection (thesis §5.3.2; Goldberg 1990, de la Maza &
    Tidor 1993, Mitchell 1996 §5.4): a member's selection weight is
    ``exp(−(f − f_min) / (T·s))`` with ``s`` the population's standard deviation of f
    (so ``T`` is dimensionless) and ``T = max(t_min, t0·cooling^generation)``. High T at
    the start keeps the selection pressure low (diversity); as T falls the fitter members
    dominate."""

    t0: float = 4.0
    cooling: float = 0.95
    t_min: float = 0.05

    def __post_init__(self) -> None:
        _positive("selection.t0", self.t0)
        _positive("selection.t_min", self.t_min)
        if not 0 < float(self.cooling) <= 1:
            raise AlgorithmConfigError("selection.cooling", "must be in (0, 1]")

    def temperature(self, generation: int) -> float:
        """T at ``generation`` (dimensionless)."""
        return max(self.t_min, self.t0 * self.cooling ** max(generation, 0))

    def __call__(
        self, f: np.ndarray, k: int, rng: np.random.Generator, generation: int = 0
    ) -> np.ndarray:
        n = f.shape[0]
        finite = np.isfinite(f)
        if not finite.any():
            return rng.integers(0, n, size=k)
        ff = np.where(finite, f, np.nanmax(np.where(finite, f, -np.inf)))
        s = float(np.std(ff))
        if s <= 0:
            return rng.integers(0, n, size=k)
        z = (ff - ff.min()) / (self.temperature(generation) * s)
        w = np.exp(-z) * finite
        cdf = np.cumsum(w)
        return np.searchsorted(cdf, rng.random(k) * cdf[-1], side="right").clip(0, n - 1)


# ======================================================================= crossover
@dataclass(frozen=True)
class BlendCrossover:
    """The thesis's real-coded crossover (``Cga::Crossover`` in Addendum B), which is Haupt
    & Haupt's single-point blending crossover (2004, §3.2.6): pick a variable α, draw
    β ~ U(0, 1) and blend it, ``new1 = p1[α] − β(p1[α] − p2[α])``,
    ``new2 = p2[α] + β(p1[α] − p2[α])``; the variables on one side of α are swapped.

    The thesis's 2-D code always blends the second variable (α = 1) and swaps the first; we
    draw α uniformly, as Haupt & Haupt do, so every variable can be refined. With
    probability ``1 − rate`` the pair is copied unchanged (rate 0.7, thesis §5.3.1)."""

    rate: float = 0.7

    def __post_init__(self) -> None:
        _prob("crossover.rate", self.rate)

    def __call__(
        self, p1: np.ndarray, p2: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        k, d = p1.shape
        u = rng.random((k, 3))
        alpha = (u[:, :1] * d).astype(np.intp)  # the blended variable
        beta = u[:, 1:2]
        mate = u[:, 2:3] < self.rate
        cols = np.arange(d)[None, :]
        swap = (cols > alpha) & mate  # right of alpha: from the other parent
        at = (cols == alpha) & mate
        diff = beta * (p1 - p2)
        c1 = np.where(at, p1 - diff, np.where(swap, p2, p1))
        c2 = np.where(at, p2 + diff, np.where(swap, p1, p2))
        return c1, c2


@dataclass(frozen=True)
class SBXCrossover:
    """Simulated binary crossover (Deb & Agrawal 1995) as used by NSGA-II (Deb et al. 2002)
    and pymoo: per pair with probability ``prob``; each variable with probability 0.5,
    bounded form with distribution index ``eta``; children swap variables with
    probability 0.5."""

    eta: float = 15.0
    prob: float = 0.9

    def __post_init__(self) -> None:
        _positive("crossover.eta", self.eta)
        _prob("crossover.prob", self.prob)

    def cross_bounded(
        self,
        p1: np.ndarray,
        p2: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        rng: np.random.Generator,
    ) -> tuple[np.ndarray, np.ndarray]:
        """SBX within ``[lower, upper]``; shapes as :meth:`__call__`."""
        k, d = p1.shape
        eta = self.eta
        do_pair = rng.random(k) < self.prob
        do_var = (rng.random((k, d)) < 0.5) & do_pair[:, None]
        y1 = np.minimum(p1, p2)
        y2 = np.maximum(p1, p2)
        delta = y2 - y1
        do_var &= delta > 1e-14
        safe = np.where(delta > 1e-14, delta, 1.0)
        u = rng.random((k, d))

        def betaq(beta: np.ndarray) -> np.ndarray:
            alpha = 2.0 - beta ** -(eta + 1.0)
            lo = u <= 1.0 / alpha
            with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
                a = (u * alpha) ** (1.0 / (eta + 1.0))
                b = (1.0 / (2.0 - u * alpha)) ** (1.0 / (eta + 1.0))
            return np.where(lo, a, b)

        beta1 = 1.0 + 2.0 * (y1 - lower) / safe
        beta2 = 1.0 + 2.0 * (upper - y2) / safe
        c1 = 0.5 * (y1 + y2 - betaq(beta1) * delta)
        c2 = 0.5 * (y1 + y2 + betaq(beta2) * delta)
        c1 = np.clip(np.nan_to_num(c1, nan=0.0), lower, upper)
        c2 = np.clip(np.nan_to_num(c2, nan=0.0), lower, upper)
        swap = rng.random((k, d)) < 0.5
        c1, c2 = np.where(swap, c2, c1), np.where(swap, c1, c2)
        return np.where(do_var, c1, p1), np.where(do_var, c2, p2)

    def __call__(
        self, p1: np.ndarray, p2: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        """Unbounded use: the parents' hull widened by their span is taken as the bounds."""
        lo = np.minimum(p1, p2).min(axis=0)
        hi = np.maximum(p1, p2).max(axis=0)
        span = np.maximum(hi - lo, 1e-12)
        return self.cross_bounded(p1, p2, lo - span, hi + span, rng)


# ======================================================================= mutation
@dataclass(frozen=True)
class UniformResetMutation:
    """The thesis's mutation (``Cga::Mutate``): each variable, with probability ``rate``,
    is replaced by a fresh random value; Haupt & Haupt's continuous-GA mutation draws it
    uniformly in the variable's bounds, which is what we do (the thesis's code draws from a
    fixed ±18 range). The default rate 0.2 per variable is Haupt & Haupt's choice for
    their continuous GA (2004, §3.3); the thesis does not print its ``MUTATION_RATE``."""

    rate: float = 0.2

    def __post_init__(self) -> None:
        _prob("mutation.rate", self.rate)

    def __call__(
        self, x: np.ndarray, lower: np.ndarray, upper: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        # one uniform draw per variable: u < rate selects it, and given that, u / rate is
        # again U(0, 1) and places the fresh value
        u = rng.random(x.shape)
        if self.rate <= 0:
            return x.copy()
        return np.where(u < self.rate, lower + (u / self.rate) * (upper - lower), x)


@dataclass(frozen=True)
class GaussianMutation:
    """Each variable, with probability ``rate``, gets ``N(0, (sigma·(upper − lower))²)``
    added, then is clipped to the bounds."""

    rate: float = 0.1
    sigma: float = 0.1

    def __post_init__(self) -> None:
        _prob("mutation.rate", self.rate)
        _positive("mutation.sigma", self.sigma)

    def __call__(
        self, x: np.ndarray, lower: np.ndarray, upper: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        mask = rng.random(x.shape) < self.rate
        step = rng.standard_normal(x.shape) * (self.sigma * (upper - lower))
        return np.clip(np.where(mask, x + step, x), lower, upper)


@dataclass(frozen=True)
class PolynomialMutation:
    """Deb's bounded polynomial mutation (Deb & Goyal 1996; the NSGA-II / pymoo form with
    distribution index ``eta``); each variable mutates with probability ``prob``
    (``None`` means 1/d)."""

    eta: float = 20.0
    prob: float | None = None

    def __post_init__(self) -> None:
        _positive("mutation.eta", self.eta)
        if self.prob is not None:
            _prob("mutation.prob", self.prob)

    def __call__(
        self, x: np.ndarray, lower: np.ndarray, upper: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        k, d = x.shape
        p = 1.0 / d if self.prob is None else self.prob
        mask = rng.random((k, d)) < p
        span = upper - lower
        d1 = (x - lower) / span
        d2 = (upper - x) / span
        u = rng.random((k, d))
        m = 1.0 / (self.eta + 1.0)
        lo = u < 0.5
        with np.errstate(invalid="ignore"):
            a = 2.0 * u + (1.0 - 2.0 * u) * (1.0 - d1) ** (self.eta + 1.0)
            b = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * (1.0 - d2) ** (self.eta + 1.0)
            dq = np.where(lo, a**m - 1.0, 1.0 - b**m)
        y = np.clip(x + dq * span, lower, upper)
        return np.where(mask, y, x)


# ======================================================================= Lévy flights
@functools.lru_cache(maxsize=16)
def _mantegna_sigma(beta: float) -> float:
    return (
        math.gamma(1 + beta)
        * math.sin(math.pi * beta / 2)
        / (math.gamma((1 + beta) / 2) * beta * 2 ** ((beta - 1) / 2))
    ) ** (1 / beta)


def levy_mantegna(
    rng: np.random.Generator, shape: tuple[int, ...], beta: float = 1.5
) -> np.ndarray:
    """Lévy-stable steps by Mantegna's algorithm (Mantegna 1994; Yang & Deb 2009):
    ``u / |v|^(1/β)`` with ``u ~ N(0, σ_u²)``, ``v ~ N(0, 1)`` and
    ``σ_u = [Γ(1+β) sin(πβ/2) / (Γ((1+β)/2) β 2^((β−1)/2))]^(1/β)``. Shape ``shape``."""
    u = rng.standard_normal(shape) * _mantegna_sigma(float(beta))
    v = rng.standard_normal(shape)
    return u / np.abs(v) ** (1 / beta)


# ======================================================================= polygamy schedules
@dataclass(frozen=True)
class Never:
    """Traditional mating throughout (a plain GA)."""

    def __call__(self, generation: int, stall: int) -> bool:
        return False


@dataclass(frozen=True)
class Always:
    """Polygamy throughout (POLY, §4.3)."""

    def __call__(self, generation: int, stall: int) -> bool:
        return True


@dataclass(frozen=True)
class PolygamyAfter:
    """Traditional mating for the first ``generations`` generations, polygamy afterwards
    (§5.3.1: the GA slowed down after 30 of 50 generations, then polygamy set in)."""

    generations: int = 30

    def __call__(self, generation: int, stall: int) -> bool:
        return generation >= self.generations


@dataclass(frozen=True)
class PolygamyAlternate:
    """Alternate ``traditional`` generations of traditional mating with ``polygamy``
    generations of polygamy (the 5:5 scheme of §5.3.2)."""

    traditional: int = 5
    polygamy: int = 5

    def __post_init__(self) -> None:
        if int(self.traditional) < 0 or int(self.polygamy) < 0:
            raise AlgorithmConfigError("polygamy", "generation counts must be >= 0")
        if int(self.traditional) + int(self.polygamy) == 0:
            raise AlgorithmConfigError("polygamy", "traditional + polygamy must be > 0")

    def __call__(self, generation: int, stall: int) -> bool:
        return generation % (self.traditional + self.polygamy) >= self.traditional


@dataclass(frozen=True)
class OnStall:
    """Polygamy while the best value has not improved significantly for ``generations``
    consecutive generations (§4.3: "allowed when only little improvement was observed
    within five consecutive generations"); the GA measures ``stall`` with its
    ``stall_tol``."""

    generations: int = 5

    def __call__(self, generation: int, stall: int) -> bool:
        return stall >= self.generations


def initial_population(
    problem_lower: np.ndarray,
    problem_upper: np.ndarray,
    pop_size: int,
    rng: np.random.Generator,
    initial: np.ndarray | None,
) -> np.ndarray:
    """``pop_size`` starting points: ``initial`` (clipped; padded with uniform samples when
    it has fewer rows) or uniform samples in the bounds."""
    d = problem_lower.size
    span = problem_upper - problem_lower
    if initial is None:
        return problem_lower + rng.random((pop_size, d)) * span
    init = np.asarray(initial, dtype=float)
    if init.ndim != 2 or init.shape[1] != d:
        raise AlgorithmConfigError("initial", f"must have shape (k, {d}), got {init.shape}")
    init = np.clip(init[:pop_size], problem_lower, problem_upper)
    if init.shape[0] < pop_size:
        extra = problem_lower + rng.random((pop_size - init.shape[0], d)) * span
        init = np.concatenate([init, extra], axis=0)
    return init
