"""Optimisation problems: a vectorised objective plus box bounds (minimisation)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from msl_agents.errors import ObjectiveError, ProblemError

__all__ = ["Problem"]


@dataclass(frozen=True, eq=False)
class Problem:
    """A box-bounded minimisation problem.

    ``objective`` receives the whole population at once: an ``(n, d)`` float array, one
    candidate per row, and returns ``(n,)`` values (``n_obj == 1``) or ``(n, n_obj)``
    values (multi-objective, e.g. NSGA-II). Lower is better. A batch simulation (many
    teams at once) fits this shape directly.

    ``lower`` and ``upper`` are ``(d,)`` finite bounds with ``lower < upper``; every
    algorithm keeps its candidates inside them. ``f_opt`` is the known optimum when there is
    one (benchmarks); algorithms never read it, :func:`~msl_agents.optim.minimize.minimize`
    only uses an explicit ``target``.
    """

    objective: Callable[[np.ndarray], np.ndarray]
    lower: np.ndarray
    upper: np.ndarray
    n_obj: int = 1
    name: str = ""
    f_opt: float | None = None

    def __post_init__(self) -> None:
        lower = np.array(self.lower, dtype=float).reshape(-1)
        upper = np.array(self.upper, dtype=float).reshape(-1)
        if lower.size == 0:
            raise ProblemError("lower", "needs at least one variable")
        if lower.shape != upper.shape:
            raise ProblemError(
                "upper", f"shape {upper.shape} differs from lower's {lower.shape}"
            )
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
            raise ProblemError("lower", "bounds must be finite")
        if np.any(lower >= upper):
            i = int(np.argmax(lower >= upper))
            raise ProblemError(f"upper[{i}]", f"must exceed lower[{i}] = {lower[i]}")
        if int(self.n_obj) < 1:
            raise ProblemError("n_obj", "must be >= 1")
        if not callable(self.objective):
            raise ProblemError("objective", "must be callable")
        lower.setflags(write=False)
        upper.setflags(write=False)
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        object.__setattr__(self, "n_obj", int(self.n_obj))

    @property
    def dim(self) -> int:
        """Number of decision variables d."""
        return int(self.lower.size)

    @property
    def span(self) -> np.ndarray:
        """``upper − lower``, shape ``(d,)``."""
        return self.upper - self.lower

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` points drawn uniformly in the box, shape ``(n, d)``."""
        return self.lower + rng.random((n, self.dim)) * self.span

    def clip(self, x: np.ndarray) -> np.ndarray:
        """``x`` (…, d) clipped into the box (a new array)."""
        return np.clip(x, self.lower, self.upper)

    def evaluate(self, x: np.ndarray) -> np.ndarray:
        """Objective values of ``x`` (n, d): ``(n,)`` for one objective, else ``(n, n_obj)``.

        NaN values are replaced by ``+inf`` (a failed evaluation never counts as good).
        Raises :class:`~msl_agents.errors.ObjectiveError` on a wrong output shape.
        """
        x = np.asarray(x, dtype=float)
        if x.ndim != 2 or x.shape[1] != self.dim:
            raise ObjectiveError(f"expected candidates of shape (n, {self.dim}), got {x.shape}")
        f = np.asarray(self.objective(x), dtype=float)
        n = x.shape[0]
        want = (n,) if self.n_obj == 1 else (n, self.n_obj)
        if f.shape != want:
            if self.n_obj == 1 and f.shape == (n, 1):
                f = f[:, 0]
            else:
                raise ObjectiveError(
                    f"objective {self.name or ''} returned shape {f.shape}, expected {want}"
                )
        if np.isnan(f).any():
            f = np.where(np.isnan(f), np.inf, f)
        return f
