"""Source detectors for the headless runner behind the SourceDetector interface.

Two detectors: ``peak``, the scripted searchers' baseline
(:class:`msl_agents.search.peak.PeakDetector`, wrapped below), and ``peakfit``,
the evolved-agents work's :class:`msl_agents.search.detector.PeakFitDetector`.
:data:`DEFAULT` picks ``peakfit`` when it is installed; every strategy of a
run is scored with the same detector.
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


DETECTORS = ("peak", "peakfit")


def peakfit_available() -> bool:
    """True when ``msl_agents.search.detector`` (the evolved-agents work) is installed."""
    try:
        import msl_agents.search.detector  # noqa: F401
    except ImportError:
        return False
    return True


#: The detector of a run unless ``--detector`` says otherwise (the one line to swap).
DEFAULT = "peakfit" if peakfit_available() else "peak"


def make_detector(name: str = DEFAULT, confirm_radius: float = 0.0) -> SourceDetector:
    """A fresh detector by name (``peak`` or ``peakfit``), configured as the search-agent
    node does: peakfit never reports within max(exclusion_radius, ``confirm_radius``) m
    of a known source."""
    if name == "peak":
        return PeakSourceDetector()
    if name == "peakfit":
        from dataclasses import replace

        from msl_agents.search.detector import DetectorConfig, PeakFitDetector

        cfg = DetectorConfig()
        return PeakFitDetector(replace(cfg, exclusion_radius=max(cfg.exclusion_radius,
                                                                 confirm_radius)))
    raise ValueError(f"unknown detector {name!r}; known: {', '.join(DETECTORS)}")

