"""Time one particle-filter step (predict + update), 1,000 particles, four beacons.

Target (issue 4): at most 0.5 ms per step for the vectorised filter on this
machine. Printed next to a pure-Python loop version of the same step (same
models: odometry motion with noise, range mixture likelihood, map check,
roulette-wheel resampling, mean/covariance with circular yaw) measured in the
same run, because the machine is shared and absolute timings drift.

    python bench/bench_pf_update.py [--particles 1000] [--steps 2000]

Prints, per variant, the median and the 10th percentile of the wall time per
step, and the speed-up over the loop version.
"""

from __future__ import annotations

import argparse
import bisect
import math
import random
import time

import numpy as np

from msl_localization.filters import VARIANTS, FilterConfig, ParticleFilter
from msl_localization.models import BeaconReading, GridMap, MotionNoise

BEACONS = np.array([[0.0, 0.0], [30.0, 0.0], [30.0, 20.0], [0.0, 20.0]])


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


def readings(n: int, rng: np.random.Generator) -> list[BeaconReading]:
    """Readings along a slow straight path (x from 3 to 8 m at y = 15.5 m)."""
    out = []
    for k in range(n):
        xy = np.array([3.0 + 5.0 * k / n, 15.5])
        d = np.hypot(*(xy - BEACONS).T) + rng.normal(0, 0.2, 4)
        out.append(BeaconReading.make("range", BEACONS, d, 0.2, outlier_prob=0.05,
                                      max_range=36.1))
    return out


def time_steps(pf: ParticleFilter, rd: list[BeaconReading], delta: np.ndarray) -> np.ndarray:
    pf.update(rd[0])
    out = np.empty(len(rd) - 1)
    for k in range(1, len(rd)):
        t0 = time.perf_counter()
        pf.predict(delta, 0.1)
        pf.update(rd[k])
        out[k - 1] = time.perf_counter() - t0
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--particles", type=int, default=1000)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--loop-steps", type=int, default=30)
    a = ap.parse_args()
    m = world()
    rng = np.random.default_rng(0)
    rd = readings(a.steps + 1, rng)
    delta = np.array([5.0 / a.steps, 0.0, 0.0])

    loop = LoopFilter(m.grid, 1.0, a.particles, seed=1)
    lt = []
    for k in range(a.loop_steps):
        z = rd[k + 1].values.tolist()
        t0 = time.perf_counter()
        loop.step(tuple(delta), 0.1, z, 0.2, 0.05, 36.1)
        lt.append(time.perf_counter() - t0)
    loop_ms = float(np.median(lt)) * 1e3

    print(f"one step (predict + update), {a.particles} particles, 4 beacons, "
          f"{a.steps} steps per variant; wall time per step")
    print(f"  {'python loop (standard)':28s} median {loop_ms:8.3f} ms   ({a.loop_steps} steps)")
    for variant in VARIANTS:
        cfg = FilterConfig(variant=variant, n_particles=a.particles)
        # preprocessed_triple runs with a quarter of the budget; time it at the full N too
        pf = ParticleFilter(m, cfg, np.random.default_rng(2))
        t = time_steps(pf, rd, delta)
        med, p10 = float(np.median(t)) * 1e3, float(np.percentile(t, 10)) * 1e3
        flag = ("ok" if med <= 0.5 else "OVER 0.5 ms") if variant == "standard" else ""
        print(f"  {variant:28s} median {med:8.3f} ms   p10 {p10:6.3f} ms   "
              f"{loop_ms / med:6.0f}x faster than the loop  {flag}")
    cfg = FilterConfig(variant="preprocessed_triple", n_particles=4 * a.particles)
    t = time_steps(ParticleFilter(m, cfg, np.random.default_rng(2)), rd, delta)
    med = float(np.median(t)) * 1e3
    print(f"  {'preprocessed_triple 4x' + str(a.particles):28s} median {med:8.3f} ms   "
          f"p10 {float(np.percentile(t, 10)) * 1e3:6.3f} ms   {loop_ms / med:6.0f}x faster "
          f"than the loop  (running set {cfg.running_particles})")


if __name__ == "__main__":
    main()
