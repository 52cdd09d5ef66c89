"""``haptic-rolling`` and ``haptic-dual`` on the skeleton: options, run, criteria, plots.

- ``haptic-rolling`` (s5 Sec. 2.2, Fig. 2): the object rolled on disc hand 1; its orientation from
  hand 1's wrench alone (Eqs. 4-6). Criterion: orientation RMS <= 0.5 deg.
- ``haptic-dual`` (s5 Sec. 4-5, Fig. 7): per hand Algorithm 1 from t0, fused by Eq. 14, started
  from a motion-capture pose. Criteria (issue 4): fused position RMS <= 1 mm, orientation RMS
  <= 0.5 deg, and the tracking part's NEES inside its 95 % interval for >= 90 % of the samples
  (see :func:`~.scoring.trial_criteria` and docs/haptic.md for why the tracking part).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar

from inhand.errors import ConfigError
from inhand.experiments.criteria import Criterion
from inhand.experiments.registry import register
from inhand.experiments.skeleton import Experiment, Outcome, RunContext

from .config import (
    FAST_MOTION,
    NOISE_MODES,
    DisturbanceConfig,
    EstimatorConfig,
    HapticConfig,
    Mode,
    MotionConfig,
    SensorsConfig,
)
from .metrics import DUAL_MEANINGS, ROLLING_MEANINGS
from .outputs import write_outputs
from .run import HapticOutcome, run_trial
from .scoring import trial_criteria
from .world import HAND_KEYS

__all__ = ["HapticDualExperiment", "HapticRollingExperiment", "metric_tables"]

Table = tuple[str, Sequence[str], Sequence[Sequence[Any]]]


def metric_tables(
    metrics: Mapping[str, object], meanings: Mapping[str, str] | None = None
) -> list[Table]:
    """The nested metrics as printed tables: one column per estimate (hands, fused), then the
    other groups (start measurement, object motion) as ``group.name`` rows; each with a meaning
    column where ``meanings`` describes any of its rows (by name, ``group.name`` for the
    others)."""
    meanings = meanings or {}
    keys = [k for k in (*HAND_KEYS, "fused") if isinstance(metrics.get(k), Mapping)]
    tables: list[Table] = []
    if keys:
        groups = [m for k in keys if isinstance(m := metrics[k], Mapping)]
        names = list(dict.fromkeys(n for g in groups for n in g))
        rows = [[n, *(g.get(n, "") for g in groups)] for n in names]
        tables.append(_described("estimates against Truth", ["metric", *keys], rows, meanings))
    other = [
        [f"{k}.{name}", value]
        for k, group in metrics.items()
        if isinstance(group, Mapping) and k not in keys
        for name, value in group.items()
    ]
    if other:
        tables.append(_described("", ["metric", "value"], other, meanings))
    return tables


def _described(
    title: str, header: list[str], rows: list[list[Any]], meanings: Mapping[str, str]
) -> Table:
    """The table with a meaning column when ``meanings`` describes any of its rows."""
    if not any(str(r[0]) in meanings for r in rows):
        return title, header, rows
    return title, [*header, "meaning"], [[*r, meanings.get(str(r[0]), "")] for r in rows]


def trial_outcome(trial: HapticOutcome, meanings: Mapping[str, str] | None = None) -> Outcome:
    """A haptic trial as the skeleton's outcome (the trial itself in ``data``); ``meanings``
    describe the nested tables' rows."""
    return Outcome(
        metrics=trial.metrics,
        failure_reason=trial.failure_reason,
        object=trial.object,
        data=trial,
        tables=metric_tables(trial.metrics, meanings),
    )


class _HapticExperiment(Experiment[HapticConfig]):
    """One haptic trial of ``mode`` (the two experiments differ in their script only)."""

    mode: ClassVar[Mode]

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument(
            "--noise",
            default="paper",
            help="wrench noise: paper (Eq. A7 on arm 1, A8 on arm 2; default), paper-hand1, "
            "paper-hand2 (that sensor on both arms), x10 (paper with 10x the std)",
        )
        p.add_argument(
            "--slip-at",
            type=float,
            default=None,
            metavar="S",
            help="inject a slip (a tangential shove on the object) at S seconds",
        )
        p.add_argument(
            "--shove",
            type=float,
            default=None,
            metavar="N",
            help="the --slip-at shove's force along the object's sides, N, for "
            f"{DisturbanceConfig().shove_duration_s * 1e3:g} ms (default "
            f"{DisturbanceConfig().shove_n:g}; 12 throws the object out of the hands: the run "
            "ends, failed, saying when)",
        )
        p.add_argument("--squeeze", type=float, default=3.0, help="squeeze force per hand, N")
        p.add_argument(
            "--fusion",
            choices=["separate", "joint"],
            default="separate",
            help="separate: position and orientation fused apart, as s5 (default); joint: the "
            "whole 3x3 pose covariance (beyond the paper)",
        )

    def config_from_args(self, args: argparse.Namespace) -> HapticConfig:
        if args.noise not in NOISE_MODES:
            raise ConfigError(
                f"--noise {args.noise!r} unknown; use one of {', '.join(NOISE_MODES)}"
            )
        if not (math.isfinite(args.squeeze) and 0.5 <= args.squeeze <= 20):
            raise ConfigError(f"--squeeze {args.squeeze} N not allowed; use 0.5 to 20 N")
        shove_n = DisturbanceConfig().shove_n if args.shove is None else args.shove
        if not (math.isfinite(shove_n) and shove_n >= 0):
            raise ConfigError(f"--shove {shove_n:g} N not allowed; it must be finite and >= 0 N")
        if args.shove is not None and args.slip_at is None:
            raise ConfigError(f"--shove {shove_n:g} needs --slip-at S: the time of the shove, s")
        return HapticConfig(
            mode=self.mode,
            seed=args.seed,
            motion=MotionConfig(squeeze_n=args.squeeze),
            sensors=SensorsConfig(noise=args.noise),
            estimator=EstimatorConfig(joint_fusion=args.fusion == "joint"),
            disturbance=DisturbanceConfig(slip_at_s=args.slip_at, shove_n=shove_n),
        )

    def default_config(self) -> HapticConfig:
        return HapticConfig(mode=self.mode)

    def fast_config(self) -> HapticConfig:
        return HapticConfig(mode=self.mode, motion=FAST_MOTION)

    def run(self, config: HapticConfig, ctx: RunContext) -> Outcome:
        update = ctx.progress(round(config.duration_s, 2), "sim s")
        trial = run_trial(config, progress=update)
        outcome = trial_outcome(trial, self.metric_descriptions)
        if trial.error is not None:  # the skeleton writes what the trial had, then reports
            ctx.keep(outcome)
            raise trial.error
        return outcome

    def criteria(self, config: HapticConfig, outcome: Outcome) -> list[Criterion]:
        return trial_criteria(config, outcome.metrics)

    def plots(self, config: HapticConfig, outcome: Outcome, out_dir: Path) -> list[str]:
        if not isinstance(outcome.data, HapticOutcome):
            return []
        return write_outputs(outcome.data, out_dir)

    def headline(self, config: HapticConfig) -> str:
        fusion = ", joint fusion" if config.estimator.joint_fusion else ""
        d = config.disturbance
        shove = "no shove" if d.slip_at_s is None else f"{d.shove_n:g} N shove at {d.slip_at_s:g} s"
        noise = config.sensors.noise
        return f"{config.experiment}: noise {noise}{fusion}, {shove}, seed {config.seed}"


class HapticRollingExperiment(_HapticExperiment):
    """s5 Sec. 2.2: the object rolled on disc hand 1, its orientation from the wrist wrench."""

    name = "haptic-rolling"
    summary = "s5 Sec. 2.2: object rolled on a disc hand; orientation from the wrist wrench"
    metric_descriptions: ClassVar[Mapping[str, str]] = ROLLING_MEANINGS
    mode = "rolling"


class HapticDualExperiment(_HapticExperiment):
    """s5 Sec. 5: dual-arm rolling, per-hand Algorithm 1 and Gaussian fusion against Truth."""

    name = "haptic-dual"
    summary = "s5 Sec. 5: dual-arm rolling; per-hand Algorithm 1 + Gaussian fusion vs truth"
    metric_descriptions: ClassVar[Mapping[str, str]] = DUAL_MEANINGS
    mode = "dual"


register(HapticRollingExperiment())
register(HapticDualExperiment())
