"""``inhand bench all`` and the budget table: one row per budget, judged against its bound."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from inhand.cli.main import main
from inhand.errors import ConfigError
from inhand.experiments.bench_all import METHOD_BENCHES, BenchAllConfig, _rows
from inhand.experiments.budgets import BUDGETS, budget_criterion, budget_for


def test_every_method_has_a_budget_in_its_period() -> None:
    assert set(METHOD_BENCHES) == {"reorient", "visuotactile", "rigidity", "threshold", "haptic"}
    s1 = budget_for("reorient", "controller_tick_p99_us")
    assert s1.budget_us == pytest.approx(1000.0)  # s1 at 100 Hz: p99 <= 1 ms (issue 13)
    for b in BUDGETS:
        assert 0 < b.budget_us <= b.period_s * 1e6
    with pytest.raises(ConfigError, match="reorient:nope"):
        budget_for("reorient", "nope")
    with pytest.raises(ConfigError, match="benches must be some of"):
        BenchAllConfig(benches=("reorient", "bogus"))


def test_a_budget_holds_only_at_or_under_its_bound() -> None:
    b = budget_for("rigidity", "controller_tick_p99_us")
    under = budget_criterion("rigidity", b.metric, {b.metric: b.budget_us})
    over = budget_criterion("rigidity", b.metric, {b.metric: b.budget_us * 1.01})
    missing = budget_criterion("rigidity", b.metric, {})
    assert under.passed and not over.passed and not missing.passed


def test_rows_judge_each_figure_against_its_budget() -> None:
    metrics = {
        "threshold": {"sample_p99_us": 3000.0, "servo_tick_p99_us": 10.0, "bare_step_us": 20.0,
                      "tick_over_physics_ratio": 0.2},
        "haptic": {"failure": "the trial never tracked"},
    }  # fmt: skip
    rows = {(r["bench"], r["metric"]): r for r in _rows(metrics)}
    assert set(rows) == {("threshold", "sample_p99_us"), ("threshold", "servo_tick_p99_us"),
                         ("haptic", "tracker_update_p50_us")}  # fmt: skip
    assert not rows[("threshold", "sample_p99_us")]["holds"]  # 3 ms > 2.5 ms
    assert rows[("threshold", "servo_tick_p99_us")]["holds"]
    haptic = rows[("haptic", "tracker_update_p50_us")]
    assert not haptic["holds"] and math.isnan(haptic["value_us"]) and haptic["failure"]


def test_bench_all_writes_its_table_and_criteria(tmp_path: Path) -> None:
    out = tmp_path / "all"
    assert main(["bench", "all", "--smoke", "--out", str(out)]) == 0
    doc = json.loads((out / "results.json").read_text())
    with (out / "bench_all.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [r["metric"] for r in rows] == [
        "sample_p99_us", "servo_tick_p99_us", "tracker_update_p50_us"
    ]  # fmt: skip
    for r in rows:  # the table's figure is the benchmark's own, and its verdict the criterion's
        value = doc["metrics"][r["bench"]][r["metric"]]
        assert float(r["value_us"]) == pytest.approx(value)
        (c,) = [c for c in doc["criteria"] if c["name"] == f"{r['bench']}.{r['metric']}"]
        assert (r["holds"] == "True") == c["passed"] == (value <= float(r["budget_us"]))
    assert (out / "bench_all.png").is_file()


def test_the_reorient_bench_profiles_its_rotation_loop(tmp_path: Path) -> None:
    from inhand.experiments.bench import ReorientBench, bench_reorient

    trial = ReorientBench().fast_config().trial
    path = tmp_path / "tick_profile.txt"
    figures = bench_reorient(trial, profile_to=path)
    text = path.read_text()
    assert "by own time" in text and "by cumulative time" in text
    assert "mj_step" in text and "circular_reorientation.py" in text  # plant and controller
    assert figures["controller_tick_p50_us"] > 0
