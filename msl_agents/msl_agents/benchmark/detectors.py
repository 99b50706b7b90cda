"""Source detectors for the headless runner behind the SourceDetector interface.

:func:`make_detector` is the one line to change when a better detector lands
(the evolved-agents work builds ``msl_agents.search.detector``).
"""

from __future__ import annotations

import numpy as np

from msl_agents.search.base import Detection, SearchEnv, SearchObs, SourceDetector
from msl_agents.search.peak import PeakDetector


class PeakSourceDetector(SourceDetector):
    """:class:`msl_agents.search.peak.PeakDetector` for every (world, robot) of a batch.

    The scripted searchers' baseline: reports where the centre reading peaked
    above ``threshold`` and was a local maximum of the ray fan. Python loop
    over W × R per tick (each update is a few float comparisons).
    """

    def __init__(self, threshold: float = 0.4, drop: float = 0.1,
                 min_separation: float = 2.0) -> None:
        self.threshold, self.drop, self.min_separation = threshold, drop, min_separation

    def reset(self, env: SearchEnv, rng: np.random.Generator) -> None:
        """One PeakDetector per (world, robot); ``rng`` is unused (deterministic)."""
        self._det = [[PeakDetector(self.threshold, self.drop, self.min_separation)
                      for _ in range(env.n_robots)] for _ in range(env.n_worlds)]
        self._std = 0.5 * env.rays.length

    def update(self, obs: SearchObs) -> list[Detection]:
        """Feed every active robot's centre reading; returns the new reports."""
        out: list[Detection] = []
        rays_max = np.max(np.where(np.isfinite(obs.rays), obs.rays, -np.inf), axis=-1)
        ws, rs = np.nonzero(obs.active)
        for w, r in zip(ws.tolist(), rs.tolist(), strict=True):
            x, y = float(obs.pose[w, r, 0]), float(obs.pose[w, r, 1])
            hit = self._det[w][r].update(x, y, float(obs.center[w, r]), float(rays_max[w, r]))
            if hit is not None:
                out.append(Detection(w, r, hit[0], hit[1], self._std, hit[2]))
        return out


DETECTORS = ("peak",)


def make_detector(name: str = "peak") -> SourceDetector:
    """The detector every strategy is scored with (swap the default here)."""
    if name == "peak":
        return PeakSourceDetector()
    if name == "enn":  # the evolved-agents detector, once it is on main
        from msl_agents.search.detector import EnnDetector  # type: ignore[import-not-found]

        return EnnDetector()
    raise ValueError(f"unknown detector {name!r}; known: peak, enn")

