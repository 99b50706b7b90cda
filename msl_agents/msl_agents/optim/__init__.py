"""Pure-numpy metaheuristics with one ask/tell shape (no rclpy).

>>> import numpy as np
>>> from msl_agents.optim import HYB, Problem, minimize
>>> prob = Problem(lambda x: (x**2).sum(axis=1), lower=[-5, -5], upper=[5, 5])
>>> res = minimize(prob, HYB(), budget=5000, rng=np.random.default_rng(0))
>>> bool(res.f < 1e-4), res.n_evals
(True, 5000)

See ``msl_agents/README.md`` for the API.
"""

from msl_agents.optim.base import Algorithm
from msl_agents.optim.cuckoo import CK, cuckoo_generation
from msl_agents.optim.ga import GA, POLY, GAOperators, ga_generation
from msl_agents.optim.hybrid import HYB, ORDERINGS, ordering_label
from msl_agents.optim.minimize import OptimResult, minimize
from msl_agents.optim.nsga2 import (
    NSGA2,
    GAVariation,
    SBXPolynomial,
    crowding_distance,
    hypervolume_2d,
    non_dominated_sort,
)
from msl_agents.optim.operators import (
    Always,
    BlendCrossover,
    BoltzmannSelection,
    GaussianMutation,
    Never,
    OnStall,
    PolygamyAfter,
    PolygamyAlternate,
    PolynomialMutation,
    RankRouletteSelection,
    SBXCrossover,
    TournamentSelection,
    UniformResetMutation,
    levy_mantegna,
)
from msl_agents.optim.problem import Problem
from msl_agents.optim.pso import PSO
from msl_agents.optim.sa import SA

__all__ = [
    "CK",
    "GA",
    "HYB",
    "NSGA2",
    "ORDERINGS",
    "POLY",
    "PSO",
    "SA",
    "Algorithm",
    "Always",
    "BlendCrossover",
    "BoltzmannSelection",
    "GAOperators",
    "GAVariation",
    "GaussianMutation",
    "Never",
    "OnStall",
    "OptimResult",
    "PolygamyAfter",
    "PolygamyAlternate",
    "PolynomialMutation",
    "Problem",
    "RankRouletteSelection",
    "SBXCrossover",
    "SBXPolynomial",
    "TournamentSelection",
    "UniformResetMutation",
    "crowding_distance",
    "cuckoo_generation",
    "ga_generation",
    "hypervolume_2d",
    "levy_mantegna",
    "minimize",
    "non_dominated_sort",
    "ordering_label",
]
