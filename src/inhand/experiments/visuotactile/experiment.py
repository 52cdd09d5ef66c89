"""``visuotactile`` on the skeleton (paper s2 Sec. IV): options, run, criteria, plots.

``inhand run visuotactile [--phase grasp|translate|rotate-z|rotate-x|all] [--object NAME|random]
[--push N] [--vision-loss S] [--seed N]``. Criteria (issue 9): every target settles within 5 s,
to <= 2 mm after a translation and <= 1 deg after a rotation; nothing is dropped; with a push,
the grasp recovers (a push beyond the friction capacity ends ``dropped``, not in an exception).
With ``--vision-loss`` the trial is run a second time with the last estimate held during the
loss (instead of moving it with the pads), and both peaks are reported.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import ClassVar

from inhand.errors import ConfigError
from inhand.experiments.criteria import Criterion, at_least, at_most, is_true
from inhand.experiments.registry import register
from inhand.experiments.skeleton import Experiment, Outcome, RunContext
from inhand.experiments.values import save_rows
from inhand.models.arms import kuka_pair as kp
from inhand.viz.visuotactile import plot_trial

from .config import PHASES, S2_OBJECTS, VisuotactileRunConfig, s2_object
from .metrics import METRIC_MEANINGS, trial_metrics
from .run import Trial, kuka_parts, run_trial, targets_for

__all__ = ["VisuotactileExperiment"]

_SETTLE_S, _POSITION_MM, _ROTATION_DEG = 5.0, 2.0, 1.0


def _held_variant(config: VisuotactileRunConfig) -> VisuotactileRunConfig:
    pose = dataclasses.replace(config.controller.pose, on_loss="hold")
    return dataclasses.replace(config, controller=dataclasses.replace(config.controller, pose=pose))


def _run_with_video(
    config: VisuotactileRunConfig, progress: Callable[[float], None], out_dir: Path
) -> tuple[Trial, list[str]]:
    """The trial, with an offscreen MP4 (``visuotactile.mp4``) when ``config.video``."""
    if not config.video:
        return run_trial(config, progress=progress), []
    from inhand.viz.video import VideoWriter

    parts = kuka_parts(config)
    z = kp.OPEN_HEIGHT_M + 0.05
    writer = VideoWriter(parts.plant.model, out_dir / "visuotactile.mp4",
                         lookat=(0.0, 0.0, z), distance=1.4, azimuth=120.0)  # fmt: skip
    data = parts.plant.data
    try:
        trial = run_trial(config, progress=progress, parts=parts,
                          each_tick=lambda: writer.maybe_capture(data))  # fmt: skip
    finally:
        path = writer.close()
    return trial, [path.name] if path is not None else []


class VisuotactileExperiment(Experiment[VisuotactileRunConfig]):
    """s2: composite position/force control of an unknown object between two arms' pads."""

    name = "visuotactile"
    summary = "s2 Sec. IV: two KUKA arms with tactile pads move an unknown object under vision"
    metric_descriptions: ClassVar[Mapping[str, str]] = METRIC_MEANINGS

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument(
            "--phase",
            choices=PHASES,
            default="translate",
            help="what runs after the grasp (default translate: 10 cm z, x, y)",
        )
        p.add_argument(
            "--object",
            default="pad_box_160",
            help=f"random, or a catalog box or cylinder; {', '.join(S2_OBJECTS)} are sized for "
            "the pads (default pad_box_160)",
        )
        p.add_argument(
            "--push",
            type=float,
            default=None,
            metavar="N",
            help="push the object N newtons for 0.1 s mid-way through the first target",
        )
        p.add_argument("--video", action="store_true", help="also write an MP4 rendered offscreen")
        p.add_argument(
            "--vision-loss",
            type=float,
            default=None,
            metavar="S",
            help="blind the camera S seconds during the first rotation",
        )

    def config_from_args(self, args: argparse.Namespace) -> VisuotactileRunConfig:
        s2_object(args.object, args.seed)
        if args.push is not None and not (math.isfinite(args.push) and 0 <= args.push <= 200):
            raise ConfigError(f"--push {args.push} N not allowed; use 0 to 200 N")
        return VisuotactileRunConfig(phase=args.phase, object_name=args.object, seed=args.seed,
                                     push_n=args.push, vision_loss_s=args.vision_loss,
                                     video=args.video)  # fmt: skip

    def default_config(self) -> VisuotactileRunConfig:
        return VisuotactileRunConfig()

    def fast_config(self) -> VisuotactileRunConfig:
        # short targets: too short to settle, long enough that the replay covers the moves
        return VisuotactileRunConfig(phase="rotate-z", hold_s=0.5, target_s=1.5)

    def run(self, config: VisuotactileRunConfig, ctx: RunContext) -> Outcome:
        n = len(targets_for(config))
        total = config.grasp_timeout_s + config.hold_s + n * config.target_s
        progress = ctx.progress(round(total, 1), "sim s")
        trial, videos = _run_with_video(config, progress, ctx.out_dir)
        metrics = trial_metrics(trial)
        if config.vision_loss_s is not None:
            held = trial_metrics(run_trial(_held_variant(config)))
            for key in ("position_error_during_loss_mm", "orientation_error_during_loss_deg"):
                metrics[f"peak_{key}_holding_last_estimate"] = held.get(f"peak_{key}")
        per_target = metrics.pop("per_target")
        rows = [[m["target"], round(m["settling_time_s"], 2), round(m["position_error_mm"], 3),
                 round(m["orientation_error_deg"], 3)] for m in per_target]  # fmt: skip
        return Outcome(
            metrics={**metrics, "targets": per_target},
            failure_reason=trial.failure,
            object=s2_object(config.object_name, config.seed).describe(),
            data=trial,
            tables=[("per target (truth)", ["target", "settle s", "error mm", "error deg"], rows)],
            artifacts=videos,
        )

    def criteria(self, config: VisuotactileRunConfig, outcome: Outcome) -> list[Criterion]:
        m = outcome.metrics
        out = [is_true("not dropped", not m["dropped"], "issue 9: nothing is dropped")]
        if config.push_n is not None:
            out.append(is_true("recovered from the push", m.get("recovered"), "issue 9"))
        if not targets_for(config):
            return [*out, is_true("grasped", m["grasped"], "s2 Sec. IV a")]
        out.append(at_most("max_settling_time_s", m["max_settling_time_s"], _SETTLE_S, "issue 9"))
        done = [t for t in m["targets"] if t["duration_s"] >= config.target_s - 0.05]
        moved = [t for t in done if not t["target"].startswith(("rotate", "hold"))]
        turned = [t for t in done if t["target"].startswith("rotate")]
        if moved:
            worst = max(t["position_error_mm"] for t in moved)
            out.append(
                at_most("translation steady-state error (mm)", worst, _POSITION_MM, "issue 9")
            )
        if turned:
            worst = max(t["orientation_error_deg"] for t in turned)
            out.append(
                at_most("rotation steady-state error (deg)", worst, _ROTATION_DEG, "issue 9")
            )
        out.append(
            at_least("targets completed", m["targets_completed"], m["targets_planned"], "issue 9")
        )
        return out

    def plots(self, config: VisuotactileRunConfig, outcome: Outcome, out_dir: Path) -> list[str]:
        if not isinstance(outcome.data, Trial) or not len(outcome.data.rows):
            return []
        rows = save_rows(outcome.data.rows, out_dir)
        return [*rows, plot_trial(outcome.data, out_dir / "visuotactile.png").name]

    def headline(self, config: VisuotactileRunConfig) -> str:
        extra = f", push {config.push_n} N" if config.push_n is not None else ""
        extra += f", vision lost {config.vision_loss_s} s" if config.vision_loss_s else ""
        return (
            f"visuotactile: {config.phase}, object {config.object_name}, seed {config.seed}{extra}"
        )


register(VisuotactileExperiment())
