"""``msl-optbench``: the thesis's 30-function benchmark (Table 4.2, ANOVA Tables 4.3–4.4,
Fig. 4.2) at one evaluation budget for every algorithm.

For every (function, algorithm) pair it runs ``--runs`` seeded runs (default 20) at
``--budget`` evaluations (default 25,000 = population 50 × 500 iterations, §4.4) of GA,
POLY, CK, SA, PSO, HYB and, as outside references at the same budget,
``scipy.optimize.differential_evolution`` (DE) and ``scipy.optimize.dual_annealing`` (DA).
Run r of every algorithm on function Fi uses the same seed (``SeedSequence([seed, i, r])``),
so population algorithms start from the same population (§4.6).

Outputs (in ``--out``): ``runs.csv`` (every run), ``table.md`` (Table 4.2 layout with the
thesis's HYB column and success counts), ``anova.md`` (one-way ANOVA with Scheffé and
Tukey HSD post-hoc tests on best values and on evaluations, Tables 4.3–4.4 layout),
``summary.json``, ``boxplots/F*.png`` and ``fig42_orderings.png``.

A run *reaches* f* when its best value is within ``1e-4·max(1, |f*|)``; a function counts
as solved by an algorithm when the median run reaches it (median of |f − f*| over the
runs). Exit code 2 on invalid arguments.

The package splits configuration (:mod:`.config`), running (:mod:`.run`),
statistics (:mod:`.stats`), tables (:mod:`.report`), plots (:mod:`.plots`) and the
command line (:mod:`.cli`); this module keeps the public API.
"""

from msl_agents.optbench.cli import config_from_args, main
from msl_agents.optbench.config import ALGORITHMS, DEFAULT_ALGORITHMS, QUICK_FUNCTIONS, BenchConfig
from msl_agents.optbench.plots import write_plots
from msl_agents.optbench.report import summarize, write_csv, write_tables
from msl_agents.optbench.run import run_benchmark, run_one
from msl_agents.optbench.stats import anova_posthoc, compare_hyb_de

__all__ = [
    "ALGORITHMS",
    "DEFAULT_ALGORITHMS",
    "QUICK_FUNCTIONS",
    "BenchConfig",
    "anova_posthoc",
    "compare_hyb_de",
    "config_from_args",
    "main",
    "run_benchmark",
    "run_one",
    "summarize",
    "write_csv",
    "write_plots",
    "write_tables",
]
