"""Configuration of msl-optbench: algorithm names and the validated BenchConfig."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from msl_agents.benchfuncs import get_function
from msl_agents.errors import AlgorithmConfigError
from msl_agents.optim import CK, GA, HYB, POLY, PSO, SA, BoltzmannSelection
from msl_agents.optim.base import Algorithm

#: Column order of the thesis's Table 4.2, then the outside references.
DEFAULT_ALGORITHMS: tuple[str, ...] = ("CK", "SA", "GA", "PSO", "POLY", "HYB", "DE", "DA")


_FACTORIES: dict[str, Callable[[], Algorithm]] = {
    "GA": GA,
    "POLY": POLY,
    "CK": CK,
    "SA": SA,
    "PSO": PSO,
    "HYB": HYB,
    "BOLTZ": lambda: GA(selection=BoltzmannSelection()),
}


#: Every algorithm the benchmark knows (BOLTZ, GA with Boltzmann selection, is optional).
ALGORITHMS: tuple[str, ...] = (*DEFAULT_ALGORITHMS, "BOLTZ")


QUICK_FUNCTIONS = ("F1", "F7", "F15")


# ======================================================================= the benchmark
@dataclass(frozen=True)
class BenchConfig:
    """What to run. ``functions`` are keys F1..F30, ``algorithms`` names of ALGORITHMS."""

    functions: tuple[str, ...]
    algorithms: tuple[str, ...]
    runs: int = 20
    budget: int = 25_000
    seed: int = 0
    workers: int = 2
    out: Path = Path("optbench_out")
    plots: bool = True
    progress: bool = True


def _validate(cfg: BenchConfig) -> None:
    for k in cfg.functions:
        try:
            get_function(k)
        except KeyError as e:
            raise AlgorithmConfigError("functions", str(e)) from None
    for a in cfg.algorithms:
        if a not in ALGORITHMS:
            raise AlgorithmConfigError("algorithms", f"unknown {a!r}; choose from {ALGORITHMS}")
    if not cfg.functions:
        raise AlgorithmConfigError("functions", "at least one function is needed")
    if not cfg.algorithms:
        raise AlgorithmConfigError("algorithms", "at least one algorithm is needed")
    if cfg.runs < 2:
        raise AlgorithmConfigError("runs", "must be >= 2 (ANOVA needs replicates)")
    if cfg.budget < 100:
        raise AlgorithmConfigError("budget", "must be >= 100 evaluations")
    if cfg.workers < 1:
        raise AlgorithmConfigError("workers", "must be >= 1")
