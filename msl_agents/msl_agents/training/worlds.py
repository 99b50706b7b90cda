"""Procedurally generated training and validation worlds (offline tool; uses msl_sim).

A world is drawn from a seed alone (:func:`sample_scenario`), so a worker
process (or a Dask worker) rebuilds exactly the same world from the integer it
is sent. Families (all with a border wall, 1 m cells):

* ``open``   — an open basin with 0–3 short wall segments,
* ``walls``  — 3–8 random straight walls with gaps (like ``walls_30x20``),
* ``rooms``  — a grid of 2×2 … 3×3 rooms joined by doorways (and a few
  missing wall pieces),
* ``maze``   — a depth-first maze of 1-cell corridors with extra openings
  so it has loops (like ``maze_three``),
* ``caves``  — cellular-automaton caverns: *held out*, never drawn for
  training (``family=None`` draws one of :data:`FAMILIES` only), used to test
  generalisation to a kind of world the agents have never seen.

Sizes 14–32 × 10–22 cells; 1–4 sources of every profile (gaussian,
inverse_square, exponential, geodesic), intensity 0.3–1.0, spread 1.5–5 m
(geodesic up to 6 m), at least 4 m apart and 3 m from the start; current:
none half of the time, else low/medium/high/random tide from a random
direction; gradient noise 0.005–0.02; 2 search agents (3 in a fifth of the
worlds); start on a random free cell. Every source is reachable from the
start (the scenario validation checks it).

Training uses the benchmark's scenario families instead
(:func:`bench_world`, :data:`GENERATOR`): ``msl_sim.scenario.generate``
with seeds from its ``TRAINING_SEEDS`` only, so training never sees a
benchmark or validation world. This module's own families remain for the
held-out ``caves`` family (never trained on) and for small, fast test worlds.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from msl_sim.scenario import PROFILES, Scenario, free_region, parse_scenario
from msl_sim.scenario.generate import FAMILIES as BENCH_FAMILIES
from msl_sim.scenario.generate import TRAINING_SEEDS, VALIDATION_SEEDS, generate_scenario

__all__ = ["FAMILIES", "GENERATOR", "HELDOUT_FAMILIES", "TRAIN_FAMILIES", "bench_world",
           "sample_scenario", "validation_world", "world_seed"]

#: The benchmark families training draws from (every one of msl_sim.scenario.generate).
TRAIN_FAMILIES: tuple[str, ...] = tuple(BENCH_FAMILIES)

FAMILIES = ("open", "walls", "rooms", "maze")
#: Families training never sees (held-out validation of generalisation).
HELDOUT_FAMILIES = ("caves",)
_TIDES = ("low", "medium", "high", "random")


def world_seed(base: int, stream: int, index: int) -> int:
    """A world seed from (run seed, stream, index): training generation g uses
    stream 1 + g, validation stream 0, held-out tests other bases."""
    ss = np.random.SeedSequence([int(base), int(stream), int(index)])
    return int(ss.generate_state(1, dtype=np.uint32)[0])


def _border(rows: int, cols: int) -> np.ndarray:
    g = np.zeros((rows, cols), dtype=bool)
    g[0, :] = g[-1, :] = True
    g[:, 0] = g[:, -1] = True
    return g


def _open(rng: np.random.Generator, rows: int, cols: int) -> np.ndarray:
    g = _border(rows, cols)
    for _ in range(int(rng.integers(0, 4))):
        _wall(rng, g, length=int(rng.integers(3, 7)))
    return g


def _wall(rng: np.random.Generator, g: np.ndarray, length: int) -> None:
    rows, cols = g.shape
    if rng.random() < 0.5:  # horizontal
        r = int(rng.integers(2, rows - 2))
        c0 = int(rng.integers(1, max(2, cols - length)))
        g[r, c0 : c0 + length] = True
    else:
        c = int(rng.integers(2, cols - 2))
        r0 = int(rng.integers(1, max(2, rows - length)))
        g[r0 : r0 + length, c] = True


def _walls(rng: np.random.Generator, rows: int, cols: int) -> np.ndarray:
    g = _border(rows, cols)
    for _ in range(int(rng.integers(3, 9))):
        _wall(rng, g, length=int(rng.integers(4, max(5, min(rows, cols)))))
    return g


def _rooms(rng: np.random.Generator, rows: int, cols: int) -> np.ndarray:
    g = _border(rows, cols)
    nx, ny = int(rng.integers(2, 4)), int(rng.integers(2, 4))
    xs = np.linspace(0, cols - 1, nx + 1).round().astype(int)
    ys = np.linspace(0, rows - 1, ny + 1).round().astype(int)
    for c in xs[1:-1]:
        g[:, c] = True
    for r in ys[1:-1]:
        g[r, :] = True
    # a doorway (1-2 cells) in every interior wall piece between two rooms
    for i in range(nx):
        for j in range(ny):
            c0, c1, r0, r1 = xs[i], xs[i + 1], ys[j], ys[j + 1]
            if i + 1 < nx and r1 - r0 > 2:
                r = int(rng.integers(r0 + 1, r1 - 1))
                g[r : r + int(rng.integers(1, 3)), c1] = False
            if j + 1 < ny and c1 - c0 > 2:
                c = int(rng.integers(c0 + 1, c1 - 1))
                g[r1, c : c + int(rng.integers(1, 3))] = False
    g[0, :] = g[-1, :] = True
    g[:, 0] = g[:, -1] = True
    return g


def _maze(rng: np.random.Generator, rows: int, cols: int) -> np.ndarray:
    rows -= (rows + 1) % 2  # odd sizes: cells at odd indices
    cols -= (cols + 1) % 2
    g = np.ones((rows, cols), dtype=bool)
    ny, nx = (rows - 1) // 2, (cols - 1) // 2
    seen = np.zeros((ny, nx), dtype=bool)
    stack = [(int(rng.integers(ny)), int(rng.integers(nx)))]
    seen[stack[0]] = True
    g[2 * stack[0][0] + 1, 2 * stack[0][1] + 1] = False
    while stack:
        y, x = stack[-1]
        nbs = [(y + dy, x + dx) for dy, dx in ((1, 0), (-1, 0), (0, 1), (0, -1))
               if 0 <= y + dy < ny and 0 <= x + dx < nx and not seen[y + dy, x + dx]]
        if not nbs:
            stack.pop()
            continue
        ny_, nx_ = nbs[int(rng.integers(len(nbs)))]
        seen[ny_, nx_] = True
        g[2 * ny_ + 1, 2 * nx_ + 1] = False
        g[y + ny_ + 1, x + nx_ + 1] = False
        stack.append((ny_, nx_))
    # extra openings so the maze has loops
    inner = np.argwhere(g[1:-1, 1:-1]) + 1
    k = max(1, inner.shape[0] // 12)
    for r, c in inner[rng.choice(inner.shape[0], size=k, replace=False)]:
        if (g[r - 1, c] and g[r + 1, c] and not g[r, c - 1] and not g[r, c + 1]) or (
            g[r, c - 1] and g[r, c + 1] and not g[r - 1, c] and not g[r + 1, c]
        ):
            g[r, c] = False
    return g


def _caves(rng: np.random.Generator, rows: int, cols: int) -> np.ndarray:
    """Cellular-automaton caverns (fill 42 %, four 4-5 smoothing steps)."""
    g = rng.random((rows, cols)) < 0.42
    for _ in range(4):
        pad = np.pad(g, 1, constant_values=True)
        n = sum(pad[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols]
                for dr in (-1, 0, 1) for dc in (-1, 0, 1)) - g
        g = np.where(g, n >= 4, n >= 5)
    g[0, :] = g[-1, :] = True
    g[:, 0] = g[:, -1] = True
    return g


_MAKERS: dict[str, Callable[[np.random.Generator, int, int], np.ndarray]] = {
    "open": _open, "walls": _walls, "rooms": _rooms, "maze": _maze, "caves": _caves,
}


def _to_text(g: np.ndarray) -> str:
    """Grid (row 0 south) -> map text (first line north)."""
    return "\n".join("".join("#" if v else "." for v in row) for row in g[::-1]) + "\n"


def sample_scenario(seed: int, family: str | None = None, name: str | None = None) -> Scenario:
    """A validated random scenario drawn from ``seed`` alone (module doc).

    ``family`` None draws one of :data:`FAMILIES` uniformly.
    """
    rng = np.random.default_rng(int(seed))
    fam = family or FAMILIES[int(rng.integers(len(FAMILIES)))]
    if fam not in _MAKERS:
        raise ValueError(f"unknown family {fam!r}; known: {', '.join(_MAKERS)}")
    for _attempt in range(50):
        rows, cols = int(rng.integers(10, 23)), int(rng.integers(14, 33))
        g = _MAKERS[fam](rng, rows, cols)
        free = np.argwhere(~g)  # (row, col)
        if free.shape[0] < 40:
            continue
        r0, c0 = free[int(rng.integers(free.shape[0]))]
        region = free_region(g, int(c0), int(r0))
        cand = np.argwhere(region)
        if cand.shape[0] < 40:
            continue
        start = np.array([c0 + 0.5, r0 + 0.5])
        n_src = int(rng.integers(1, 5))
        srcs: list[dict] = []
        order = rng.permutation(cand.shape[0])
        for idx in order:
            r, c = cand[idx]
            p = np.array([c + 0.5, r + 0.5])
            if np.hypot(*(p - start)) < 3.0:
                continue
            if any(np.hypot(p[0] - s["x"], p[1] - s["y"]) < 4.0 for s in srcs):
                continue
            prof = PROFILES[int(rng.integers(len(PROFILES)))]
            spread = float(rng.uniform(1.5, 6.0 if prof == "geodesic" else 5.0))
            srcs.append({"x": float(p[0]), "y": float(p[1]),
                         "intensity": round(float(rng.uniform(0.3, 1.0)), 3),
                         "profile": prof, "spread": round(spread, 2)})
            if len(srcs) == n_src:
                break
        if not srcs:
            continue
        tide = "none" if rng.random() < 0.5 else _TIDES[int(rng.integers(len(_TIDES)))]
        n_agents = 3 if rng.random() < 0.2 else 2
        doc = {
            "name": name or f"train_{fam}_{seed}",
            "seed": int(seed) % (2**31),
            "world": {"resolution": 1.0, "map": _to_text(g)},
            "sources": srcs,
            "beacons": {"model": "range", "noise_std": 0.2},
            "current": {"direction_deg": round(float(rng.uniform(-180, 180)), 1),
                        "tide": tide},
            "robots": {"search_agents": n_agents, "mdp_agent": False,
                       "start": [float(start[0]), float(start[1]),
                                 round(float(rng.uniform(-np.pi, np.pi)), 3)]},
            "sensors": {"noise_std": round(float(rng.uniform(0.005, 0.02)), 4)},
            "mission": {"max_time": float(np.clip(0.5 * cand.shape[0], 120.0, 300.0))},
        }
        try:
            return parse_scenario(doc, origin=doc["name"])
        except Exception:
            continue
    raise RuntimeError(f"could not draw a {fam} world from seed {seed}")


def _pick(seed: int, family: str | None, seeds: range) -> tuple[str, int]:
    fam = family or TRAIN_FAMILIES[int(seed) % len(TRAIN_FAMILIES)]
    return fam, seeds[(int(seed) // len(TRAIN_FAMILIES)) % len(seeds)]


def bench_world(seed: int, family: str | None = None) -> Scenario:
    """A training world: benchmark family ``family`` (None: chosen by the seed) at a
    generator seed from ``TRAINING_SEEDS`` derived from ``seed`` (any int >= 0)."""
    fam, s = _pick(seed, family, TRAINING_SEEDS)
    return generate_scenario(fam, s)


def validation_world(seed: int, family: str | None = None) -> Scenario:
    """A held-out world: like :func:`bench_world` but from ``VALIDATION_SEEDS``."""
    fam, s = _pick(seed, family, VALIDATION_SEEDS)
    return generate_scenario(fam, s)


#: The world generator training uses: ``(seed, family) -> Scenario``.
GENERATOR: Callable[[int, str | None], Scenario] = bench_world
