"""Coverage bound of a scenario: how long a perfect sweep of its free area takes.

``T_cov = free area / (n_search · swath · thrust1)`` (s): the time a team of
``n_search`` robots needs to sweep every reachable free square metre once
with lanes one sensor swath apart, driving at thrust 1, without turns or
overlap (Gage's sweep coverage: the ratio of a strategy's time to T_cov is
its sweep ratio). The benchmark normalises times by it and the scenario
generator sets ``mission.max_time`` from it.

The *swath* is the lateral span of the gradient ray array: the ray end points
lie ``ray_length`` m from the robot at angles ``ray_angles_deg`` from the
heading, so the array senses a band ``2 · ray_length · max|sin(angle)|`` m wide
(3 m for the default rays at ±90° and length 1.5 m).
"""

from __future__ import annotations

import math

import numpy as np

from msl_sim.scenario.maps import cell_index, free_region
from msl_sim.scenario.spec import Scenario


def swath(scn: Scenario) -> float:
    """Lateral span in m of the gradient ray array (at least one ray length)."""
    s = scn.sensors
    lateral = max(abs(math.sin(math.radians(a))) for a in s.ray_angles_deg)
    return 2.0 * s.ray_length * max(lateral, 0.5)


def reachable_area(scn: Scenario) -> float:
    """m² of free cells 4-connected to the start(s)."""
    w = scn.world
    reach = np.zeros_like(w.grid, dtype=bool)
    for x, y, _ in scn.start_poses():
        cell = cell_index(w.grid, w.resolution, float(x), float(y))
        if cell is not None:
            reach |= free_region(w.grid, *cell)
    return float(reach.sum()) * w.resolution**2


def coverage_time(scn: Scenario, n_search: int | None = None) -> float:
    """T_cov in s for ``n_search`` search agents (default: the scenario's, at least 1)."""
    n = scn.robots.search_agents if n_search is None else n_search
    return reachable_area(scn) / (max(n, 1) * swath(scn) * scn.robots.thrust1)
