"""msl-locbench: metric helpers and the --quick run."""

from __future__ import annotations

import csv
import math
import time
from pathlib import Path

import numpy as np
import pytest

from msl_localization import locbench as lb
from msl_localization.filters import VARIANTS
from msl_localization.locbench.report import criteria_table, paired_table
from msl_localization.locbench.stats import inside_fraction, mahalanobis2, wilson
from msl_localization.models import GridMap


def test_time_until_the_error_stays_below_a_limit() -> None:
    dt = 0.1
    assert lb.first_time_staying_below(np.array([0.2, 0.3, 0.1]), 1.0, dt) == 0.0
    assert lb.first_time_staying_below(np.array([5.0, 0.5, 2.0, 0.5, 0.4]), 1.0, dt) == (
        pytest.approx(0.3)
    )
    assert math.isnan(lb.first_time_staying_below(np.array([0.5, 0.5, 3.0]), 1.0, dt))


def small_trajectories(est_offset: float) -> tuple[lb.Trajectories, lb.RunResult]:
    grid = np.zeros((4, 6), dtype=bool)
    grid[:, 3] = True  # a wall column x in [3, 4)
    truth = np.array([[[1.5, 1.5, 0.0], [2.5, 1.5, 0.0], [4.5, 1.5, 0.0], [5.5, 1.5, 0.0]]])
    tr = lb.Trajectories(
        setting=lb.Setting("t", "none", ticks=4),
        grid_map=GridMap(grid, 1.0),
        dt=0.1,
        truth=truth,
        odom_delta=np.zeros_like(truth),
        values=np.zeros((1, 4, 2)),
        beacon_xy=np.array([[0.0, 0.0], [6.0, 0.0]]),
        model="range",
        std=0.2,
        reference=0,
        outlier_prob=0.0,
        max_range=7.0,
        kidnap_tick=None,
    )
    est = truth[0].copy()
    est[:, 0] += est_offset
    return tr, lb.RunResult(est, np.full(4, 1e-3), np.full(4, 100))


def test_fig_6_16_rates_count_beliefs_in_walls_and_in_the_right_cell() -> None:
    tr, res = small_trajectories(0.0)
    m = lb.metrics(tr, 0, res)
    assert m["rmse"] == 0.0 and m["belief_in_wall"] == 0.0 and m["same_cell"] == 1.0
    tr, res = small_trajectories(1.0)  # estimates at x = 2.5, 3.5 (wall), 5.5, 6.5 (off the map)
    m = lb.metrics(tr, 0, res)
    assert m["belief_in_wall"] == pytest.approx(0.5)
    assert m["same_cell"] == 0.0 and m["truth_in_wall"] == 0.0
    assert m["rmse"] == pytest.approx(1.0) and math.isnan(m["recovery_s"])


@pytest.mark.slow
def test_quick_benchmark_writes_every_output(tmp_path: Path) -> None:
    t0 = time.process_time()  # CPU time: waiting for a busy machine does not count
    code = lb.main(["--quick", "--out", str(tmp_path), "--no-progress"])
    cpu = time.process_time() - t0
    assert code == 0
    rows = list(csv.DictReader(open(tmp_path / "runs.csv")))
    assert len(rows) == 3 * len(VARIANTS) * 3 * 2  # settings × variants × budgets × trajectories
    assert {r["variant"] for r in rows} == set(VARIANTS)
    summary = list(csv.DictReader(open(tmp_path / "summary.csv")))
    assert len(summary) == 3 * len(VARIANTS) * 3
    walls_kld = [r for r in summary if r["setting"] == "walls" and r["variant"] == "kld"]
    assert all(r["recovered_frac"] not in ("", "nan") for r in walls_kld)
    md = (tmp_path / "summary.md").read_text()
    assert "### walls" in md and "### tide" in md and "### outliers" in md and "×CRB" in md
    assert "### Calibration" in md and "### Done-when checks of `tempered_augmented`" in md
    assert all(0.0 <= float(r["in95"]) <= 1.0 for r in summary)
    for name in ("error_over_time.png", "trajectories_walls.png", "trajectories_tide.png"):
        assert (tmp_path / name).stat().st_size > 10_000
    # ~25 s of CPU on an idle machine; generous for a shared one (cache contention)
    assert cpu < 90, cpu


def test_bad_arguments_exit_with_code_2(tmp_path: Path) -> None:
    assert lb.main(["--quick", "--variants", "amcl", "--out", str(tmp_path)]) == 2
    assert lb.main(["--quick", "--budgets", "4", "--out", str(tmp_path)]) == 2
    assert lb.main(["--quick", "--budgets", "many", "--out", str(tmp_path)]) == 2


def test_mahalanobis_distance_and_ellipse_fractions() -> None:
    err = np.array([[1.0, 0.0], [0.0, 2.0], [0.3, 0.4], [0.1, 0.0], [np.nan, 0.0]])
    cov = np.array([[1.0, 0.0, 1.0], [4.0, 0.0, 4.0], [0.25, 0.0, 0.25],
                    [0.0, 0.0, 0.0], [np.nan, np.nan, np.nan]])
    d2 = mahalanobis2(err, cov)
    np.testing.assert_allclose(d2[:3], [1.0, 1.0, 1.0])
    assert np.isinf(d2[3]) and np.isnan(d2[4])  # collapsed covariance, unknown
    assert inside_fraction(d2, lb.stats.CHI2_2D_95) == pytest.approx(0.75)
    # a calibrated 2-D Gaussian: 95 % inside the chi²(2) ellipse, 86.5 % inside 2σ
    rng = np.random.default_rng(0)
    c = np.array([[0.04, 0.01], [0.01, 0.02]])
    e = rng.multivariate_normal([0, 0], c, 20000)
    d2 = mahalanobis2(e, np.tile([0.04, 0.01, 0.02], (20000, 1)))
    assert inside_fraction(d2, lb.stats.CHI2_2D_95) == pytest.approx(0.95, abs=0.005)
    assert inside_fraction(d2, lb.stats.CHI2_2D_2SIGMA) == pytest.approx(1 - math.exp(-2), abs=0.01)


def test_wilson_interval() -> None:
    lo, hi = wilson(50, 50)
    assert hi == 1.0 and lo == pytest.approx(0.9287, abs=1e-3)
    lo, hi = wilson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-3)
    assert all(math.isnan(v) for v in wilson(0, 0))


def summary_row(setting: str, variant: str, n: int, track: float, first: float,
                recovered: int) -> dict:
    return {"setting": setting, "variant": variant, "n": n, "runs": 20,
            "track_rmse_median_m": track, "initial_error_median_m": first,
            "recovered_runs": recovered, "recovered_frac": recovered / 20 if recovered >= 0
            else math.nan}


def test_done_when_checks_pass_and_fail_on_the_thresholds() -> None:
    rows = [
        summary_row("walls", "standard", 1000, 0.12, 0.30, 0),
        summary_row("walls", "kld", 1000, 0.10, 0.30, 20),
        summary_row("walls", "x", 1000, 0.105, 0.27, 19),  # 1.05x, 0.9x, 95 %: all just pass
        summary_row("tide", "standard", 1000, 0.10, 0.30, -1),
        summary_row("tide", "kld", 1000, 0.10, 0.30, -1),
        summary_row("tide", "x", 1000, 0.11, 0.20, -1),  # 1.10x the better one: missed
    ]
    table, ok = criteria_table(rows, "x")
    assert not ok
    walls, tide = (line for line in table.splitlines() if line.startswith("| walls") or
                   line.startswith("| tide"))
    assert "MISSED" not in walls and "19/20" in walls
    assert "1.10 MISSED" in tide
    assert criteria_table(rows[:3], "x")[1]


def test_paired_table_counts_the_trajectories_where_the_candidate_is_better() -> None:
    rows = []
    for t in range(6):
        for v, track in (("x", 0.1 + 0.01 * t), ("standard", 0.12 + 0.01 * t)):
            rows.append({"setting": "walls", "variant": v, "n": 250, "traj": t,
                         "track_rmse": track, "initial_error": 0.2})
    table = paired_table(rows, "x", ("standard", "kld"))
    line = next(r for r in table.splitlines() if r.startswith("| walls"))
    assert "| 6/6 |" in line and "standard" in line
