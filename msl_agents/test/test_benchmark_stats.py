"""Benchmark statistics: matching, AUC, intervals, summaries, scaling; the CLI."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from msl_agents.benchmark import cli, stats
from msl_runtime.errors import EXIT_INVALID_INPUT


def test_hungarian_matching_counts_duplicates_once_and_ignores_far_declarations():
    truth = np.array([[0.0, 0.0], [10.0, 0.0]])
    declared = np.array([[0.2, 0.0], [0.4, 0.0], [10.0, 0.5], [30.0, 0.0]])
    tp, err = stats.match_declarations(declared, truth, radius=1.0)
    assert tp == 2  # two reports of source 0 count once; the far one not at all
    assert err == pytest.approx((0.2 + 0.5) / 2)
    assert stats.match_declarations(np.zeros((0, 2)), truth, 1.0)[0] == 0


def test_auc_rewards_finding_sources_early():
    assert stats.auc([0.0, 0.0], 2, 100.0) == pytest.approx(1.0)
    assert stats.auc([], 2, 100.0) == 0.0
    assert stats.auc([100.0], 2, 100.0) == pytest.approx(0.25)  # half the sources, half the time
    assert stats.auc([250.0], 1, 100.0) == 0.0  # after the 2 T_cov horizon


def test_binomial_intervals_are_wilson_and_clopper_pearson():
    lo, hi = stats.proportion_ci(0, 10, "wilson")
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    lo, hi = stats.proportion_ci(0, 10, "exact")
    assert lo == 0.0 and hi == pytest.approx(0.3085, abs=1e-4)
    assert math.isnan(stats.proportion_ci(0, 0)[0])


def _row(strategy, seed, success, t, family="open", study="main", n=2):
    return {"scenario": f"{family}_{seed}", "family": family, "strategy": strategy, "seed": seed,
            "success": success, "time_all_sources_s": t if success else math.nan,
            "time_over_tcov": t / 100.0 if success else math.nan, "declared": 2,
            "true_matches": 1, "sources_total": 2, "sources_confirmed": 2 if success else 1,
            "matched_error_m": 0.5, "auc": 0.5, "false_reports": 1, "study": study,
            "n_search": n, "t_cov_s": 100.0, "found_times_s": f"{t / 2:.1f} {t:.1f}"}


def test_summary_takes_medians_over_successes_only_and_ratios_to_the_lawnmower():
    rows = [_row("lawnmower", s, True, 100.0 + s) for s in range(4)]
    rows += [_row("frontier", 0, True, 50.0), _row("frontier", 1, False, 0.0),
             _row("frontier", 2, True, 70.0), _row("frontier", 3, False, 0.0)]
    stats.add_lawnmower_ratio(rows)
    summ = {(s["family"], s["strategy"]): s for s in stats.summarise(rows)}
    f = summ[("open", "frontier")]
    assert f["n"] == 4 and f["failures"] == 2 and f["p_fail"] == 0.5
    assert f["t_med"] == pytest.approx(60.0)
    assert f["lm_med"] == pytest.approx(np.median([50 / 100, 70 / 102]))
    assert f["precision"] == 0.5 and f["recall"] == 0.5
    assert summ[("all", "frontier")]["n"] == 4


def test_scaling_speedup_is_relative_to_one_agent():
    rows = [_row("lawnmower", 0, True, 400.0, study="scaling", n=1),
            _row("lawnmower", 0, True, 100.0, study="scaling", n=4)]
    sc = stats.scaling(rows)
    four = next(s for s in sc if s["n_search"] == 4)
    assert four["speedup"] == pytest.approx(4.0) and four["independent"] == 2.0


def test_fraction_curve_is_the_mean_fraction_confirmed_by_t():
    rows = [_row("x", 0, True, 100.0)]  # sources at t = 50 and 100 s, T_cov = 100 s
    f = stats.fraction_curve(rows, np.array([0.0, 0.6, 1.0, 2.0]))
    np.testing.assert_allclose(f, [0.0, 0.5, 1.0, 1.0])


def test_cli_rejects_unknown_families_and_strategies_naming_them(capsys):
    assert cli.main(["--families", "volcano"]) == EXIT_INVALID_INPUT
    assert "volcano" in capsys.readouterr().err
    assert cli.main(["--strategies", "teleport"]) == EXIT_INVALID_INPUT
    assert "teleport" in capsys.readouterr().err
    assert cli.main(["--scenarios", "/no/such.yaml"]) == EXIT_INVALID_INPUT
    assert "such.yaml" in capsys.readouterr().err


@pytest.mark.slow
def test_quick_run_writes_results_summary_and_plots(tmp_path):
    out = tmp_path / "b"
    assert cli.main(["--quick", "--workers", "1", "--out", str(out)]) == 0
    with (out / "results.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    required = ("scenario, family, strategy, seed, success, termination, sim_time_s, "
                "time_all_sources_s, sources_total, sources_confirmed, false_reports, "
                "false_confirmations, coverage, mean_report_error_m, path_length_m").split(", ")
    assert set(required) <= set(rows[0])
    main = [r for r in rows if r["study"] == "main"]
    assert {r["strategy"] for r in main} == {"lawnmower", "random_walk", "frontier"}
    assert len(main) == 3 * 2
    text = (out / "summary.md").read_text()
    assert "P(fail)" in text and "Scaling" in text
    for f in ("fraction_found.png", "success.png", "scaling.png", "summary.json"):
        assert (out / f).stat().st_size > 0
    again = tmp_path / "again"  # the tables can be rebuilt from the saved reports
    assert cli.main(["--from-reports", str(out / "reports.jsonl"), "--out", str(again)]) == 0
    assert (again / "results.csv").read_text() == (out / "results.csv").read_text()
