"""The baseline peak detector of the scripted searchers (pure Python, no rclpy)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class PeakDetector:
    """Reports a source where the concentration along the path peaked.

    A baseline detector for the scripted searchers. It follows the centre
    concentration along the robot's path; a reading above ``threshold`` that
    is also at least every ray reading around the robot (a 2-D local maximum
    within the ray length, so a lane passing a broad plume at a distance does
    not count) becomes the candidate peak; once the concentration has dropped
    to ``(1 - drop)`` of it, the candidate's position is reported unless it
    lies within ``min_separation`` of an earlier report. Feed it one reading
    per tick with :meth:`update`.
    """

    threshold: float = 0.4  # concentration units
    drop: float = 0.1  # fraction below the peak that confirms it was a peak
    min_separation: float = 2.0  # m between two reports of this detector
    reported: list[tuple[float, float]] = field(default_factory=list)
    _peak: float = -math.inf
    _peak_xy: tuple[float, float] | None = None
    _peak_local: bool = False

    def update(self, x: float, y: float, c: float,
               rays_max: float = -math.inf) -> tuple[float, float, float] | None:
        """Account a centre reading ``c`` at (x, y) m with the largest ray reading
        ``rays_max`` (NaN rays excluded by the caller); returns (x, y, peak) to report."""
        if not math.isfinite(c):
            return None
        if c > self._peak:
            self._peak, self._peak_xy = c, (x, y)
            self._peak_local = c >= rays_max
            return None
        if c > (1.0 - self.drop) * self._peak:
            return None
        hit = None
        if self._peak_xy is not None and self._peak >= self.threshold and self._peak_local:
            px, py = self._peak_xy
            if all(math.hypot(px - rx, py - ry) >= self.min_separation
                   for rx, ry in self.reported):
                self.reported.append((px, py))
                hit = (px, py, self._peak)
        self._peak, self._peak_xy, self._peak_local = c, (x, y), c >= rays_max
        return hit
