"""The headless runner's particle filters (msl_agents.benchmark.localization), no ROS graph."""

from __future__ import annotations

import numpy as np

from msl_agents.benchmark.localization import BatchLocalization
from msl_sim.scenario.generate import generate_scenario
from msl_sim.world import World


def test_a_tdoa_reading_without_differences_is_dropped_as_the_node_drops_it():
    """Found on generated tdoa_outliers worlds: every difference missed but the reference
    present crashed the filter (no usable value); the node's reading_from_msg rejects it."""
    scn = generate_scenario("tdoa_outliers", 9502)
    world = World(scn)
    loc = BatchLocalization(scn, world, 1, 1, seed=0)
    odom = np.array([[[*scn.start_poses()[0][:2], 0.0]]])
    b = len(world.beacon_xy)
    only_ref = np.full((1, 1, b), np.nan)
    only_ref[0, 0, scn.beacons.reference] = 0.0
    pose, fresh = loc.update(0.0, odom, only_ref)
    assert not fresh.any() and loc.filters[0][0].n_updates == 0  # dropped, nothing published
    good = np.zeros((1, 1, b))  # a full reading right after is used
    good[0, 0] = np.hypot(*(world.beacon_xy - odom[0, 0, :2]).T)
    good[0, 0] -= good[0, 0, scn.beacons.reference]
    pose, fresh = loc.update(0.2, odom, good)
    assert fresh.all() and np.all(np.isfinite(pose))
