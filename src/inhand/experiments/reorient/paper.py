"""``reorient-paper``: the three cases of s1 Sec. III in both feedback modes, side by side."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from inhand.control.circular_reorientation import FeedbackMode
from inhand.errors import ConfigError
from inhand.experiments.results import ExperimentResult
from inhand.experiments.table import format_table

from .config import FINGERTIP_SENSORS, PAPER_CASES, FingertipSensor, ReorientExperimentConfig
from .run import run_trial, write_outputs

__all__ = ["PaperConfig", "run_paper_cases"]


@dataclass(frozen=True, kw_only=True)
class PaperConfig:
    """The paper's cases (palm-frame x 35 deg, y 15 deg, z 50 deg) on one object.

    Attributes:
        object_name: catalog object (default: the reorient default object).
        seed: seed of the sensor noise.
        modes: feedback modes compared.
        fingertip_sensor: "force" (default) or "tactile" fingertips
            (:attr:`ReorientExperimentConfig.fingertip_sensor`).
    """

    object_name: str = "cube_50"
    seed: int = 0
    modes: tuple[FeedbackMode, ...] = (FeedbackMode.TOUCH, FeedbackMode.NONE)
    fingertip_sensor: FingertipSensor = "force"

    def __post_init__(self) -> None:
        if self.seed < 0:
            raise ConfigError(f"seed must be >= 0, got {self.seed}")
        if self.fingertip_sensor not in FINGERTIP_SENSORS:
            raise ConfigError(
                f"fingertip sensor {self.fingertip_sensor!r} unknown; use one of "
                f"{', '.join(FINGERTIP_SENSORS)}"
            )


def run_paper_cases(config: PaperConfig, out_dir: Path, show_progress: bool) -> ExperimentResult:
    """Run every (case, mode); each writes its own folder; a summary table and bar plot here."""
    from inhand.viz.plots import plot_commanded_vs_achieved

    rows: list[dict[str, Any]] = []
    jobs = [(case, mode) for case in PAPER_CASES for mode in config.modes]
    for case, mode in tqdm(jobs, unit="trial", disable=not show_progress):
        axis, angle = PAPER_CASES[case]
        cfg = dataclasses.replace(
            ReorientExperimentConfig(),
            axis_W=axis,
            angle_deg=angle,
            feedback=mode,
            object_name=config.object_name,
            seed=config.seed,
            fingertip_sensor=config.fingertip_sensor,
        )
        outcome = run_trial(cfg)
        sub = out_dir / f"{case}_{mode.value}"
        sub.mkdir(parents=True, exist_ok=True)
        write_outputs(outcome, sub)
        m = outcome.result.metrics
        rows.append({"case": f"{case} {angle:g} deg", "feedback": mode.value,
                     "status": outcome.result.status, **m})  # fmt: skip
        (out_dir / "cases.json").write_text(json.dumps(rows, indent=1, default=str) + "\n")
    keys = ("achieved_angle_deg", "estimated_angle_deg", "off_axis_deg", "dropped",
            "force_rms_error_n", "controller_status")  # fmt: skip
    table = [[r["case"], r["feedback"], *(r.get(k, float("nan")) for k in keys)] for r in rows]
    print(format_table(["case", "feedback", "achieved", "estimated", "off-axis", "dropped",
                        "force rms N", "controller"], table))  # fmt: skip
    labels = [f"{r['case'].split()[0]} {r['feedback']}" for r in rows]
    plot_commanded_vs_achieved(
        labels,
        [float(r.get("commanded_angle_deg", np.nan)) for r in rows],
        [float(r.get("achieved_angle_deg", np.nan)) for r in rows],
        [float(r.get("estimated_angle_deg", np.nan)) for r in rows],
        out_dir / "commanded_vs_achieved.png",
    )
    result = ExperimentResult(
        experiment="reorient-paper",
        status="ok",
        failure_reason="",
        seed=config.seed,
        config=config,
        metrics={"cases": rows},
        artifacts=["cases.json", "commanded_vs_achieved.png"],
    )
    result.write(out_dir)
    print(f"wrote {out_dir / 'results.json'} and one folder per case")
    return result
