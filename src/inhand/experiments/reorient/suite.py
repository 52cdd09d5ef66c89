"""``reorient-suite``: s1 over N random objects and random axes, in both feedback modes."""

from __future__ import annotations

import csv
import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from inhand.control.circular_reorientation import FeedbackMode
from inhand.errors import ConfigError
from inhand.experiments.results import ExperimentResult, wilson_interval
from inhand.experiments.table import format_table

from .config import FingertipSensor, ReorientExperimentConfig
from .run import run_trial

__all__ = ["SuiteConfig", "run_suite", "suite_trials"]


@dataclass(frozen=True, kw_only=True)
class SuiteConfig:
    """A suite of random trials.

    Attributes:
        trials: number of (object, axis) draws; each runs once per feedback mode.
        angle_deg: rotation per trial, deg.
        seed: seed of the draws (trial i uses seed*1000 + i for its object and noise, so
            suites with different seeds share no trial).
        modes: feedback modes compared side by side.
        fingertip_sensor: "force" (default) or "tactile" fingertips
            (:attr:`ReorientExperimentConfig.fingertip_sensor`).
    """

    trials: int = 30
    angle_deg: float = 20.0
    seed: int = 0
    modes: tuple[FeedbackMode, ...] = (FeedbackMode.TOUCH, FeedbackMode.NONE)
    fingertip_sensor: FingertipSensor = "force"

    def __post_init__(self) -> None:
        if not 1 <= self.trials <= 1000:
            raise ConfigError(f"trials must be between 1 and 1000, got {self.trials}")
        if self.seed < 0:
            raise ConfigError(f"seed must be >= 0, got {self.seed}")
        # validates the angle and the sensor
        ReorientExperimentConfig(angle_deg=self.angle_deg, fingertip_sensor=self.fingertip_sensor)


def suite_trials(config: SuiteConfig) -> list[ReorientExperimentConfig]:
    """Per-trial configs: a random object and a random unit axis each, shared by both modes."""
    rng = np.random.default_rng(config.seed)
    out = []
    for i in range(config.trials):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        out.append(
            ReorientExperimentConfig(
                axis_W=(float(axis[0]), float(axis[1]), float(axis[2])),
                angle_deg=config.angle_deg,
                object_name="random",
                seed=config.seed * 1000 + i,
                fingertip_sensor=config.fingertip_sensor,
            )
        )
    return out


def run_suite(config: SuiteConfig, out_dir: Path, show_progress: bool) -> ExperimentResult:
    """Run every trial in both modes; write rows (CSV + JSON) and the success rates."""
    base = suite_trials(config)
    rows: list[dict[str, Any]] = []
    bar = tqdm(total=len(base) * len(config.modes), unit="trial", disable=not show_progress)
    csv_path = out_dir / "trials.csv"
    try:
        for i, trial in enumerate(base):
            for mode in config.modes:
                cfg = dataclasses.replace(trial, feedback=mode)
                outcome = run_trial(cfg)
                m = outcome.result.metrics
                rows.append(
                    {
                        "trial": i,
                        "feedback": mode.value,
                        "seed": cfg.seed,
                        "object": outcome.result.object.get("shape", ""),
                        "axis": ",".join(f"{v:.3f}" for v in cfg.axis_W),
                        "status": outcome.result.status,
                        "failure_reason": outcome.result.failure_reason,
                        "success": bool(m.get("success", False)),
                        "achieved_angle_deg": m.get("achieved_angle_deg", float("nan")),
                        "off_axis_deg": m.get("off_axis_deg", float("nan")),
                        "estimated_angle_deg": m.get("estimated_angle_deg", float("nan")),
                        "dropped": m.get("dropped"),  # None: never grasped
                        "broken": m.get("broken"),
                        "force_rms_error_n": m.get("force_rms_error_n", float("nan")),
                        "controller_status": m.get("controller_status", ""),
                        "grasp_settled": m.get("grasp_settled"),  # False: let go at the limit
                    }
                )
                _write_csv(csv_path, rows)  # nothing lost if a later trial dies
                bar.update(1)
    finally:
        bar.close()
    metrics: dict[str, Any] = {}
    table = []
    for mode in config.modes:
        mine = [r for r in rows if r["feedback"] == mode.value]
        k = sum(r["success"] for r in mine)
        lo, hi = wilson_interval(k, len(mine))
        metrics[mode.value] = {
            "trials": len(mine),
            "successes": k,
            "success_rate": k / len(mine) if mine else 0.0,
            "wilson95_low": lo,
            "wilson95_high": hi,
            "dropped": sum(r["dropped"] is True for r in mine),
            "not_grasped": sum(r["dropped"] is None for r in mine),
            "released_unsettled": sum(r["grasp_settled"] is False for r in mine),
            "median_achieved_fraction": float(
                np.nanmedian([r["achieved_angle_deg"] / config.angle_deg for r in mine])
            )
            if mine
            else float("nan"),
        }
        table.append(
            [
                mode.value,
                f"{k}/{len(mine)}",
                k / max(1, len(mine)),
                f"[{lo:.2f}, {hi:.2f}]",
                metrics[mode.value]["not_grasped"],
                metrics[mode.value]["released_unsettled"],
                metrics[mode.value]["dropped"],
                metrics[mode.value]["median_achieved_fraction"],
            ]
        )
    (out_dir / "trials.json").write_text(json.dumps(rows, indent=1, default=str) + "\n")
    print(
        format_table(
            [
                "feedback",
                "successes",
                "rate",
                "wilson 95 %",
                "not grasped",
                "let go unsettled",
                "dropped",
                "median achieved/cmd",
            ],
            table,
        )
    )
    result = ExperimentResult(
        experiment="reorient-suite",
        status="ok",
        failure_reason="",
        seed=config.seed,
        config=config,
        metrics=metrics,
        artifacts=["trials.csv", "trials.json"],
    )
    result.write(out_dir)
    print(f"wrote {out_dir / 'results.json'}, {csv_path}")
    return result


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
