"""``rigidity-yarn``, ``rigidity-cup`` and ``rigidity-egg`` on the skeleton (paper s3 Sec. III.B).

Each runs the method and then the paper's baseline (a fixed squeeze, no force planning) on the
same object and seed, and reports both: ``results.json`` ``metrics`` holds the method's figures
and ``metrics.baseline`` the baseline's. Criteria (issue 10): the object is neither crushed nor
dropped; the egg's RMS tracking error <= 0.3 mm and max <= 1 mm; the cup's peak contact force
below the baseline's; the yarn square's TRD <= 2 %.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any, ClassVar, Literal

from inhand.control.rigid_tips import RigidTipPathConfig
from inhand.experiments.criteria import Criterion, at_most, is_true
from inhand.experiments.registry import register
from inhand.experiments.skeleton import Experiment, Outcome, RunContext
from inhand.experiments.values import save_rows
from inhand.spatial.polyline import path_length_m
from inhand.viz.rigidity import plot_rigidity

from .config import PALMS, RigidityRunConfig
from .metrics import METRIC_MEANINGS, trial_metrics
from .run import Mode, Trial, path_for, run_trial

__all__ = ["RigidityExperiment"]

_EGG_RMS_MM, _EGG_MAX_MM, _TRD_PCT = 0.3, 1.0, 2.0
Task = Literal["yarn", "cup", "egg"]


class RigidityExperiment(Experiment[RigidityRunConfig]):
    """One of s3's three experiments (``task``), with its baseline."""

    metric_descriptions: ClassVar[Mapping[str, str]] = METRIC_MEANINGS

    task: ClassVar[Task] = "egg"

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument("--palm", choices=PALMS, default="up", help="hand orientation (default up)")
        p.add_argument(
            "--k",
            dest="k_mode",
            choices=("identified", "paper"),
            default="identified",
            help="k from the press test (default) or the paper's for the object",
        )
        p.add_argument(
            "--speed",
            type=float,
            default=4.0,
            metavar="MM_S",
            help="the path reference's speed, mm/s (default 4)",
        )
        p.add_argument("--no-baseline", action="store_true", help="skip the baseline run")
        if self.task == "cup":
            p.add_argument(
                "--fill",
                choices=("empty", "water"),
                default="empty",
                help="the cup empty (8 g) or with water (58 g), s3 Fig. 5 (default empty)",
            )
            p.add_argument(
                "--waypoints",
                type=int,
                choices=(2, 3),
                default=None,
                help="default 2 for the empty cup, 3 with water (s3 Fig. 5)",
            )
        if self.task == "egg":
            p.add_argument(
                "--letter-height",
                type=float,
                default=10.0,
                metavar="MM",
                help="height of the letters RAL, mm (default 10)",
            )

    def config_from_args(self, args: argparse.Namespace) -> RigidityRunConfig:
        extra: dict[str, Any] = {}
        if self.task == "cup":
            extra["fill"] = args.fill
            extra["waypoints"] = args.waypoints or (2 if args.fill == "empty" else 3)
        if self.task == "egg":
            extra["letter_height_mm"] = args.letter_height
        return RigidityRunConfig(
            task=self.task,
            palm=args.palm,
            seed=args.seed,
            k_mode=args.k_mode,
            speed_mm_s=args.speed,
            baseline=not args.no_baseline,
            **extra,
        )

    def default_config(self) -> RigidityRunConfig:
        return RigidityRunConfig(task=self.task)

    def fast_config(self) -> RigidityRunConfig:
        return RigidityRunConfig(
            task=self.task,
            baseline=False,
            square_mm=4.0,
            cup_step_mm=3.0,
            letter_height_mm=3.0,
            speed_mm_s=8.0,
            tail_s=0.2,
            release_s=0.3,
        )

    def run(self, config: RigidityRunConfig, ctx: RunContext) -> Outcome:
        modes: list[Mode] = ["method", "baseline"] if config.has_baseline else ["method"]
        length_mm = path_length_m(path_for(config)) * 1e3
        yarn = RigidTipPathConfig()  # the yarn's motion: its shape and rest before the path
        before = (
            yarn.shape_s + yarn.hold_s
            if config.task == "yarn"
            else config.grasp_timeout_s + config.release_s
        )
        per_run = before + length_mm / config.speed_mm_s
        progress = ctx.progress(round(per_run * len(modes), 1), "sim s")
        trials: dict[str, Trial] = {}
        for mode in modes:
            trials[mode] = run_trial(config, mode, progress=progress)
            ctx.keep(self._outcome(config, trials))
        return self._outcome(config, trials)

    def _outcome(self, config: RigidityRunConfig, trials: dict[str, Trial]) -> Outcome:
        method = trials["method"]
        metrics = trial_metrics(method)
        if "baseline" in trials:
            metrics["baseline"] = trial_metrics(trials["baseline"])
            metrics["baseline"]["failure"] = trials["baseline"].failure
        return Outcome(
            metrics=metrics,
            failure_reason=method.failure,
            object=config.object().describe(),
            data=trials,
        )

    def criteria(self, config: RigidityRunConfig, outcome: Outcome) -> list[Criterion]:
        m = outcome.metrics
        out = [
            is_true("not crushed", not m["crushed"], "issue 10: never crushed"),
            is_true("not dropped", not m["dropped"], "issue 10: never dropped"),
            is_true("path completed", m["path_completed"], "every waypoint reached"),
        ]
        if self.task == "egg":
            out.append(
                at_most(
                    "rms_tracking_error_mm", m["rms_tracking_error_mm"], _EGG_RMS_MM, "issue 10"
                )
            )
            out.append(
                at_most(
                    "max_tracking_error_mm", m["max_tracking_error_mm"], _EGG_MAX_MM, "issue 10"
                )
            )
        if self.task == "yarn":
            out.append(at_most("trd_max_pct", m["trd_max_pct"], _TRD_PCT, "issue 10"))
        if self.task == "cup" and "baseline" in m:
            out.append(
                at_most(
                    "peak_force_n (method, at most the baseline's)",
                    m["peak_force_n"],
                    m["baseline"]["peak_force_n"],
                    "issue 10",
                )
            )
        return out

    def plots(self, config: RigidityRunConfig, outcome: Outcome, out_dir: Path) -> list[str]:
        trials = outcome.data
        if not isinstance(trials, dict) or "method" not in trials or not len(trials["method"].rows):
            return []
        files = save_rows(trials["method"].rows, out_dir)
        what = "free space" if self.task == "yarn" else config.object_name
        title = f"{self.name}: {what}, palm {config.palm}, seed {config.seed}"
        yarn = {"tracked": "fingertips' centroid (in the square's plane)", "source": "encoders"}
        plot_rigidity(
            trials["method"],
            trials.get("baseline"),
            out_dir / "rigidity.png",
            title=title,
            **(yarn if self.task == "yarn" else {}),
        )
        return [*files, "rigidity.png"]

    def headline(self, config: RigidityRunConfig) -> str:
        what = (
            f"{config.fill} cup, {config.waypoints} waypoints"
            if self.task == "cup"
            else config.object_name
        )
        return f"{self.name}: {what}, palm {config.palm}, k {config.k_mode}, seed {config.seed}"


class RigidityYarn(RigidityExperiment):
    """s3 Fig. 4: the fingertips, tied by a yarn that carries no load, along a square."""

    task = "yarn"
    name = "rigidity-yarn"
    summary = "s3 Fig. 4: a square of the fingertips in free space (a yarn), TRD over time"
    metric_descriptions: ClassVar[Mapping[str, str]] = MappingProxyType(
        {
            **METRIC_MEANINGS,
            "peak_force_n": "largest one-contact force on the scene's marker (0: untouched)",
            "max_tracking_error_mm": "fingertips' centroid (encoders) from its square, largest",
            "rms_tracking_error_mm": "the same, RMS over the square",
            "waypoint_times_s": "when the centroid passed each corner, from the square's start",
        }
    )

    def headline(self, config: RigidityRunConfig) -> str:
        return (
            f"{self.name}: a {config.square_mm:g} mm square in free space, palm {config.palm}, "
            f"seed {config.seed}"
        )


class RigidityCup(RigidityExperiment):
    """s3 Fig. 5."""

    task = "cup"
    name = "rigidity-cup"
    summary = "s3 Fig. 5: a plastic cup through 2-3 waypoints, forces against its crush force"


class RigidityEgg(RigidityExperiment):
    """s3 Fig. 6."""

    task = "egg"
    name = "rigidity-egg"
    summary = "s3 Fig. 6: a raw egg's tag writes RAL, tracking error, LEAP-like hand"


for _experiment in (RigidityYarn(), RigidityCup(), RigidityEgg()):
    register(_experiment)
