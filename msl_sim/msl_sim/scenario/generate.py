"""Procedural scenario families: always-valid worlds for the benchmark and for training.

``generate(family, seed)`` returns the mapping a scenario YAML file decodes to
(:func:`msl_sim.scenario.parse_scenario` accepts it; :func:`generate_scenario`
returns the validated :class:`~msl_sim.scenario.Scenario`); ``msl-scenario
generate FAMILY --seed N`` writes it as YAML. The same (family, seed) always
gives the same scenario (the generator draws from
``numpy.random.default_rng([crc32(family), seed, 1])`` only; bump
:data:`GENERATOR_VERSION` whenever that changes what a seed gives).

Families (sizes in m; resolution 1 m, so cells = metres):

============== ========= ======= ===========================================================
family         size      sources what makes it hard
============== ========= ======= ===========================================================
open           20-45 x   1-3     nothing: border walls and a few small blocks (the baseline)
               15-30
rooms          30-60 x   2-4     rooms 7-12 m joined by 2-3 m doors (a random spanning tree
               20-40             of doors plus a few extra); geodesic plumes stay in rooms
maze           21-49 x   2-3     a depth-first maze of 2-3 m corridors with a few loops;
               16-37             geodesic/exponential plumes follow the corridors
warehouse      30-60 x   2-4     long parallel shelves (1-2 m) and aisles (2-3 m), cross
               20-40             aisles at both ends and sometimes in the middle
river          40-60 x   1-3     a meandering 8-14 m channel along x with a current along it
               15-30             (tide low, medium or random) and a few islands
dead_space     45-60 x   2-3     narrow weak plumes: >= 60 % of the free cells read below the
               30-40             sensor noise floor (true concentration < noise_std = 0.02)
many_sources   30-50 x   5-8     mixed intensity 0.3-1.0, every profile, scattered blocks
               20-35
tdoa_outliers  25-45 x   1-3     TDoA beacons (4-6) with 10-30 % reverberation outliers and
               20-30             2-8 % missed pings: for the particle-filter runs
============== ========= ======= ===========================================================

Common to every family (documented defaults, chosen for the benchmark budget):

* ``mission.dt = 0.2`` s with ``robots.turn_step = 0.2`` rad (the yaw-rate limit
  stays 1 rad/s as in §6.2; thrust 2 moves 0.3 m per tick, below the 0.4 m
  robot separation). Half the ticks of the shipped scenarios' 0.1 s.
* Team: ``n_search = clip(round(A / 350 m²), 2, 4)`` search agents for the
  reachable free area A, plus the MDP agent, all starting around one random
  free cell of the largest free region (random heading).
* ``mission.max_time = max(MAX_TIME_FACTOR · T_cov, 120 s)`` rounded up to 10 s
  (factor 1.5), with T_cov the coverage bound
  (:func:`msl_sim.scenario.bounds.coverage_time`: free area / (n_search · swath ·
  thrust 1), swath 3 m): a full sweep at thrust 1 fits one and a half times, a
  sweep at thrust 2 (what the baselines drive) more than four times, so every
  mission is feasible for a team that searches sensibly. (Version 1 used 2 ·
  T_cov; 1.5 keeps the default benchmark within its 10-minute budget.)
* Sources: in the start's 4-connected free region, >= 6 m from the start and
  >= 4 m from each other, at a cell centre jittered by up to 0.3 m.
* Beacons: the four map corners, range model, 0.2 m noise, 2 % outliers
  (``tdoa_outliers`` differs). Sensors: the default five rays, noise 0.01
  (``dead_space``: 0.02). No current (``river`` differs).

Seed split (so training never sees a benchmark world): the benchmark uses
seeds from :data:`BENCHMARK_SEEDS` (``msl-benchmark --seeds N`` takes 0..N-1),
held-out validation uses :data:`VALIDATION_SEEDS` and training (``msl-train``)
draws from :data:`TRAINING_SEEDS`; :func:`seed_role` says which a seed is.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import yaml

from msl_sim.errors import ScenarioError
from msl_sim.scenario.bounds import coverage_time
from msl_sim.scenario.maps import FREE_CHAR, OBSTACLE_CHAR, spread_poses
from msl_sim.scenario.parse import parse_scenario
from msl_sim.scenario.spec import Scenario

#: Bump when a (family, seed) pair would generate a different scenario (v2: max_time
#: 1.5 T_cov instead of 2 T_cov; the worlds themselves are those of v1).
GENERATOR_VERSION = 2
#: Mixed into the generator's seed; bump (with GENERATOR_VERSION) only to draw new worlds.
_WORLD_STREAM = 1

#: Seeds of the benchmark's worlds (``msl-benchmark --seeds N`` uses 0..N-1).
BENCHMARK_SEEDS = range(0, 10_000)
#: Seeds for held-out validation of trained policies (never trained on, never benchmarked).
VALIDATION_SEEDS = range(10_000, 20_000)
#: Seeds for training (``msl-train`` draws its worlds from here).
TRAINING_SEEDS = range(1_000_000, 2**31 - 1)

#: mission.max_time = MAX_TIME_FACTOR × T_cov (at least MIN_MAX_TIME_S).
MAX_TIME_FACTOR = 1.5
MIN_MAX_TIME_S = 120.0
#: Reachable free area per search agent used to size the team (m²), and the team limits.
AREA_PER_AGENT = 350.0
TEAM_MIN, TEAM_MAX = 2, 4
DT = 0.2
TURN_STEP = 0.2
MIN_SOURCE_FROM_START = 6.0
MIN_SOURCE_SEPARATION = 4.0
_ATTEMPTS = 50


def seed_role(seed: int) -> str:
    """``benchmark``, ``validation``, ``training`` or ``other`` for a generator seed."""
    for name, rng in (("benchmark", BENCHMARK_SEEDS), ("validation", VALIDATION_SEEDS),
                      ("training", TRAINING_SEEDS)):
        if seed in rng:
            return name
    return "other"


def training_seeds(n: int, offset: int = 0) -> list[int]:
    """``n`` consecutive training seeds starting ``offset`` into :data:`TRAINING_SEEDS`."""
    if offset < 0 or offset + n > len(TRAINING_SEEDS):
        raise ValueError(f"offset {offset} + n {n} is outside the training seed range")
    return list(TRAINING_SEEDS[offset:offset + n])


# --------------------------------------------------------------------------- grids
# Grids here are (rows, cols) bool, True = obstacle, row 0 = southern-most (WorldSpec.grid).


def _bordered(w: int, h: int) -> np.ndarray:
    g = np.zeros((h, w), dtype=bool)
    g[0, :] = g[-1, :] = True
    g[:, 0] = g[:, -1] = True
    return g


def _scatter_blocks(rng: np.random.Generator, g: np.ndarray, per_m2: float,
                    max_size: int = 3) -> None:
    h, w = g.shape
    for _ in range(int(rng.poisson(per_m2 * w * h))):
        bw, bh = (int(v) for v in rng.integers(1, max_size + 1, 2))
        x, y = int(rng.integers(2, max(3, w - 2 - bw))), int(rng.integers(2, max(3, h - 2 - bh)))
        g[y:y + bh, x:x + bw] = True


def _open_map(rng: np.random.Generator, w: int, h: int) -> np.ndarray:
    g = _bordered(w, h)
    _scatter_blocks(rng, g, 1.0 / 90.0)
    return g


def _wall_positions(rng: np.random.Generator, n: int, room: tuple[int, int]) -> list[int]:
    """Interior wall lines splitting [0, n-1] into rooms of about ``room`` cells."""
    k = max(2, round((n - 1) / rng.integers(room[0], room[1] + 1)))
    return [round(v) for v in np.linspace(0, n - 1, k + 1)]


def _rooms_map(rng: np.random.Generator, w: int, h: int) -> np.ndarray:
    g = _bordered(w, h)
    xs, ys = _wall_positions(rng, w, (7, 12)), _wall_positions(rng, h, (6, 10))
    for x in xs[1:-1]:
        g[:, x] = True
    for y in ys[1:-1]:
        g[y, :] = True
    nx, ny = len(xs) - 1, len(ys) - 1
    edges = [((i, j), (i + 1, j)) for i in range(nx - 1) for j in range(ny)]
    edges += [((i, j), (i, j + 1)) for i in range(nx) for j in range(ny - 1)]
    tree = _spanning_tree(rng, nx * ny, [(a[0] + nx * a[1], b[0] + nx * b[1]) for a, b in edges])
    for k, (a, b) in enumerate(edges):
        if k in tree or rng.random() < 0.25:
            _door(rng, g, xs, ys, a, b)
    return g


def _spanning_tree(rng: np.random.Generator, n: int, edges: list[tuple[int, int]]) -> set[int]:
    """Indices of ``edges`` forming a random spanning tree (randomised Kruskal)."""
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    chosen: set[int] = set()
    for k in rng.permutation(len(edges)):
        a, b = root(edges[k][0]), root(edges[k][1])
        if a != b:
            parent[a] = b
            chosen.add(int(k))
    return chosen


def _door(rng: np.random.Generator, g: np.ndarray, xs: list[int], ys: list[int],
          a: tuple[int, int], b: tuple[int, int]) -> None:
    """Open a 2-3 cell door in the wall between rooms a and b (room indices (i, j))."""
    width = int(rng.integers(2, 4))
    if a[1] == b[1]:  # side by side: the wall is the vertical line xs[b[0]]
        lo, hi = ys[a[1]] + 1, ys[a[1] + 1] - width
        y = int(rng.integers(lo, max(lo + 1, hi)))
        g[y:y + width, xs[b[0]]] = False
    else:  # one above the other: the horizontal line ys[b[1]]
        lo, hi = xs[a[0]] + 1, xs[a[0] + 1] - width
        x = int(rng.integers(lo, max(lo + 1, hi)))
        g[ys[b[1]], x:x + width] = False


def _maze_map(rng: np.random.Generator, w: int, h: int) -> np.ndarray:
    c = int(rng.integers(2, 4))  # corridor width
    p = c + 1
    nx = max(math.ceil(19 / p), (w - 1) // p)  # at least 20 x 15 m
    ny = max(math.ceil(14 / p), (h - 1) // p)
    g = np.ones((ny * p + 1, nx * p + 1), dtype=bool)
    for i in range(nx):
        for j in range(ny):
            g[1 + j * p:1 + j * p + c, 1 + i * p:1 + i * p + c] = False
    seen = np.zeros((nx, ny), dtype=bool)
    stack = [(int(rng.integers(nx)), int(rng.integers(ny)))]
    seen[stack[0]] = True
    while stack:  # randomised depth-first carving
        i, j = stack[-1]
        nbrs = [(i + di, j + dj) for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
                if 0 <= i + di < nx and 0 <= j + dj < ny and not seen[i + di, j + dj]]
        if not nbrs:
            stack.pop()
            continue
        k = nbrs[int(rng.integers(len(nbrs)))]
        _open_between(g, p, c, (i, j), k)
        seen[k] = True
        stack.append(k)
    for i in range(nx):  # a few extra openings make loops
        for j in range(ny):
            for k in ((i + 1, j), (i, j + 1)):
                if k[0] < nx and k[1] < ny and rng.random() < 0.08:
                    _open_between(g, p, c, (i, j), k)
    return g


def _open_between(g: np.ndarray, p: int, c: int, a: tuple[int, int], b: tuple[int, int]) -> None:
    (i0, j0), (i1, j1) = sorted([a, b])
    x0, y0 = 1 + i0 * p, 1 + j0 * p
    if i1 != i0:
        g[y0:y0 + c, x0 + c] = False
    else:
        g[y0 + c, x0:x0 + c] = False


def _warehouse_map(rng: np.random.Generator, w: int, h: int) -> np.ndarray:
    g = _bordered(w, h)
    margin, shelf, aisle = (int(rng.integers(2, 4)), int(rng.integers(1, 3)),
                            int(rng.integers(2, 4)))
    y = 1 + aisle
    while y + shelf <= h - 1 - aisle:
        g[y:y + shelf, 1 + margin:w - 1 - margin] = True
        y += shelf + aisle
    if rng.random() < 0.5:  # a middle cross aisle
        cw = int(rng.integers(2, 4))
        x = int(rng.integers(w // 3, 2 * w // 3))
        g[1:h - 1, x:x + cw] = False
    g[0, :] = g[-1, :] = True
    return g


def _river_map(rng: np.random.Generator, w: int, h: int) -> np.ndarray:
    half = rng.uniform(4.0, 7.0)
    amp = rng.uniform(0.0, max(0.0, 0.6 * (h / 2 - half - 1.5)))
    lam, phase = rng.uniform(0.7 * w, 1.5 * w), rng.uniform(0, 2 * math.pi)
    x = np.arange(w) + 0.5
    yc = h / 2 + amp * np.sin(2 * math.pi * x / lam + phase)
    hw = half + 0.8 * np.sin(2 * math.pi * x / rng.uniform(8, 20) + rng.uniform(0, 6))
    yy = np.arange(h)[:, None] + 0.5
    g = np.abs(yy - yc[None, :]) > hw[None, :]
    g[0, :] = g[-1, :] = True
    g[:, 0] = g[:, -1] = True
    for _ in range(int(rng.integers(0, 3))):  # islands in the channel
        cx = int(rng.integers(5, w - 8))
        bw, bh = int(rng.integers(2, 5)), int(rng.integers(2, 3))
        g[int(yc[cx]) - bh // 2:int(yc[cx]) - bh // 2 + bh, cx:cx + bw] = True
    return g


# --------------------------------------------------------------------------- families


@dataclass(frozen=True)
class Family:
    """One scenario family: map builder, size ranges and source distribution."""

    name: str
    description: str
    build: Callable[[np.random.Generator, int, int], np.ndarray]
    width: tuple[int, int]  # m, inclusive range
    height: tuple[int, int]
    n_sources: tuple[int, int]  # inclusive
    profiles: tuple[str, ...]
    intensity: tuple[float, float]
    spread: tuple[float, float]  # m
    extras: Callable[[np.random.Generator, dict], None] | None = None


def _river_extras(rng: np.random.Generator, d: dict) -> None:
    deg = float(rng.choice([0.0, 180.0]) + rng.uniform(-15.0, 15.0))
    tide = str(rng.choice(["low", "medium", "random"], p=[0.4, 0.3, 0.3]))
    d["current"] = {"direction_deg": round(deg, 1), "tide": tide}


def _dead_extras(rng: np.random.Generator, d: dict) -> None:
    d["sensors"]["noise_std"] = DEAD_SPACE_NOISE


def _tdoa_extras(rng: np.random.Generator, d: dict) -> None:
    rows = d["world"]["map"].splitlines()
    w, h = len(rows[0]), len(rows)
    pos = [[0.0, 0.0], [float(w), 0.0], [float(w), float(h)], [0.0, float(h)]]
    mids = [[w / 2, 0.0], [float(w), h / 2], [w / 2, float(h)], [0.0, h / 2]]
    for k in rng.permutation(4)[: int(rng.integers(0, 3))]:
        pos.append(mids[int(k)])
    d["beacons"] = {
        "positions": pos, "model": "tdoa", "reference": int(rng.integers(len(pos))),
        "noise_std": round(float(rng.uniform(0.1, 0.3)), 3),
        "outlier_prob": round(float(rng.uniform(0.1, 0.3)), 3),
        "miss_prob": round(float(rng.uniform(0.02, 0.08)), 3),
    }


DEAD_SPACE_NOISE = 0.02
#: Fraction of free cells whose true concentration must be below the noise floor (dead_space).
DEAD_FRACTION = 0.6
_ALL = ("gaussian", "inverse_square", "exponential", "geodesic")

FAMILIES: dict[str, Family] = {f.name: f for f in (
    Family("open", "open ground with a few small blocks", _open_map, (20, 45), (15, 30),
           (1, 3), ("gaussian", "inverse_square", "exponential"), (0.5, 1.0), (2.0, 4.0)),
    Family("rooms", "rooms joined by doors", _rooms_map, (30, 60), (20, 40),
           (2, 4), ("gaussian", "exponential", "geodesic"), (0.5, 1.0), (2.0, 4.0)),
    Family("maze", "a maze of 2-3 m corridors with loops", _maze_map, (21, 49), (16, 37),
           (2, 3), ("geodesic", "exponential"), (0.5, 1.0), (3.0, 6.0)),
    Family("warehouse", "long shelves and aisles", _warehouse_map, (30, 60), (20, 40),
           (2, 4), ("gaussian", "inverse_square", "geodesic"), (0.5, 1.0), (2.0, 4.0)),
    Family("river", "a meandering channel with a current", _river_map, (40, 60), (15, 30),
           (1, 3), ("gaussian", "exponential"), (0.5, 1.0), (2.0, 4.0), _river_extras),
    Family("dead_space", "weak narrow plumes, mostly below the noise floor", _open_map,
           (45, 60), (30, 40), (2, 3), ("gaussian", "exponential", "inverse_square"),
           (0.5, 1.0), (0.6, 1.4), _dead_extras),
    Family("many_sources", "5-8 sources of mixed intensity", _open_map, (30, 50), (20, 35),
           (5, 8), _ALL, (0.3, 1.0), (1.5, 3.0)),
    Family("tdoa_outliers", "TDoA beacons with reverberation outliers", _rooms_map,
           (25, 45), (20, 30), (1, 3), ("gaussian", "exponential", "geodesic"), (0.5, 1.0),
           (2.0, 4.0), _tdoa_extras),
)}


# --------------------------------------------------------------------------- assembly


def _map_text(g: np.ndarray) -> str:
    return "\n".join("".join(OBSTACLE_CHAR if v else FREE_CHAR for v in row)
                     for row in g[::-1]) + "\n"


def _largest_region(g: np.ndarray) -> np.ndarray:
    from scipy import ndimage

    labels, n = ndimage.label(~g)
    if n == 0:
        return np.zeros_like(g)
    sizes = np.bincount(labels.ravel())[1:]
    return labels == 1 + int(np.argmax(sizes))


def _team_size(area: float) -> int:
    return int(np.clip(round(area / AREA_PER_AGENT), TEAM_MIN, TEAM_MAX))


def _place(rng: np.random.Generator, region: np.ndarray, start: tuple[float, float],
           k: int) -> list[tuple[float, float]] | None:
    """k source points on region cells, far enough from the start and from each other."""
    rr, cc = np.nonzero(region)
    order = rng.permutation(rr.size)
    pts: list[tuple[float, float]] = []
    for idx in order:
        x = float(cc[idx]) + 0.5 + rng.uniform(-0.3, 0.3)
        y = float(rr[idx]) + 0.5 + rng.uniform(-0.3, 0.3)
        if math.hypot(x - start[0], y - start[1]) < MIN_SOURCE_FROM_START:
            continue
        if all(math.hypot(x - px, y - py) >= MIN_SOURCE_SEPARATION for px, py in pts):
            pts.append((round(x, 2), round(y, 2)))
            if len(pts) == k:
                return pts
    return None


def _draft(fam: Family, rng: np.random.Generator, seed: int) -> dict | None:
    """One attempt at a scenario of ``fam``; None when this map cannot host it."""
    w, h = int(rng.integers(fam.width[0], fam.width[1] + 1)), \
        int(rng.integers(fam.height[0], fam.height[1] + 1))
    g = fam.build(rng, w, h)
    region = _largest_region(g)
    area = float(region.sum())
    n_search = _team_size(area)
    rr, cc = np.nonzero(region)
    i = int(rng.integers(rr.size))
    start = (float(cc[i]) + 0.5, float(rr[i]) + 0.5)
    try:
        spread_poses(g, 1.0, (*start, 0.0), n_search + 1, 0.4)
    except ValueError:
        return None
    pts = _place(rng, region, start, int(rng.integers(fam.n_sources[0], fam.n_sources[1] + 1)))
    if pts is None:
        return None
    sources = [{"x": x, "y": y,
                "intensity": round(float(rng.uniform(*fam.intensity)), 2),
                "profile": str(rng.choice(fam.profiles)),
                "spread": round(float(rng.uniform(*fam.spread)), 2)} for x, y in pts]
    d: dict[str, Any] = {
        "name": f"{fam.name}_{seed}",
        "seed": int(seed),
        "world": {"resolution": 1.0, "map": _map_text(g)},
        "sources": sources,
        "beacons": {"model": "range", "noise_std": 0.2, "outlier_prob": 0.02},
        "current": {"direction_deg": 0.0, "tide": "none"},
        "robots": {"search_agents": n_search, "mdp_agent": True,
                   "start": [start[0], start[1], round(float(rng.uniform(-math.pi, math.pi)), 3)],
                   "thrust1": 0.5, "turn_step": TURN_STEP},
        "sensors": {"noise_std": 0.01},
        "mission": {"dt": DT, "max_time": 0.0, "confirm_radius": 1.0, "attenuation": 0.1},
    }
    if fam.extras is not None:
        fam.extras(rng, d)
    return d


def max_time_for(scn: Scenario, n_search: int | None = None) -> float:
    """The generator's max_time (s) for ``scn`` with ``n_search`` search agents (default
    the scenario's): MAX_TIME_FACTOR · T_cov, at least MIN_MAX_TIME_S, rounded up to 10 s."""
    t_cov = coverage_time(scn, n_search)
    return float(10 * math.ceil(max(MAX_TIME_FACTOR * t_cov, MIN_MAX_TIME_S) / 10))


def _finish(fam: Family, d: dict) -> bool:
    """Set max_time from T_cov and check the family's own invariants; False to retry."""
    d["mission"]["max_time"] = 1.0  # placeholder: parse needs a positive value
    scn = parse_scenario(d)
    d["mission"]["max_time"] = max_time_for(scn)
    if fam.name == "dead_space":
        return dead_fraction(scn) >= DEAD_FRACTION
    return True


def dead_fraction(scn: Scenario) -> float:
    """Fraction of free cells whose true concentration (cell centre) is below sensors.noise_std."""
    from msl_sim.world import World

    world = World(scn)
    rr, cc = np.nonzero(world.free_mask)
    pts = world.cell_center(cc, rr)[None]
    conc = world.concentration(pts)[0]
    return float(np.mean(conc < scn.sensors.noise_std))


def generate(family: str, seed: int) -> dict:
    """The scenario mapping of ``family`` for ``seed`` (what a YAML file decodes to).

    Raises ``KeyError`` naming the family when it is unknown and ``ValueError``
    for a negative seed. Deterministic: the same (family, seed) gives the same
    mapping (for one :data:`GENERATOR_VERSION`).
    """
    if family not in FAMILIES:
        raise KeyError(f"unknown scenario family {family!r}; known: {', '.join(FAMILIES)}")
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    fam = FAMILIES[family]
    rng = np.random.default_rng([zlib.crc32(family.encode()), int(seed), _WORLD_STREAM])
    for _ in range(_ATTEMPTS):
        d = _draft(fam, rng, seed)
        if d is None:
            continue
        try:
            if _finish(fam, d):
                parse_scenario(d)
                return d
        except ScenarioError:
            continue
    raise RuntimeError(f"{family} seed {seed}: no valid scenario in {_ATTEMPTS} attempts")


def generate_scenario(family: str, seed: int) -> Scenario:
    """:func:`generate` validated into a :class:`~msl_sim.scenario.Scenario`."""
    return parse_scenario(generate(family, seed), origin=f"generate:{family}:{seed}")


class _Dumper(yaml.SafeDumper):
    """Block style for the map text, flow style for short lists and the sources."""


def _str_rep(dumper: yaml.SafeDumper, s: str) -> yaml.Node:
    style = "|" if "\n" in s else None
    return dumper.represent_scalar("tag:yaml.org,2002:str", s, style=style)


_Dumper.add_representer(str, _str_rep)


def to_yaml(data: dict, family: str | None = None, seed: int | None = None) -> str:
    """A scenario mapping as YAML text (a comment line names the generator when given)."""
    head = ""
    if family is not None:
        head = (f"# generated by `msl-scenario generate {family} --seed {seed}` "
                f"(msl_sim.scenario.generate v{GENERATOR_VERSION}): "
                f"{FAMILIES[family].description}\n")
    body = yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=None,
                     width=100, allow_unicode=True)
    return head + body
