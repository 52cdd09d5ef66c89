"""``reorient``: one s1 trial on the skeleton (options, run, criteria, plots)."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import ClassVar

from inhand.control.circular_reorientation import FeedbackMode
from inhand.experiments.criteria import Criterion
from inhand.experiments.skeleton import Experiment, Outcome, RunContext
from inhand.models.scene import OBJECT_BODY

from .config import ReorientExperimentConfig, axis_label, parse_axis
from .estimate import trial_time_estimate_s
from .metrics import trial_criteria
from .options import (
    add_fingertip_sensor,
    add_palm,
    add_speed,
    add_transport,
    check_object,
    fingertip_sensor,
    palm,
    parse_point,
    speed,
    transport,
)
from .run import ReorientWorld, TrialOutcome, run_trial
from .world import hand_reach_m, trial_object

__all__ = ["ReorientExperiment", "trial_outcome"]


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


def _object_named(config: ReorientExperimentConfig) -> str:
    """The object as the headline names it; a random one with what the seed drew."""
    if config.object_name != "random":
        return config.object_name
    obj = trial_object(config)
    return (
        f"random {obj.shape} (seed {config.seed}: {obj.mass * 1e3:.0f} g, mu {obj.friction:.2f}, "
        f"{2e3 * obj.bounding_radius:.0f} mm across)"
    )


def trial_outcome(outcome: TrialOutcome, artifacts: Sequence[str] = ()) -> Outcome:
    """A reorientation trial as the skeleton's outcome (the trial itself in ``data``)."""
    return Outcome(
        metrics=outcome.result.metrics,
        # a missed goal too, in the words that name the limit broken (the criteria judge alike)
        failure_reason=outcome.result.failure_reason,
        object=outcome.result.object,
        data=outcome,
        artifacts=list(artifacts),
    )


class ReorientExperiment(Experiment[ReorientExperimentConfig]):
    """One s1 trial: grasp, hand-over release, rotation about (u, c), final hold."""

    name = "reorient"
    summary = "s1: Allegro hand rotates an unknown object about any axis (circular paths)"
    metric_descriptions: ClassVar[Mapping[str, str]] = MappingProxyType(
        {
            "achieved_angle_deg": "rotation about u at the end of the rotation (judged)",
            "achieved_angle_after_hold_deg": "the same after the final hold",
            "off_axis_deg": "rotation about other axes at the end of the rotation (judged)",
            "force_rms_error_n": "fingertip force RMS about each finger's own target",
            "force_rms_error_nominal_n": "the same about the nominal 5 N of s1",
            "estimated_angle_deg": "what the controller believed at the end (odometry + cue)",
            "odometry_angle_deg": "what touch odometry alone believed at the end",
            "surface_normal_angle_deg": "the sensed surface normals' turn (taxel domes)",
            "estimate_flagged": "odometry and the normals disagreed by > 5 deg at the end",
            "max_slip_mm": "largest fingertip sliding integrated over the rotation",
            "achieved_fraction": "achieved / commanded (success: 0.8 to 1.2)",
        }
    )

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument("--axis", default="x", help="rotation axis, palm frame: x, y, z or X,Y,Z")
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
            help="a point X,Y,Z (m, palm frame) on the "
            "axis; default: centroid of the estimated contact points",
        )
        p.add_argument("--object", default="cube_50", help="catalog object name or 'random'")
        p.add_argument("--video", action="store_true", help="also write an MP4 rendered offscreen")
        add_fingertip_sensor(p)
        add_transport(p)
        add_palm(p)
        add_speed(p)

    def config_from_args(self, args: argparse.Namespace) -> ReorientExperimentConfig:
        config = ReorientExperimentConfig(
            axis_W=parse_axis(args.axis),
            angle_deg=args.angle,
            point_W=parse_point(args.point, reach_m=hand_reach_m()),
            object_name=check_object(args.object),
            seed=args.seed,
            video=args.video,
            fingertip_sensor=fingertip_sensor(args.fingertip_sensor),
            transport=transport(args.transport),
            palm=palm(args.palm),
        ).with_feedback(FeedbackMode(args.feedback))
        deg_s = speed(args.speed)
        return config if deg_s is None else config.with_speed(deg_s)

    def default_config(self) -> ReorientExperimentConfig:
        return ReorientExperimentConfig()

    def fast_config(self) -> ReorientExperimentConfig:
        return ReorientExperimentConfig(angle_deg=3.0, rotation_time_limit_s=1.0)

    def run(self, config: ReorientExperimentConfig, ctx: RunContext) -> Outcome:
        total = (
            config.handover.grasp_time_limit_s
            + config.handover.release_settle_s
            + config.time_limit_s
            + config.handover.final_hold_s
        )
        update = ctx.progress(round(total, 2), "sim s", estimate=trial_time_estimate_s(config))
        hook, writers = _video_hook(ctx.out_dir) if config.video else (None, [])
        try:
            outcome = run_trial(config, progress=update, frame_hook=hook)
        finally:
            videos = [p.name for p in (w.close() for w in writers) if p is not None]
        result = trial_outcome(outcome, videos)
        if outcome.error is not None:  # the skeleton writes what the trial had, then reports
            ctx.keep(result)
            raise outcome.error
        return result

    def criteria(self, config: ReorientExperimentConfig, outcome: Outcome) -> list[Criterion]:
        return trial_criteria(outcome.data.metrics)

    def plots(self, config: ReorientExperimentConfig, outcome: Outcome, out_dir: Path) -> list[str]:
        from .outputs import write_outputs  # matplotlib only when plotting

        return write_outputs(outcome.data, out_dir)

    def headline(self, config: ReorientExperimentConfig) -> str:
        tactile = "tactile fingertips, " if config.fingertip_sensor == "tactile" else ""
        link = "" if config.transport == "local" else f", plant over {config.transport}"
        point = ""
        if config.point_W is not None:
            point = " through (" + ", ".join(f"{v:g}" for v in config.point_W) + ") m"
        return (
            f"reorient: {_object_named(config)} about axis {axis_label(config.axis_W)}{point} "
            f"by {config.angle_deg:g} deg, "
            f"feedback {config.feedback.value}, {tactile}seed {config.seed}{link}"
        )
