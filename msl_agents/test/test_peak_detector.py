"""The baseline peak detector of the scripted searchers."""


import numpy as np
import pytest


def test_peak_detector_reports_the_peak_once_and_ignores_weak_bumps():
    from msl_agents.search.peak import PeakDetector

    det = PeakDetector(threshold=0.4, drop=0.1, min_separation=2.0)
    xs = np.linspace(0, 10, 101)
    strong = np.exp(-((xs - 4.0) ** 2) / 2.0)  # peak 1.0 at x = 4
    weak = 0.3 * np.exp(-((xs - 8.0) ** 2) / 2.0)  # below the threshold
    out = [det.update(float(x), 1.0, float(c)) for x, c in zip(xs, strong + weak, strict=True)]
    reports = [r for r in out if r is not None]
    assert len(reports) == 1
    assert reports[0][0] == pytest.approx(4.0, abs=0.05) and reports[0][2] > 0.99
    # passing the same peak again (the next lane) is not reported twice
    again = [det.update(float(x), 1.5, float(c)) for x, c in zip(xs, strong, strict=True)]
    assert all(r is None for r in again)
    assert det.update(1.0, 1.0, float("nan")) is None


def test_peak_detector_ignores_a_lane_passing_the_plume_at_a_distance():
    from msl_agents.search.peak import PeakDetector

    det = PeakDetector(threshold=0.4)
    xs = np.linspace(0, 10, 101)
    d2 = (xs - 4.0) ** 2 + 2.25**2  # lane 2.25 m from a broad source
    center = np.exp(-d2 / 12.5)
    rays = np.exp(-((xs - 4.0) ** 2 + 0.75**2) / 12.5)  # the ray towards the source reads more
    out = [det.update(float(x), 0.0, float(c), float(r))
           for x, c, r in zip(xs, center, rays, strict=True)]
    assert all(o is None for o in out)
