"""``reorient-paper``: the three cases of s1 Sec. III in both feedback modes, side by side.

Each (case, mode) runs the ``reorient`` experiment through the skeleton into its own folder
(``x_touch/``, ...: results.json, trajectory, plots); this folder gets the table, the bar plot and
the paper's bar as criteria: with touch feedback every case achieves within 10 % of gamma, at
most 5 deg off-axis, not dropped, force RMS about the targets at most 1 N.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from inhand.control.circular_reorientation import FeedbackMode
from inhand.errors import ConfigError
from inhand.experiments.criteria import Criterion, at_most, is_true, within
from inhand.experiments.skeleton import Experiment, Outcome, RunContext, check_seed, run_experiment
from inhand.runtime.plant_host import Transport, check_transport

from .config import FINGERTIP_SENSORS, PAPER_CASES, FingertipSensor, ReorientExperimentConfig
from .experiment import ReorientExperiment
from .options import add_fingertip_sensor, add_transport, check_object, fingertip_sensor, transport

__all__ = ["PaperConfig", "ReorientPaperExperiment"]

#: The s1 paper cases' bar (issue 2): |achieved / gamma - 1| <= 10 %, off-axis <= 5 deg, force RMS
#: about the targets <= 1 N, with touch feedback.
PAPER_FRACTION_BAND = (0.9, 1.1)
PAPER_OFF_AXIS_DEG = 5.0
PAPER_FORCE_RMS_N = 1.0

_TABLE_KEYS = (
    "achieved_angle_deg",
    "estimated_angle_deg",
    "off_axis_deg",
    "dropped",
    "force_rms_error_n",
    "controller_status",
)


@dataclass(frozen=True, kw_only=True)
class PaperConfig:
    """The paper's cases (palm-frame x 35 deg, y 15 deg, z 50 deg) on one object.

    Attributes:
        object_name: catalog object (default: the reorient default object).
        seed: seed of the sensor noise.
        modes: feedback modes compared.
        fingertip_sensor: "force" (default) or "tactile" fingertips
            (:attr:`ReorientExperimentConfig.fingertip_sensor`).
        cases: which of the paper's cases to run (``x``, ``y``, ``z``).
        rotation_time_limit_s: None: each case's default limit; a number shortens every case
            (smoke tests).
        transport: where each trial's plant runs (:attr:`ReorientExperimentConfig.transport`).
    """

    object_name: str = "cube_50"
    seed: int = 0
    modes: tuple[FeedbackMode, ...] = (FeedbackMode.TOUCH, FeedbackMode.NONE)
    fingertip_sensor: FingertipSensor = "force"
    cases: tuple[str, ...] = tuple(PAPER_CASES)
    rotation_time_limit_s: float | None = None
    transport: Transport = "local"

    def __post_init__(self) -> None:
        check_seed(self.seed)
        check_transport(self.transport)
        if self.fingertip_sensor not in FINGERTIP_SENSORS:
            raise ConfigError(
                f"fingertip sensor {self.fingertip_sensor!r} unknown; use one of "
                f"{', '.join(FINGERTIP_SENSORS)}"
            )
        unknown = [c for c in self.cases if c not in PAPER_CASES]
        if unknown or not self.cases:
            raise ConfigError(f"cases {list(self.cases)} must be some of {list(PAPER_CASES)}")

    def trial(self, case: str, mode: FeedbackMode) -> ReorientExperimentConfig:
        """The ``reorient`` config of one (case, mode)."""
        axis, angle = PAPER_CASES[case]
        return ReorientExperimentConfig(
            axis_W=axis,
            angle_deg=angle,
            object_name=self.object_name,
            seed=self.seed,
            fingertip_sensor=self.fingertip_sensor,
            rotation_time_limit_s=self.rotation_time_limit_s,
            transport=self.transport,
        ).with_feedback(mode)


class ReorientPaperExperiment(Experiment[PaperConfig]):
    """s1 Sec. III: x 35, y 15, z 50 deg, each in every feedback mode."""

    name = "reorient-paper"
    summary = "s1 Sec. III cases (x 35, y 15, z 50 deg) in both feedback modes, side by side"

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument("--object", default="cube_50", help="catalog object name")
        p.add_argument(
            "--cases",
            default=",".join(PAPER_CASES),
            help="which of the paper's cases, comma-separated: "
            + ", ".join(f"{c} ({a:g} deg)" for c, (_, a) in PAPER_CASES.items()),
        )
        add_fingertip_sensor(p)
        add_transport(p)

    def config_from_args(self, args: argparse.Namespace) -> PaperConfig:
        return PaperConfig(
            object_name=check_object(args.object, random_ok=False),
            seed=args.seed,
            fingertip_sensor=fingertip_sensor(args.fingertip_sensor),
            cases=tuple(c.strip() for c in args.cases.split(",")),
            transport=transport(args.transport),
        )

    def default_config(self) -> PaperConfig:
        return PaperConfig()

    def fast_config(self) -> PaperConfig:
        return PaperConfig(cases=("y",), rotation_time_limit_s=0.5)

    def run(self, config: PaperConfig, ctx: RunContext) -> Outcome:
        rows: list[dict[str, Any]] = []
        link = {} if config.transport == "local" else {"transport": config.transport}
        outcome = Outcome(metrics={**link, "cases": rows}, data=rows, artifacts=["cases.json"])
        ctx.keep(outcome)
        jobs = [(case, mode) for case in config.cases for mode in config.modes]
        update = ctx.progress(len(jobs), "trial")
        for case, mode in jobs:
            trial = config.trial(case, mode)
            sub = ctx.out_dir / f"{case}_{mode.value}"
            report = run_experiment(ReorientExperiment(), trial, sub, echo=False)
            if report.result.status == "error":
                raise RuntimeError(f"case {case} {mode.value}: {report.result.failure_reason}")
            rows.append(
                {
                    "case": f"{case} {trial.angle_deg:g} deg",
                    "feedback": mode.value,
                    "status": report.result.status,
                    "failure_reason": report.result.failure_reason,
                    **report.result.metrics,
                }
            )
            (ctx.out_dir / "cases.json").write_text(json.dumps(rows, indent=1, default=str) + "\n")
            update(1)
        table = [
            [r["case"], r["feedback"], *(r.get(k, float("nan")) for k in _TABLE_KEYS)] for r in rows
        ]
        header = [
            "case",
            "feedback",
            "achieved",
            "estimated",
            "off-axis",
            "dropped",
            "force rms N",
            "controller",
        ]
        outcome.tables.append(("", header, table))
        return outcome

    def criteria(self, config: PaperConfig, outcome: Outcome) -> list[Criterion]:
        out: list[Criterion] = []
        lo, hi = PAPER_FRACTION_BAND
        for r in outcome.data:
            if r["feedback"] != FeedbackMode.TOUCH.value:
                continue
            case = r["case"].split()[0]
            frac = r.get("achieved_fraction")
            dropped = r.get("dropped")
            out += [
                within(f"{case}_achieved_fraction", frac, lo, hi, "s1 case, within 10 %"),
                at_most(f"{case}_off_axis_deg", r.get("off_axis_deg"), PAPER_OFF_AXIS_DEG),
                is_true(f"{case}_not_dropped", None if dropped is None else not dropped),
                at_most(f"{case}_force_rms_error_n", r.get("force_rms_error_n"), PAPER_FORCE_RMS_N),
            ]
        return out

    def plots(self, config: PaperConfig, outcome: Outcome, out_dir: Path) -> list[str]:
        from inhand.viz.plots import plot_commanded_vs_achieved

        rows = outcome.data
        if not rows:
            return []
        labels = [f"{r['case'].split()[0]} {r['feedback']}" for r in rows]
        plot_commanded_vs_achieved(
            labels,
            [float(r.get("commanded_angle_deg", np.nan)) for r in rows],
            [float(r.get("achieved_angle_deg", np.nan)) for r in rows],
            [float(r.get("estimated_angle_deg", np.nan)) for r in rows],
            out_dir / "commanded_vs_achieved.png",
            title=f"reorient-paper: Allegro hand, {config.object_name}, seed {config.seed}: "
            "commanded vs achieved rotation per s1 case (achieved at the end of the rotation)",
        )
        return ["commanded_vs_achieved.png"]

    def headline(self, config: PaperConfig) -> str:
        link = "" if config.transport == "local" else f", plant over {config.transport}"
        return (
            f"reorient-paper: {config.object_name}, cases {','.join(config.cases)}, seed "
            f"{config.seed}{link} (one folder per case)"
        )
