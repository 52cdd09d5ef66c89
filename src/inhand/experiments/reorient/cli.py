"""Command-line entries of the reorientation experiments: ``reorient`` and ``reorient-suite``."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

from tqdm import tqdm

from inhand.control.circular_reorientation import FeedbackMode
from inhand.errors import ConfigError
from inhand.experiments.registry import ExperimentEntry, register
from inhand.experiments.results import ExperimentResult
from inhand.experiments.table import format_table
from inhand.models.objects import CATALOG
from inhand.models.scene import OBJECT_BODY

from . import paper, suite
from .config import FINGERTIP_SENSORS, FingertipSensor, ReorientExperimentConfig, parse_axis
from .run import ReorientWorld, run_trial, write_outputs

__all__: list[str] = []


def _parse_point(text: str | None) -> tuple[float, float, float] | None:
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not all(v == v and abs(v) != float("inf") for v in values):
        raise ConfigError(f"point {text!r} is not three finite numbers X,Y,Z (m, palm frame)")
    return (values[0], values[1], values[2])


def _check_object(name: str) -> str:
    if name != "random" and name not in CATALOG:
        raise ConfigError(
            f"unknown object {name!r}; use 'random' or one of {', '.join(sorted(CATALOG))}"
        )
    return name


def _add_fingertip_sensor(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--fingertip-sensor",
        default="force",
        metavar="{" + ",".join(FINGERTIP_SENSORS) + "}",
        help="force: 3-axis force domes (s1, default); tactile: taxel domes read as a contact blob",
    )


def _fingertip_sensor(text: str) -> FingertipSensor:
    if text not in FINGERTIP_SENSORS:
        raise ConfigError(
            f"--fingertip-sensor {text!r} unknown; use one of {', '.join(FINGERTIP_SENSORS)}"
        )
    return "tactile" if text == "tactile" else "force"


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--axis", default="x", help="rotation axis in the palm frame: x, y, z or X,Y,Z")
    p.add_argument(
        "--angle", type=float, default=35.0, help="total rotation gamma, deg (0 < |a| <= 180)"
    )
    p.add_argument(
        "--feedback",
        choices=[m.value for m in FeedbackMode],
        default="touch",
        help="touch: close the loop on touch odometry (default); none: the paper as stated",
    )
    p.add_argument(
        "--point",
        default=None,
        help="a point X,Y,Z (m, palm frame) on the axis; "
        "default: centroid of the estimated contact points",
    )
    p.add_argument("--object", default="cube_50", help="catalog object name or 'random'")
    p.add_argument("--seed", type=int, default=0, help="seed of the object draw and sensor noise")
    p.add_argument("--out", default="out/reorient", help="output folder")
    p.add_argument("--video", action="store_true", help="also write an MP4 rendered offscreen")
    _add_fingertip_sensor(p)


def _from_args(args: argparse.Namespace) -> ReorientExperimentConfig:
    return ReorientExperimentConfig(
        axis_W=parse_axis(args.axis),
        angle_deg=args.angle,
        point_W=_parse_point(args.point),
        object_name=_check_object(args.object),
        seed=args.seed,
        feedback=FeedbackMode(args.feedback),
        video=args.video,
        fingertip_sensor=_fingertip_sensor(args.fingertip_sensor),
    )


def _video_hook(out_dir: Path) -> tuple[Callable[[ReorientWorld], Callable[[], None]], list]:
    from inhand.viz.video import VideoWriter

    writers: list[VideoWriter] = []

    def hook(world: ReorientWorld) -> Callable[[], None]:
        lookat = world.plant.data.xpos[world.model.body(OBJECT_BODY).id].copy()
        writer = VideoWriter(
            world.model, out_dir / "reorient.mp4", lookat=tuple(lookat), distance=0.28
        )
        writers.append(writer)
        return lambda: writer.maybe_capture(world.plant.data)

    return hook, writers


def run_single(
    config: ReorientExperimentConfig, out_dir: Path, show_progress: bool
) -> ExperimentResult:
    """Run one trial into ``out_dir``, print its table, write results and plots."""
    total = (
        config.grasp_time_limit_s
        + config.release_settle_s
        + config.time_limit_s
        + config.final_hold_s
    )
    bar = tqdm(
        total=round(total, 2),
        unit="sim s",
        disable=not show_progress,
        leave=False,
        bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}]",
    )
    hook, writers = _video_hook(out_dir) if config.video else (None, [])
    try:
        outcome = run_trial(config, progress=bar.update, frame_hook=hook)
    finally:
        bar.close()
        videos = [p.name for p in (w.close() for w in writers) if p is not None]
    outcome.result.artifacts.extend(videos)
    artifacts = write_outputs(outcome, out_dir) + videos
    m = outcome.result.metrics
    print(
        f"reorient: {config.object_name} about {config.axis_W} by {config.angle_deg:g} deg, "
        f"feedback {config.feedback.value}, "
        + ("tactile fingertips, " if config.fingertip_sensor == "tactile" else "")
        + f"seed {config.seed}"
    )
    if m:
        rows = [[k, v] for k, v in m.items()]
        print(format_table(["metric", "value"], rows))
    print(
        f"status: {outcome.result.status}"
        + (f" ({outcome.result.failure_reason})" if outcome.result.failure_reason else "")
    )
    print(f"wrote {out_dir / 'results.json'} and {', '.join(artifacts)}")
    if outcome.error is not None:  # written what it had; now report the internal error
        raise outcome.error
    return outcome.result


register(
    ExperimentEntry(
        name="reorient",
        summary="s1: Allegro hand rotates an unknown object about any axis (circular paths)",
        add_arguments=_add_arguments,
        from_args=_from_args,
        run=run_single,
        default_config=ReorientExperimentConfig,
    )
)


def _paper_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--object", default="cube_50", help="catalog object name")
    p.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
    p.add_argument("--out", default="out/reorient-paper", help="output folder")
    _add_fingertip_sensor(p)


def _paper_from_args(args: argparse.Namespace) -> paper.PaperConfig:
    if args.object not in CATALOG:
        raise ConfigError(
            f"unknown object {args.object!r}; use one of {', '.join(sorted(CATALOG))}"
        )
    return paper.PaperConfig(
        object_name=args.object,
        seed=args.seed,
        fingertip_sensor=_fingertip_sensor(args.fingertip_sensor),
    )


register(
    ExperimentEntry(
        name="reorient-paper",
        summary="s1 Sec. III cases (x 35, y 15, z 50 deg) in both feedback modes, side by side",
        add_arguments=_paper_arguments,
        from_args=_paper_from_args,
        run=paper.run_paper_cases,
        default_config=paper.PaperConfig,
    )
)


def _suite_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--trials", type=int, default=30, help="number of random objects / axes")
    p.add_argument("--angle", type=float, default=20.0, help="total rotation per trial, deg")
    p.add_argument("--seed", type=int, default=0, help="seed of the suite's draws")
    p.add_argument("--out", default="out/reorient-suite", help="output folder")
    _add_fingertip_sensor(p)


def _suite_from_args(args: argparse.Namespace) -> suite.SuiteConfig:
    return suite.SuiteConfig(
        trials=args.trials,
        angle_deg=args.angle,
        seed=args.seed,
        fingertip_sensor=_fingertip_sensor(args.fingertip_sensor),
    )


register(
    ExperimentEntry(
        name="reorient-suite",
        summary="s1 over N random objects and axes, both feedback modes, 95 % success CIs",
        add_arguments=_suite_arguments,
        from_args=_suite_from_args,
        run=suite.run_suite,
        default_config=suite.SuiteConfig,
    )
)
