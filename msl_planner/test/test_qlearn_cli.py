"""The msl-qlearn command writes its CSVs, summary and figures (tiny settings)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from msl_planner.errors import EXIT_INVALID_INPUT
from msl_planner.qlearn_cli import main


def test_experiment_writes_runs_curves_summary_and_figures(tmp_path: Path) -> None:
    out = tmp_path / "q"
    code = main(["--agents", "1", "4", "--seeds", "1", "--episodes", "6", "--max-steps", "60",
                 "--out", str(out)])
    assert code == 0
    runs = list(csv.DictReader((out / "runs.csv").open()))
    assert [r["agents"] for r in runs] == ["1", "4"]
    assert {"episodes_to_converge", "cpu_to_converge_s", "policy_agreement_0",
            "J_opt_1"} <= set(runs[0])
    curves = list(csv.DictReader((out / "curves.csv").open()))
    assert len(curves) == 12 and {"cpu_s", "mean_return", "J_0", "J_1"} <= set(curves[0])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["value_iteration"]["door open"]["J_start"] == 72.0
    for name in ("fig_6_1_world.png", "fig_6_2_agents_1.png", "fig_6_3_agents_4.png",
                 "convergence.png"):
        assert (out / name).stat().st_size > 1000


def test_bad_setting_exits_with_code_2(tmp_path: Path, capsys) -> None:
    assert main(["--alpha", "0", "--out", str(tmp_path)]) == EXIT_INVALID_INPUT
    assert "alpha" in capsys.readouterr().err
