"""The msl-optbench command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from msl_agents.benchfuncs import FUNCTIONS
from msl_agents.errors import EXIT_INVALID_INPUT, AlgorithmConfigError
from msl_agents.optbench.config import (
    ALGORITHMS,
    DEFAULT_ALGORITHMS,
    QUICK_FUNCTIONS,
    BenchConfig,
    _validate,
)
from msl_agents.optbench.run import run_benchmark


# ======================================================================= CLI
def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="msl-optbench",
        description="Reproduce the thesis's Table 4.2 / Tables 4.3-4.4 / Fig. 4.2 benchmark.",
    )
    p.add_argument("--budget", type=int, default=None, help="evaluations per run (25000)")
    p.add_argument("--runs", type=int, default=None, help="seeded runs per pair (20)")
    p.add_argument("--functions", default=None, help="comma list (F1,F7) or 'all'")
    p.add_argument(
        "--algorithms", default=None,
        help=f"comma list of {','.join(ALGORITHMS)} (default {','.join(DEFAULT_ALGORITHMS)})",
    )
    p.add_argument("--workers", type=int, default=2, help="worker processes (2)")
    p.add_argument("--seed", type=int, default=0, help="base seed (0)")
    p.add_argument("--out", default="optbench_out", help="output directory")
    p.add_argument(
        "--quick", action="store_true",
        help=f"smoke run: {','.join(QUICK_FUNCTIONS)}, 3 runs, budget 5000 (unless given)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the PNG outputs")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def _split(text: str) -> tuple[str, ...]:
    return tuple(t.strip().upper() for t in text.split(",") if t.strip())


def config_from_args(argv: Sequence[str] | None = None) -> BenchConfig:
    """Parse command-line arguments into a validated :class:`BenchConfig`."""
    a = _parser().parse_args(argv)
    if a.functions is None or a.functions.lower() == "all":
        functions = QUICK_FUNCTIONS if a.quick and a.functions is None else tuple(
            f.key for f in FUNCTIONS
        )
    else:
        functions = _split(a.functions)
    algorithms = DEFAULT_ALGORITHMS if a.algorithms is None else _split(a.algorithms)
    runs = a.runs if a.runs is not None else (3 if a.quick else 20)
    budget = a.budget if a.budget is not None else (5000 if a.quick else 25_000)
    cfg = BenchConfig(
        functions=functions, algorithms=algorithms, runs=runs, budget=budget, seed=a.seed,
        workers=a.workers, out=Path(a.out), plots=not a.no_plots, progress=not a.no_progress,
    )
    _validate(cfg)
    return cfg


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point; returns the exit code (2 on invalid arguments)."""
    try:
        cfg = config_from_args(argv)
    except AlgorithmConfigError as e:
        print(f"msl-optbench: {e}", file=sys.stderr)
        return EXIT_INVALID_INPUT
    res = run_benchmark(cfg)
    meta = res["meta"]
    n_fn = len(cfg.functions)
    print(f"{meta['n_runs']} runs in {meta['wall_s']:.1f} s (total {meta['total_s']:.1f} s), "
          f"{cfg.workers} workers, load {meta['loadavg_start'][0]:.2f} -> "
          f"{meta['loadavg_end'][0]:.2f}")
    print("functions solved (median run reaches f*): " + ", ".join(
        f"{a} {res['solved'][a]}/{n_fn}" for a in cfg.algorithms))
    if res["hyb_vs_de_by_function"]:
        v = res["hyb_vs_de"]
        print(f"HYB vs DE: {v['win']} wins, {v['tie']} ties, {v['loss']} losses")
    print(f"outputs in {Path(cfg.out).resolve()}")
    return 0
