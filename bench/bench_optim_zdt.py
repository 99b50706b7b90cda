#!/usr/bin/env python3
"""NSGA-II of msl_agents against pymoo's NSGA-II on ZDT1, ZDT2, ZDT3 at equal evaluations.

For each problem (30 variables, population 100) both run ``--seeds`` seeds at ``--budget``
evaluations; prints the mean hypervolume (reference point (1.1, 1.1), computed by pymoo's
HV indicator for both), the ratio ours / pymoo, and the wall time ratio measured in the
same run (the machine is shared, absolute timings drift). pymoo is a benchmark/test
dependency only; the library never imports it.

    python bench/bench_optim_zdt.py [--budget 20000] [--seeds 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2 as PymooNSGA2
from pymoo.indicators.hv import HV
from pymoo.optimize import minimize as pymoo_minimize
from pymoo.problems import get_problem

from msl_agents.benchfuncs import zdt_problem
from msl_agents.optim import NSGA2, minimize


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--budget", type=int, default=20_000)
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    ref = np.array([1.1, 1.1])
    hv = HV(ref_point=ref)
    print(f"budget {args.budget} evaluations, population 100, {args.seeds} seeds, ref {ref}")
    print(f"{'problem':8s} {'HV ours':>9s} {'HV pymoo':>9s} {'ratio':>7s} "
          f"{'min ours':>9s} {'min pymoo':>9s} {'time ours/pymoo':>16s}")
    for k in (1, 2, 3):
        t0 = time.perf_counter()
        ours = [
            hv(minimize(zdt_problem(k), NSGA2(), args.budget, np.random.default_rng(s)).f)
            for s in range(args.seeds)
        ]
        t1 = time.perf_counter()
        theirs = [
            hv(pymoo_minimize(get_problem(f"zdt{k}"), PymooNSGA2(pop_size=100),
                              ("n_evals", args.budget), seed=s, verbose=False).F)
            for s in range(args.seeds)
        ]
        t2 = time.perf_counter()
        print(f"ZDT{k:<5d} {np.mean(ours):9.5f} {np.mean(theirs):9.5f} "
              f"{np.mean(ours) / np.mean(theirs):7.4f} {np.min(ours):9.5f} {np.min(theirs):9.5f} "
              f"{(t1 - t0) / (t2 - t1):16.2f}")


if __name__ == "__main__":
    main()
