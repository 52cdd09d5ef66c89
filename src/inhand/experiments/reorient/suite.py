"""``reorient-suite``: s1 over N random objects and random axes, in both feedback modes."""

from __future__ import annotations

import argparse
import csv
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from inhand.control.circular_reorientation import FeedbackMode
from inhand.errors import ConfigError
from inhand.experiments.criteria import Criterion, at_least
from inhand.experiments.parallel import (
    ParallelConfig,
    add_parallel_arguments,
    default_workers,
    map_trials,
    parallel_from_args,
)
from inhand.experiments.results import wilson_interval
from inhand.experiments.skeleton import Experiment, Outcome, RunContext, check_seed
from inhand.runtime.plant_host import Transport

from .config import FingertipSensor, PalmMount, ReorientExperimentConfig
from .options import (
    add_fingertip_sensor,
    add_modes,
    add_palm,
    add_speed,
    add_transport,
    fingertip_sensor,
    modes,
    palm,
    speed,
    transport,
)
from .run import TrialOutcome, run_trial

__all__ = [
    "ReorientSuiteExperiment",
    "SuiteConfig",
    "mode_counts",
    "suite_jobs",
    "suite_trials",
    "trial_row",
]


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
        transport: where each trial's plant runs (:attr:`ReorientExperimentConfig.transport`).
        parallel: how many trials run at once, and where (a pool here, or Ray); the rows do
            not depend on it.
        palm: the hand's mount for every trial (:attr:`ReorientExperimentConfig.palm`).
        speed_deg_s: the commanded rotation speed of every trial, deg/s; None: the
            controller's default (5 deg/s).
    """

    trials: int = 30
    angle_deg: float = 20.0
    seed: int = 0
    modes: tuple[FeedbackMode, ...] = (FeedbackMode.TOUCH, FeedbackMode.NONE)
    fingertip_sensor: FingertipSensor = "force"
    transport: Transport = "local"
    parallel: ParallelConfig = field(default_factory=ParallelConfig)
    palm: PalmMount = "up"
    speed_deg_s: float | None = None

    def __post_init__(self) -> None:
        if not 1 <= self.trials <= 1000:
            raise ConfigError(f"trials must be between 1 and 1000, got {self.trials}")
        check_seed(self.seed)
        # validates the angle, the sensor, the transport, the palm and the speed
        trial = ReorientExperimentConfig(
            angle_deg=self.angle_deg,
            fingertip_sensor=self.fingertip_sensor,
            transport=self.transport,
            palm=self.palm,
        )
        if self.speed_deg_s is not None:
            trial.with_speed(self.speed_deg_s)


def suite_trials(config: SuiteConfig) -> list[ReorientExperimentConfig]:
    """Per-trial configs: a random object and a random unit axis each, shared by both modes."""
    rng = np.random.default_rng(config.seed)
    out = []
    for i in range(config.trials):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        trial = ReorientExperimentConfig(
            axis_W=(float(axis[0]), float(axis[1]), float(axis[2])),
            angle_deg=config.angle_deg,
            object_name="random",
            seed=config.seed * 1000 + i,
            fingertip_sensor=config.fingertip_sensor,
            transport=config.transport,
            palm=config.palm,
        )
        speed = config.speed_deg_s
        out.append(trial if speed is None else trial.with_speed(speed))
    return out


def suite_jobs(config: SuiteConfig) -> list[tuple[int, ReorientExperimentConfig]]:
    """(trial index, config) of every run: each trial once per feedback mode, in row order."""
    return [
        (i, trial.with_feedback(mode))
        for i, trial in enumerate(suite_trials(config))
        for mode in config.modes
    ]


def trial_row(job: tuple[int, ReorientExperimentConfig]) -> dict[str, Any]:
    """One run's row: a function of its config alone (its seed), so any process gives it."""
    i, cfg = job
    return _row(i, cfg, run_trial(cfg))


def _row(i: int, cfg: ReorientExperimentConfig, outcome: TrialOutcome) -> dict[str, Any]:
    m = outcome.result.metrics
    return {
        "trial": i,
        "feedback": cfg.feedback.value,
        "seed": cfg.seed,
        "object": outcome.result.object.get("shape", ""),
        "axis": ",".join(f"{v:.3f}" for v in cfg.axis_W),
        "status": outcome.result.status,
        "failure_reason": outcome.result.failure_reason,
        "success": bool(m.get("success", False)),
        "achieved_angle_deg": m.get("achieved_angle_deg", float("nan")),
        "off_axis_deg": m.get("off_axis_deg", float("nan")),
        "estimated_angle_deg": m.get("estimated_angle_deg", float("nan")),
        "odometry_angle_deg": m.get("odometry_angle_deg", float("nan")),
        "surface_normal_angle_deg": m.get("surface_normal_angle_deg", float("nan")),
        "estimate_flagged": bool(m.get("estimate_flagged", False)),
        "dropped": m.get("dropped"),  # None: never grasped
        "broken": m.get("broken"),
        "force_rms_error_n": m.get("force_rms_error_n", float("nan")),
        "controller_status": m.get("controller_status", ""),
        "grasp_settled": m.get("grasp_settled"),  # False: let go at the limit
    }


def mode_counts(rows: list[dict[str, Any]], angle_deg: float) -> dict[str, Any]:
    """Success count, rate, Wilson 95 % interval and failure counts of one mode's rows."""
    k = sum(r["success"] for r in rows)
    lo, hi = wilson_interval(k, len(rows))
    fractions = [r["achieved_angle_deg"] / angle_deg for r in rows]
    return {
        "trials": len(rows),
        "successes": k,
        "success_rate": k / len(rows) if rows else 0.0,
        "wilson95_low": lo,
        "wilson95_high": hi,
        "dropped": sum(r["dropped"] is True for r in rows),
        "not_grasped": sum(r["dropped"] is None for r in rows),
        "released_unsettled": sum(r["grasp_settled"] is False for r in rows),
        "median_achieved_fraction": float(np.nanmedian(fractions)) if rows else float("nan"),
        **_estimate_counts(rows),
    }


ESTIMATE_OFF_DEG = 5.0
"""An estimate this far from truth at the end of a trial is wrong (issue 12), deg."""


ALARM_STATUSES = frozenset({"slipping", "lost_contact", "reach_limit"})
"""Controller statuses that end a rotation saying something went wrong (not ``done``, which
claims the goal, nor ``ok``, a rotation still running when the trial's time ran out)."""


def _estimate_counts(rows: list[dict[str, Any]]) -> dict[str, int]:
    """How often the estimate ended more than ``ESTIMATE_OFF_DEG`` from truth, how many of
    those the controller flagged, how many it said were wrong (flagged, or ended with an alarm
    status: :data:`ALARM_STATUSES`), and how many successes it flagged."""
    off = [
        abs(r["estimated_angle_deg"] - r["achieved_angle_deg"]) > ESTIMATE_OFF_DEG for r in rows
    ]  # NaN (never rotated) compares False
    flagged = [bool(r.get("estimate_flagged", False)) for r in rows]
    said = [
        f or r.get("controller_status") in ALARM_STATUSES
        for f, r in zip(flagged, rows, strict=True)
    ]
    return {
        "estimate_off": sum(off),
        "estimate_off_flagged": sum(o and f for o, f in zip(off, flagged, strict=True)),
        "estimate_off_said": sum(o and s for o, s in zip(off, said, strict=True)),
        "flagged_successes": sum(f and r["success"] for f, r in zip(flagged, rows, strict=True)),
    }


_HEADER = [
    "feedback",
    "successes",
    "rate",
    "wilson 95 %",
    "not grasped",
    "let go unsettled",
    "dropped",
    "median achieved/cmd",
    "estimate off > 5 deg (flagged, said)",
    "successes flagged",
]


def _table_row(mode: str, c: dict[str, Any]) -> list[object]:
    return [
        mode,
        f"{c['successes']}/{c['trials']}",
        c["success_rate"],
        f"[{c['wilson95_low']:.2f}, {c['wilson95_high']:.2f}]",
        c["not_grasped"],
        c["released_unsettled"],
        c["dropped"],
        c["median_achieved_fraction"],
        f"{c['estimate_off']} ({c['estimate_off_flagged']}, {c['estimate_off_said']})",
        c["flagged_successes"],
    ]


#: The suite's aim (issue 2): at least 80 % successes with touch feedback.
SUITE_AIM_RATE = 0.8


class ReorientSuiteExperiment(Experiment[SuiteConfig]):
    """s1 over N random objects and axes, each in every feedback mode."""

    name = "reorient-suite"
    summary = "s1 over N random objects and axes, both feedback modes, 95 % success CIs"

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument("--trials", type=int, default=30, help="number of random objects / axes")
        p.add_argument("--angle", type=float, default=20.0, help="total rotation per trial, deg")
        add_fingertip_sensor(p)
        add_transport(p)
        add_palm(p)
        add_speed(p)
        add_modes(p)
        add_parallel_arguments(p)

    def config_from_args(self, args: argparse.Namespace) -> SuiteConfig:
        return SuiteConfig(
            trials=args.trials,
            angle_deg=args.angle,
            seed=args.seed,
            modes=modes(args.modes),
            fingertip_sensor=fingertip_sensor(args.fingertip_sensor),
            transport=transport(args.transport),
            parallel=parallel_from_args(args),
            palm=palm(args.palm),
            speed_deg_s=speed(args.speed),
        )

    def default_config(self) -> SuiteConfig:
        return SuiteConfig(parallel=ParallelConfig(workers=default_workers()))

    def fast_config(self) -> SuiteConfig:
        return SuiteConfig(trials=1, angle_deg=2.0, modes=(FeedbackMode.TOUCH,))

    def run(self, config: SuiteConfig, ctx: RunContext) -> Outcome:
        rows: list[dict[str, Any]] = []
        outcome = Outcome(data=rows, artifacts=["trials.csv", "trials.json"])
        ctx.keep(outcome)
        jobs = suite_jobs(config)
        update = ctx.progress(len(jobs), "trial")
        t0 = time.perf_counter()

        def keep(_: int, row: dict[str, Any]) -> None:  # rows arrive in order
            rows.append(row)
            _write_csv(ctx.out_dir / "trials.csv", rows)  # nothing lost if a later trial dies
            outcome.metrics = self._metrics(config, rows, time.perf_counter() - t0)

        map_trials(trial_row, jobs, config.parallel, on_result=keep, on_done=lambda: update(1))
        metrics = self._metrics(config, rows, time.perf_counter() - t0)
        outcome.metrics = metrics
        run_info = {k: metrics[k] for k in ("wall_time_s", "workers", "backend")}
        doc = {"metrics": run_info, "trials": rows}
        (ctx.out_dir / "trials.json").write_text(json.dumps(doc, indent=1, default=str) + "\n")
        table = [_table_row(m.value, metrics[m.value]) for m in config.modes]
        outcome.tables.append(("", _HEADER, table))
        return outcome

    @staticmethod
    def _metrics(config: SuiteConfig, rows: list[dict[str, Any]], wall_s: float) -> dict[str, Any]:
        """Per-mode counts, and how long the trials took on how many workers."""
        return {
            **ReorientSuiteExperiment._counts(config, rows),
            "wall_time_s": wall_s,
            "workers": config.parallel.workers,
            "backend": config.parallel.backend,
        }

    @staticmethod
    def _counts(config: SuiteConfig, rows: list[dict[str, Any]]) -> dict[str, Any]:
        return {
            mode.value: mode_counts(
                [r for r in rows if r["feedback"] == mode.value], config.angle_deg
            )
            for mode in config.modes
        }

    def criteria(self, config: SuiteConfig, outcome: Outcome) -> list[Criterion]:
        touch = outcome.metrics.get(FeedbackMode.TOUCH.value)
        if touch is None:
            return []
        return [
            at_least(
                "touch_success_rate",
                touch["success_rate"],
                SUITE_AIM_RATE,
                "issue 2's aim for touch feedback",
            )
        ]

    def headline(self, config: SuiteConfig) -> str:
        speed = "" if config.speed_deg_s is None else f", {config.speed_deg_s:g} deg/s"
        palm = "" if config.palm == "up" else f", palm {config.palm}"
        return (
            f"reorient-suite: {config.trials} random objects and axes, "
            f"{config.angle_deg:g} deg{speed}{palm}, seed {config.seed}"
        )


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
