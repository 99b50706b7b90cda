"""msl-optbench: statistics, HYB-vs-DE rule, budget accounting, CLI and outputs."""

import csv
import json

import numpy as np
import pytest

from msl_agents.errors import EXIT_INVALID_INPUT
from msl_agents.optbench import (
    BenchConfig,
    anova_posthoc,
    compare_hyb_de,
    config_from_args,
    main,
    run_benchmark,
    run_one,
)


def test_anova_posthoc_separates_clearly_different_groups():
    rng = np.random.default_rng(0)
    groups = {
        "A": rng.normal(0.0, 1.0, 20),
        "B": rng.normal(0.1, 1.0, 20),
        "C": rng.normal(10.0, 1.0, 20),
    }
    res = anova_posthoc(groups)
    assert res["p"] < 1e-10
    for test in ("scheffe", "tukey"):
        assert set(res[test]["A"]) == {"C"}
        assert set(res[test]["B"]) == {"C"}
        assert res[test]["C"] == []


def test_anova_posthoc_finds_nothing_among_equal_groups():
    rng = np.random.default_rng(1)
    res = anova_posthoc({k: rng.normal(0, 1, 20) for k in "ABC"})
    assert res["p"] > 0.05
    assert all(v == [] for v in res["scheffe"].values())


def test_anova_with_zero_variance_everywhere_is_undefined_but_still_ranks():
    res = anova_posthoc({"A": np.full(20, 500.0), "B": np.full(20, 500.0), "C": np.full(20, 20.0)})
    assert np.isnan(res["p"])
    assert res["scheffe"]["C"] == ["A", "B"] and res["scheffe"]["A"] == []
    same = anova_posthoc({"A": np.zeros(5), "B": np.zeros(5)})
    assert np.isnan(same["p"]) and same["tukey"] == {"A": [], "B": []}


def test_scheffe_is_more_conservative_than_tukey():
    rng = np.random.default_rng(3)
    groups = {k: rng.normal(m, 1.0, 20) for k, m in zip("ABC", [0, 0.5, 0.9], strict=True)}
    res = anova_posthoc(groups)
    n_s = sum(len(v) for v in res["scheffe"].values())
    n_t = sum(len(v) for v in res["tukey"].values())
    assert n_s <= n_t


def test_hyb_against_de_rule():
    tol = 1e-4
    ok, bad = np.zeros(20), np.full(20, 1.0)
    assert compare_hyb_de(ok, ok, ok, ok, tol) == "tie"
    assert compare_hyb_de(ok, bad, ok, bad, tol) == "win"
    assert compare_hyb_de(bad, ok, bad, ok, tol) == "loss"
    assert compare_hyb_de(bad, bad * 2, bad, bad * 2, tol) == "win"
    assert compare_hyb_de(bad, bad, bad, bad, tol) == "tie"


@pytest.mark.parametrize("alg", ["DE", "DA", "HYB"])
def test_runs_use_at_most_the_budget_and_record_evaluations_to_f_opt(alg):
    row = run_one("F7", alg, 0, 600, 0)
    assert 0 < row["evals_used"] <= 600
    if row["reached"]:
        assert 1 <= row["evals_to_target"] <= row["evals_used"]
        assert abs(row["error"]) <= 1e-4
    else:
        assert row["evals_to_target"] == ""


def test_runs_are_deterministic_and_share_seeds_across_algorithms():
    a = run_one("F3", "GA", 2, 500, 7)
    b = run_one("F3", "GA", 2, 500, 7)
    assert a["best_f"] == b["best_f"] and a["x1"] == b["x1"]
    ga, poly = run_one("F3", "GA", 2, 50, 7), run_one("F3", "POLY", 2, 50, 7)
    assert ga["best_f"] == poly["best_f"]  # same initial population for the same seed


def test_cli_rejects_invalid_arguments_with_exit_code_2(capsys, tmp_path):
    assert main(["--functions", "F99", "--out", str(tmp_path)]) == EXIT_INVALID_INPUT
    assert "functions" in capsys.readouterr().err
    assert main(["--algorithms", "GA,XYZ", "--out", str(tmp_path)]) == EXIT_INVALID_INPUT
    assert main(["--runs", "1", "--out", str(tmp_path)]) == EXIT_INVALID_INPUT
    assert not any(tmp_path.iterdir())


def test_quick_defaults():
    cfg = config_from_args(["--quick"])
    assert cfg.functions == ("F1", "F7", "F15") and cfg.runs == 3 and cfg.budget == 5000
    full = config_from_args([])
    assert len(full.functions) == 30 and full.runs == 20 and full.budget == 25_000
    assert full.algorithms == ("CK", "SA", "GA", "PSO", "POLY", "HYB", "DE", "DA")


def test_small_benchmark_writes_csv_tables_and_summary(tmp_path):
    cfg = BenchConfig(
        functions=("F7", "F11"), algorithms=("GA", "HYB", "DE"), runs=2, budget=400,
        workers=1, out=tmp_path, plots=False, progress=False,
    )
    res = run_benchmark(cfg)
    rows = list(csv.DictReader((tmp_path / "runs.csv").open()))
    assert len(rows) == 2 * 3 * 2
    assert {r["algorithm"] for r in rows} == {"GA", "HYB", "DE"}
    table = (tmp_path / "table.md").read_text()
    assert "| F7 |" in table and "HYB (thesis)" in table and "HYB against DE" in table
    anova = (tmp_path / "anova.md").read_text()
    assert anova.count("## Table 4.") == 4 and "Scheffé" in anova and "Tukey" in anova
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert set(summary["solved"]) == {"GA", "HYB", "DE"}
    assert sum(res["hyb_vs_de"].values()) == 2


@pytest.mark.slow
def test_quick_benchmark_run_produces_all_outputs(tmp_path):
    assert main(["--quick", "--out", str(tmp_path), "--no-progress"]) == 0
    for name in ("runs.csv", "table.md", "anova.md", "summary.json", "fig42_orderings.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert sorted(p.name for p in (tmp_path / "boxplots").iterdir()) == [
        "F1.png", "F15.png", "F7.png"
    ]
    rows = list(csv.DictReader((tmp_path / "runs.csv").open()))
    assert len(rows) == 3 * 8 * 3


def test_tukey_decisions_match_scipy_tukey_hsd():
    from scipy import stats

    rng = np.random.default_rng(5)
    # (3 groups of 20 like the other tests: one cached studentized-range quantile)
    data = [rng.normal(0, 1, 20), rng.normal(0.8, 1, 20), rng.normal(1.1, 1, 20)]
    res = anova_posthoc(dict(zip("ABC", data, strict=True)))
    pv = stats.tukey_hsd(*data).pvalue
    means = [d.mean() for d in data]
    for i, a in enumerate("ABC"):
        expect = {b for j, b in enumerate("ABC") if means[j] > means[i] and pv[i, j] < 0.05}
        assert set(res["tukey"][a]) == expect
    assert res["tukey"]["A"]  # the data do contain a significant pair
