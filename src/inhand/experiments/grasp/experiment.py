"""``grasp``: one grasp trial on the skeleton (options, run, criteria, plots), any hand."""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import ClassVar

from inhand.errors import ConfigError
from inhand.experiments.criteria import Criterion
from inhand.experiments.hand_world import HandWorldConfig, check_opening
from inhand.experiments.skeleton import Experiment, Outcome, RunContext
from inhand.experiments.values import parse_triple
from inhand.models.objects import CATALOG
from inhand.models.registry import get_hand

from .config import GraspExperimentConfig
from .metrics import METRIC_MEANINGS, grasp_criteria
from .run import GraspTrial, run_grasp_trial, write_outputs

__all__ = ["GraspExperiment", "parse_center"]


def parse_center(text: str | None) -> tuple[float, float, float] | None:
    """``X,Y,Z`` (m, the hand's base frame) as three finite floats; None stays None."""
    return parse_triple(text, "centre (m, base frame)")


def _outcome(trial: GraspTrial) -> Outcome:
    return Outcome(
        metrics=dataclasses.asdict(trial.metrics) if trial.metrics else {},
        failure_reason=trial.failure,
        object=trial.world.obj.describe(),
        data=trial,
    )


class GraspExperiment(Experiment[GraspExperimentConfig]):
    """Grasp acquisition on any registered hand: close until touch, release, hold."""

    name = "grasp"
    summary = "any registered hand closes on a held-out object and holds it after the hand-over"
    metric_descriptions: ClassVar[Mapping[str, str]] = METRIC_MEANINGS

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument("--robot", default="allegro", help="a registered hand (inhand list)")
        p.add_argument("--object", default="cube_50", help="catalog object name or 'random'")
        p.add_argument(
            "--center", default=None, help="grasp centre X,Y,Z, m, base frame (default: layout's)"
        )
        p.add_argument(
            "--opening", type=float, default=None, help="fingertips' wait from the centre, m"
        )
        p.add_argument("--hold", type=float, default=2.0, help="hold after the release, s")
        p.add_argument("--grasp-time", type=float, default=4.0, help="time to settle, s")

    def config_from_args(self, args: argparse.Namespace) -> GraspExperimentConfig:
        robot = get_hand(args.robot)  # names the registered hands when unknown
        if args.object != "random" and args.object not in CATALOG:
            raise ConfigError(
                f"unknown object {args.object!r}; use 'random' or one of "
                f"{', '.join(sorted(CATALOG))}"
            )
        config = GraspExperimentConfig(
            robot=args.robot,
            object_name=args.object,
            seed=args.seed,
            world=HandWorldConfig(center_B=parse_center(args.center), opening_m=args.opening),
            hold_s=args.hold,
            grasp_time_limit_s=args.grasp_time,
        )
        check_opening(robot, config.world)  # an unreachable centre is bad input
        return config

    def default_config(self) -> GraspExperimentConfig:
        return GraspExperimentConfig()

    def fast_config(self) -> GraspExperimentConfig:
        return GraspExperimentConfig(hold_s=0.5)

    def run(self, config: GraspExperimentConfig, ctx: RunContext) -> Outcome:
        update = ctx.progress(round(config.grasp_time_limit_s + config.hold_s, 2), "sim s")
        trial = run_grasp_trial(config, progress=update, keep=lambda t: ctx.keep(_outcome(t)))
        return _outcome(trial)

    def criteria(self, config: GraspExperimentConfig, outcome: Outcome) -> list[Criterion]:
        return grasp_criteria(outcome.data.metrics, config.grasp.force_tolerance_n)

    def plots(self, config: GraspExperimentConfig, outcome: Outcome, out_dir: Path) -> list[str]:
        name = (outcome.object or {}).get("name", config.object_name)
        title = f"grasp: {config.robot} hand closes on {name}, seed {config.seed}"
        return write_outputs(outcome.data, config.grasp.keeping.f_desired_n, out_dir, title=title)

    def headline(self, config: GraspExperimentConfig) -> str:
        return f"grasp: {config.robot} closes on {config.object_name}, seed {config.seed}"
