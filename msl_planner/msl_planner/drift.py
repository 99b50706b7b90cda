"""Current (drift) estimation and current-compensated steering for the MDP agent.

Pure Python. A robot in a river or tide (``msl_sim.batch``: the translation
of a tick is ``(v·heading + current)·dt``) cannot feel the current, but it sees
its effect: the pose it reports next differs from the pose its own command
would have produced. :class:`DriftEstimator` keeps an exponential moving
average of that difference per second,

    d_k = (p_k − p_{k−1} − v_{k−1}·dt·[cos, sin](θ_{k−1} + ω_{k−1}·dt)) / dt,

the kinematics of one tick (turn first, then translate; Thrun et al.,
*Probabilistic Robotics* §5.3 velocity model without noise). Samples are
skipped after a gap in the pose stamps, when the robot did not move at all
although it was commanded to (an aborted move into an obstacle or another
robot, not a current) and when a sample is faster than ``max_sample`` m/s (a
particle filter's estimate jumping to another mode, not a current). With a
particle-filter pose the per-sample noise is large (σ_pose·√2/dt), so the
average is long (``tau`` s).

:func:`twist_with_current` steers so that the velocity *over ground* points
at the waypoint: the water-relative velocity is the wanted ground velocity
minus the current (the crab or ferry angle of navigation), its speed up to
thrust 2.
"""

from __future__ import annotations

import math

from msl_runtime.geometry import wrap_scalar


class DriftEstimator:
    """Moving average of the current (m/s, map frame) from poses and own commands.

    Args:
        dt: s per tick (the lockstep period).
        tau: s, time constant of the average.
        max_sample: m/s, samples faster than this are skipped.
    """

    def __init__(self, dt: float, tau: float, max_sample: float = math.inf) -> None:
        self.dt = float(dt)
        self.max_sample = float(max_sample)
        self.alpha = min(1.0, self.dt / float(tau))
        self.vx = 0.0
        self.vy = 0.0
        self.samples = 0
        self._prev: tuple[float, float, float, float] | None = None  # t, x, y, yaw
        self._cmd = (0.0, 0.0)

    def reset(self) -> None:
        """Forget the estimate (a new mission)."""
        self.vx = self.vy = 0.0
        self.samples = 0
        self._prev = None

    @property
    def speed(self) -> float:
        """m/s, magnitude of the estimate (0 before the first sample)."""
        return math.hypot(self.vx, self.vy)

    def observe(self, t: float, x: float, y: float, yaw: float) -> None:
        """Account the pose stamped ``t`` (s): x, y m, yaw rad (before answering it)."""
        prev = self._prev
        self._prev = (t, x, y, yaw)
        if prev is None:
            return
        gap = t - prev[0]
        if not (0.5 * self.dt < gap < 1.5 * self.dt):
            return  # a missed or repeated tick: the command of this interval is unknown
        v, w = self._cmd
        ox, oy = x - prev[1], y - prev[2]
        if v != 0.0 and ox == 0.0 and oy == 0.0:
            return  # an aborted move (obstacle or robot), not a current
        h = prev[3] + w * gap
        sx = (ox - v * gap * math.cos(h)) / gap
        sy = (oy - v * gap * math.sin(h)) / gap
        if math.hypot(sx, sy) > self.max_sample:
            return  # a jump of the estimate
        a = self.alpha if self.samples else 1.0
        self.vx += a * (sx - self.vx)
        self.vy += a * (sy - self.vy)
        self.samples += 1

    def commanded(self, v: float, w: float) -> None:
        """The command (v m/s, ω rad/s) answered to the last observed pose."""
        self._cmd = (float(v), float(w))


def twist_with_current(
    pose: tuple[float, float, float],
    waypoint: tuple[float, float],
    current: tuple[float, float],
    ground_speed: float,
    max_speed: float,
    heading_gain: float,
    max_turn_rate: float,
    turn_in_place: float,
    dt: float,
) -> tuple[float, float]:
    """(v m/s, ω rad/s) whose motion over ground, with ``current`` (m/s), heads for ``waypoint``.

    Wanted ground velocity: towards the waypoint at ``ground_speed`` m/s, less
    when the waypoint is closer than one tick of it. Water-relative velocity
    ``u = ground − current``, its speed clamped to ``max_speed``; then, as
    :func:`msl_planner.agent_core.twist_towards`: ω = gain × heading error
    (clamped), v = |u|·cos(error), zero while the error exceeds
    ``turn_in_place`` (turn first). Never backwards.
    """
    x, y, yaw = pose
    dx, dy = waypoint[0] - x, waypoint[1] - y
    dist = math.hypot(dx, dy)
    if dist < 1e-9:
        gx = gy = 0.0
    else:
        g = min(ground_speed, dist / dt)
        gx, gy = dx / dist * g, dy / dist * g
    ux, uy = gx - current[0], gy - current[1]
    speed = math.hypot(ux, uy)
    if speed < 1e-9:
        return 0.0, 0.0
    err = wrap_scalar(math.atan2(uy, ux) - yaw)
    w = max(-max_turn_rate, min(max_turn_rate, heading_gain * err))
    if abs(err) > turn_in_place:
        return 0.0, w
    return min(speed, max_speed) * math.cos(err), w
