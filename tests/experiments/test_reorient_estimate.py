"""The reorient progress bar's total is what a trial is expected to take, not its time limit: the
estimate follows the controller's step rule and lands near a real run's simulated time."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest

from inhand.control.circular_reorientation import FeedbackMode
from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.reorient.estimate import (
    grasp_time_estimate_s,
    rotation_time_estimate_s,
    trial_time_estimate_s,
)
from inhand.experiments.reorient.experiment import ReorientExperiment
from inhand.experiments.run_context import RunContext
from inhand.experiments.skeleton import run_experiment

TOLERANCE = 0.25
"""|real - estimate| / real allowed (measured 0.86 to 1.14 over nine settings; 10 deg touch:
7.41 s real against 8.54 s)."""


def test_without_feedback_the_rotation_is_the_start_ramp_then_full_steps() -> None:
    """0.05 deg per 10 ms tick, reached linearly over 2 s: the ramp turns 5 deg in 2 s, the other
    5 deg of a 10 deg task take 1 s more (and one tick to reach the step's full size)."""
    cfg = ReorientExperimentConfig(angle_deg=10.0).with_feedback(FeedbackMode.NONE)
    assert rotation_time_estimate_s(cfg) == pytest.approx(3.0, abs=0.011)
    assert rotation_time_estimate_s(dataclasses.replace(cfg, angle_deg=-10.0)) == (
        rotation_time_estimate_s(cfg)
    )


def test_touch_feedback_slows_near_the_goal_and_the_limit_caps_the_estimate() -> None:
    none = ReorientExperimentConfig().with_feedback(FeedbackMode.NONE)
    touch = ReorientExperimentConfig()
    assert rotation_time_estimate_s(touch) > rotation_time_estimate_s(none) + 2.0
    short = dataclasses.replace(touch, rotation_time_limit_s=1.5)
    assert rotation_time_estimate_s(short) == pytest.approx(1.5)
    angles = [5.0, 15.0, 35.0, 90.0]
    times = [rotation_time_estimate_s(dataclasses.replace(touch, angle_deg=a)) for a in angles]
    assert times == sorted(times)
    # the grasp closes at 30 mm/s across the 65 mm opening, then settles 0.3 s
    assert grasp_time_estimate_s(touch) == pytest.approx(0.065 / 0.03 + 0.3)


def test_the_bar_total_is_the_estimate_and_a_short_real_run_lands_within_tolerance(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    bars: list[dict[str, Any]] = []
    original = RunContext.progress

    def spy(self: RunContext, total: float, unit: str, desc: str = "", **kw: Any) -> Any:
        bar = original(self, total, unit, desc, **kw)
        bars.append({"limit": total, "estimate": kw.get("estimate"), "total": bar.total})
        return bar

    monkeypatch.setattr(RunContext, "progress", spy)
    config = ReorientExperimentConfig(angle_deg=10.0)
    report = run_experiment(ReorientExperiment(), config, tmp_path, echo=False)
    assert report.result.status == "ok", report.result.failure_reason
    real = float(report.result.metrics["sim_time_s"])
    expected = trial_time_estimate_s(config)
    assert len(bars) == 1 and bars[0]["estimate"] == expected
    assert bars[0]["total"] == pytest.approx(expected)
    assert abs(real - expected) <= TOLERANCE * real, (real, expected)
    # the time limits, the bar's old total, are far off: 13 s for a 7.4 s run
    assert bars[0]["limit"] > 1.5 * real
