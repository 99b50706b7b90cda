"""msl-locbench: how good is each particle-filter variant, really? (§6.4, §6.5)

Simulates seeded trajectories with the project's world model
(:class:`msl_sim.batch.BatchSim`, all trajectories of a setting at once as
worlds of one batch), driven by a simple scripted wander controller, and runs
every filter variant at every particle budget on the same odometry and beacon
readings. No ROS graph: the cores are called directly.

Settings (each ``--trajectories`` seeded trajectories):

``walls``
    ``walls_30x20`` (§6.3, four corner beacons, range model σ = 0.2 m,
    5 % outliers, 2 % missed pings). At tick ``T`` (6 s) the robot is
    *kidnapped* (teleported at least 8 m away; odometry does not see it) and
    the run goes on for 8 s more. Accuracy metrics use ticks ``0 … T-1``; the
    recovery time uses the rest.
``tide``
    ``tide_world`` (§5.3.3–5.3.5): TDoA beacons, a medium current (0.5 m/s)
    the odometry does not see.
``outliers``
    ``walls_30x20`` with 30 % reverberation outliers and 10 % missed pings.

Per run (setting, variant, budget N, trajectory), against ground truth:
RMSE and maximum position error, tracking RMSE (after the first 2 s), time
until the error stays under one cell, the rates of Fig. 6.16 (estimate in an
obstacle / off the map while the robot is free = the thesis's "true
negative"; robot in an obstacle while the estimate is free = "false
positive", zero by construction here since the simulator never lets a robot
into an obstacle; estimate in the robot's cell = "true positive"), recovery
time after the kidnapping, and update time per step (predict + update, wall
clock). References for scale, on the same trajectories: the Cramér–Rao bound
of the beacon geometry for one reading (RMS over the run of
``sqrt(trace(CRB))``), and the ``standard`` filter with ``--ref-particles``
(100,000) on the first ``--ref-trajectories`` trajectories of each setting.

Budget: ``N`` particles per variant; ``preprocessed_triple`` spreads its four
start batches over the budget (``N/4`` each, ``N/4`` running); ``kld`` uses
``N`` as its maximum.

Honest uncertainty: per run, the fraction of steps whose error lies inside
the χ²(2) 95 % ellipse of the published covariance (and inside the "2σ"
ellipse, Mahalanobis distance ≤ 2, which holds 86.5 % of a calibrated 2-D
Gaussian), with and without the filter's covariance floor. The variant
``--candidate`` (default: the default variant) is checked against the
done-when criteria of issue 11 (median tracking RMSE ≤ 1.05 × the better of
``standard`` and ``kld``, first-estimate error ≤ 0.9 × ``standard``'s,
kidnap recovery ≥ 95 % with a Wilson interval) and compared with them
trajectory by trajectory (Wilcoxon signed-rank test). ``--generated
FAMILY:SEED,...`` adds settings on generated worlds
(:mod:`msl_sim.scenario.generate`), run like ``walls``.

Outputs in ``--out``: ``runs.csv`` (one row per run), ``summary.csv`` and
``summary.md`` (per setting, variant, N), ``error_over_time.png``,
``trajectories_<setting>.png`` (belief vs truth of one long run routed from
the upper left to the lower right, in the style of Figs. 6.8–6.15).
``--quick`` runs a small version (< 30 s) for tests.

Modules: :mod:`~msl_localization.locbench.data` (data types),
:mod:`~msl_localization.locbench.sim` (settings, simulation),
:mod:`~msl_localization.locbench.run` (the filter runs),
:mod:`~msl_localization.locbench.stats` (metrics, summaries),
:mod:`~msl_localization.locbench.report` (tables),
:mod:`~msl_localization.locbench.plots` (figures),
:mod:`~msl_localization.locbench.cli` (the command). This package re-exports
their public names.
"""

from msl_localization.locbench.cli import check_options, main, main_cli, parse_args
from msl_localization.locbench.data import RunResult, Setting, Trajectories
from msl_localization.locbench.plots import plot_errors, plot_trajectories
from msl_localization.locbench.report import markdown_table
from msl_localization.locbench.run import Plan, base_config, run_filter, run_trajectory
from msl_localization.locbench.sim import crb_rms, load_world, settings, simulate, simulate_route
from msl_localization.locbench.stats import (
    TRACK_AFTER_S,
    first_time_staying_below,
    metrics,
    summarize,
)

__all__ = [
    "TRACK_AFTER_S",
    "Plan",
    "RunResult",
    "Setting",
    "Trajectories",
    "base_config",
    "check_options",
    "crb_rms",
    "first_time_staying_below",
    "load_world",
    "main",
    "main_cli",
    "markdown_table",
    "metrics",
    "parse_args",
    "plot_errors",
    "plot_trajectories",
    "run_filter",
    "run_trajectory",
    "settings",
    "simulate",
    "simulate_route",
    "summarize",
]
