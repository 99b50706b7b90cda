"""Time one particle-filter step (predict + update), 1,000 particles, four beacons.

Target (issues 4, 11): at most 0.5 ms per step for every variant on this
machine. Printed next to a pure-Python loop version of the ``standard`` step
(same models: odometry motion with noise, range mixture likelihood, map
check, roulette-wheel resampling, mean/covariance with circular yaw)
measured in the same run, because the machine is shared and absolute
timings drift.

    python bench/bench_pf_update.py [--particles 1000] [--steps 2000] [--rounds 3]

Method: every variant runs on the same readings and odometry (a slow
straight path with noisy increments, so the general motion path is timed);
the variants' steps are interleaved one by one (the order alternates), so a
change of the machine's load hits all of them alike; the loop baseline is
timed every ``steps / loop-steps`` steps of the same run. Each round prints,
per variant, the median and the 10th percentile of the wall time per step
and the speed-up over the loop; the last lines give the spread of the
medians over the rounds. ``kld`` runs at its steady-state set size (it
adapts ``n`` below the maximum once converged); ``preprocessed_triple`` at
its default budget runs ``N/4`` particles, so it is also timed with
``4·N`` (``N`` running).
"""

from __future__ import annotations

import argparse
import bisect
import math
import os
import random
import time

import numpy as np

from msl_localization.filters import VARIANTS, FilterConfig, ParticleFilter
from msl_localization.models import BeaconReading, GridMap, MotionNoise

BEACONS = np.array([[0.0, 0.0], [30.0, 0.0], [30.0, 20.0], [0.0, 20.0]])
TARGET_MS = 0.5


def world() -> GridMap:
    """30 m × 20 m, 1 m cells, border walls and two inner walls (like walls_30x20)."""
    g = np.zeros((20, 30), dtype=bool)
    g[0, :] = g[-1, :] = True
    g[:, 0] = g[:, -1] = True
    g[4:12, 10] = True
    g[12, 10:19] = True
    return GridMap(g, 1.0)


class LoopFilter:
    """The ``standard`` step written with Python loops over particles (the baseline)."""

    def __init__(self, grid: np.ndarray, res: float, n: int, seed: int) -> None:
        self.grid = grid.tolist()
        self.rows, self.cols = grid.shape
        self.res = res
        self.rnd = random.Random(seed)
        self.noise = MotionNoise()
        free = [(c, r) for r in range(self.rows) for c in range(self.cols) if not grid[r][c]]
        self.p = []
        for _ in range(n):
            c, r = free[self.rnd.randrange(len(free))]
            self.p.append([(c + self.rnd.random()) * res, (r + self.rnd.random()) * res,
                           self.rnd.uniform(-math.pi, math.pi)])

    def free(self, x: float, y: float) -> bool:
        c, r = math.floor(x / self.res), math.floor(y / self.res)
        return 0 <= c < self.cols and 0 <= r < self.rows and not self.grid[r][c]

    def step(self, delta: tuple[float, float, float], dt: float, z: list[float],
             std: float, eps: float, width: float) -> tuple[float, float, float]:
        nz = self.noise
        g = self.rnd.gauss
        trans = math.hypot(delta[0], delta[1])
        s_xy = math.sqrt((nz.trans_frac * trans) ** 2 + (nz.speed_std * dt) ** 2)
        s_yaw = nz.rot_frac * abs(delta[2]) + nz.rot_per_m * trans + nz.yaw_rate_std * dt
        a = (1.0 - eps) / (std * math.sqrt(2 * math.pi))
        u = eps / width
        weights = []
        for q in self.p:  # predict and weigh
            c, s = math.cos(q[2]), math.sin(q[2])
            q[0] += c * delta[0] - s * delta[1] + s_xy * g(0.0, 1.0)
            q[1] += s * delta[0] + c * delta[1] + s_xy * g(0.0, 1.0)
            q[2] = (q[2] + delta[2] + s_yaw * g(0.0, 1.0) + math.pi) % (2 * math.pi) - math.pi
            if not self.free(q[0], q[1]):
                weights.append(0.0)
                continue
            lik = 1.0
            for (bx, by), zi in zip(BEACONS.tolist(), z, strict=True):
                r = zi - math.hypot(q[0] - bx, q[1] - by)
                lik *= a * math.exp(-0.5 * (r / std) ** 2) + u
            weights.append(lik)
        cum = []
        tot = 0.0
        for w in weights:
            tot += w
            cum.append(tot)
        new = []
        for _ in range(len(self.p)):  # roulette wheel
            i = bisect.bisect_right(cum, self.rnd.random() * tot)
            new.append(list(self.p[min(i, len(cum) - 1)]))
        self.p = new
        n = len(new)
        mx = sum(q[0] for q in new) / n
        my = sum(q[1] for q in new) / n
        yaw = math.atan2(sum(math.sin(q[2]) for q in new), sum(math.cos(q[2]) for q in new))
        cov = [[0.0] * 3 for _ in range(3)]
        for q in new:
            r = (q[0] - mx, q[1] - my, (q[2] - yaw + math.pi) % (2 * math.pi) - math.pi)
            for i in range(3):
                for j in range(3):
                    cov[i][j] += r[i] * r[j] / n
        return mx, my, yaw


def scenario(n: int, rng: np.random.Generator) -> tuple[list[BeaconReading], np.ndarray]:
    """Readings along a slow straight path (x from 3 to 8 m at y = 15.5 m) and the
    odometry increments ``(n, 3)`` between them (forward motion plus small noise)."""
    out = []
    for k in range(n):
        xy = np.array([3.0 + 5.0 * k / n, 15.5])
        d = np.hypot(*(xy - BEACONS).T) + rng.normal(0, 0.2, 4)
        out.append(BeaconReading.make("range", BEACONS, d, 0.2, outlier_prob=0.05,
                                      max_range=36.1))
    delta = np.column_stack([
        np.full(n, 5.0 / n) + rng.normal(0, 1e-3, n),
        rng.normal(0, 1e-3, n),
        rng.normal(0, 2e-3, n),
    ])
    return out, delta


def filters(m: GridMap, n: int) -> dict[str, ParticleFilter]:
    """One filter per variant (seeded), plus ``preprocessed_triple`` at a 4·n budget."""
    out = {v: ParticleFilter(m, FilterConfig(variant=v, n_particles=n), np.random.default_rng(2))
           for v in VARIANTS}
    out[f"preprocessed_triple 4x{n}"] = ParticleFilter(
        m, FilterConfig(variant="preprocessed_triple", n_particles=4 * n),
        np.random.default_rng(2))
    return out


def one_round(m: GridMap, a: argparse.Namespace, seed: int) -> tuple[float, dict[str, np.ndarray],
                                                                      dict[str, float]]:
    """One interleaved run: loop median (ms), per-variant step times (ms), mean set sizes."""
    rng = np.random.default_rng(seed)
    rd, delta = scenario(a.steps + a.warmup + 1, rng)
    pfs = filters(m, a.particles)
    names = list(pfs)
    loop = LoopFilter(m.grid, 1.0, a.particles, seed=seed)
    loop_every = max(1, a.steps // a.loop_steps)
    times = {v: np.empty(a.steps) for v in names}
    sizes = {v: 0.0 for v in names}
    loop_t: list[float] = []
    for pf in pfs.values():
        pf.update(rd[0])
    pc = time.perf_counter
    for k in range(1, a.steps + a.warmup + 1):
        d = delta[k]
        r = rd[k]
        j = k - 1 - a.warmup
        for name in names if k % 2 else reversed(names):
            pf = pfs[name]
            t0 = pc()
            pf.predict(d, 0.1)
            pf.update(r)
            t = pc() - t0
            if j >= 0:
                times[name][j] = t * 1e3
                sizes[name] += pf.particles.shape[0] / a.steps
        if j >= 0 and j % loop_every == 0 and len(loop_t) < a.loop_steps:
            z = r.values.tolist()
            t0 = pc()
            loop.step(tuple(d.tolist()), 0.1, z, 0.2, 0.05, 36.1)
            loop_t.append((pc() - t0) * 1e3)
    return float(np.median(loop_t)), times, sizes


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--particles", type=int, default=1000)
    ap.add_argument("--steps", type=int, default=2000, help="timed steps per variant and round")
    ap.add_argument("--warmup", type=int, default=100)
    ap.add_argument("--loop-steps", type=int, default=30)
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    m = world()
    print(f"one step (predict + update), {a.particles} particles, 4 beacons, {a.steps} steps "
          f"per variant and round, interleaved; wall time per step; load average "
          f"{os.getloadavg()[0]:.1f} at the start")
    medians: dict[str, list[float]] = {}
    loops: list[float] = []
    for rnd in range(a.rounds):
        loop_ms, times, sizes = one_round(m, a, seed=rnd + 1)
        loops.append(loop_ms)
        print(f"round {rnd + 1}: python loop (standard) median {loop_ms:8.3f} ms "
              f"({a.loop_steps} steps)")
        for name, t in times.items():
            med, p10 = float(np.median(t)), float(np.percentile(t, 10))
            medians.setdefault(name, []).append(med)
            flag = "ok" if med <= TARGET_MS else f"OVER {TARGET_MS} ms"
            print(f"  {name:26s} median {med:6.3f} ms  p10 {p10:6.3f} ms  "
                  f"{loop_ms / med:5.0f}x faster than the loop  n={sizes[name]:6.0f}  {flag}")
    print(f"over {a.rounds} rounds (load average now {os.getloadavg()[0]:.1f}): loop median "
          f"{min(loops):.2f}–{max(loops):.2f} ms")
    worst = 0.0
    for name, meds in medians.items():
        worst = max(worst, max(meds)) if "4x" not in name else worst
        print(f"  {name:26s} median {min(meds):6.3f}–{max(meds):6.3f} ms   "
              f"{min(loops) / max(meds):4.0f}–{max(loops) / min(meds):4.0f}x the loop")
    print(f"slowest variant (default budgets), worst round: {worst:.3f} ms "
          f"({'within' if worst <= TARGET_MS else 'OVER'} {TARGET_MS} ms)")


if __name__ == "__main__":
    main()
