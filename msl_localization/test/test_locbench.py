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
    t0 = time.perf_counter()
    code = lb.main(["--quick", "--out", str(tmp_path), "--no-progress"])
    elapsed = time.perf_counter() - t0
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
    for name in ("error_over_time.png", "trajectories_walls.png", "trajectories_tide.png"):
        assert (tmp_path / name).stat().st_size > 10_000
    # < 30 s on an idle machine; generous here because the machine is shared
    assert elapsed < 90, elapsed


def test_bad_arguments_exit_with_code_2(tmp_path: Path) -> None:
    assert lb.main(["--quick", "--variants", "amcl", "--out", str(tmp_path)]) == 2
    assert lb.main(["--quick", "--budgets", "4", "--out", str(tmp_path)]) == 2
    assert lb.main(["--quick", "--budgets", "many", "--out", str(tmp_path)]) == 2
