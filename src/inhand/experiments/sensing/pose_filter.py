"""``pose-filter``: s2 Table I in simulation: static fiducial pose spread, raw vs filtered.

A rendered camera (:mod:`.pose_scene`) looks at a tagged box at rest; a sliding-window filter of
``window`` samples (s2: 10) smooths its poses. The fast noisy-pose sensor is fitted to the
camera's errors and run over as many samples. Axes are those of the camera's optical frame C
(x right, y down, z along the view); roll / pitch / yaw are rotations about C's x / y / z.
s2 does not say which frame its Table I uses, so the per-axis comparison is indicative.

Criterion: on every axis the filtered std is at least 2x below the raw std (s2 Sec. II: the
10-sample filter "reduces variance by a factor of four to five", i.e. the std by 2 or more).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from inhand.experiments.criteria import Criterion, at_least
from inhand.experiments.registry import register
from inhand.experiments.skeleton import Experiment, Outcome, RunContext
from inhand.sensors.fiducial_camera import (
    FiducialCameraSensor,
    NoisyPoseSensor,
    PoseNoiseProfile,
    fit_noise_profile,
    pose_error_C,
)
from inhand.sensors.readings import PoseMeasurement

from .pose_config import (
    AXES,
    BOX_HALF_M,
    BOX_MASS_KG,
    PAPER_FILTERED_STD,
    PAPER_RAW_STD,
    PoseFilterConfig,
)
from .pose_metrics import METRIC_MEANINGS, filtered_errors, spread_metrics
from .pose_scene import build_model, camera_config, collect, fast_pose_config, make_plant

__all__ = [
    "AXES",
    "REDUCTION_BAR",
    "PoseFilterConfig",
    "PoseFilterExperiment",
    "PoseFilterRecord",
    "measure",
    "pose_metrics",
]

REDUCTION_BAR = 2.0
"""Raw std / filtered std every axis must reach (s2 Sec. II: variance cut 4-5x)."""


@dataclass
class PoseFilterRecord:
    """What a run measured (errors are (n, 6): m, m, m, rad, rad, rad in the camera frame C).

    Attributes:
        camera_readings: every delivered camera sample (valid or a missed detection).
        t_raw: times of the valid camera samples, s.
        raw_errors: their pose errors against the truth at the instant each was taken.
        t_filtered: times of the filtered poses (once the window is full), s.
        filtered_errors: the filtered poses' errors.
        profile: the noise profile fitted to the camera for the fast sensor.
        fast_errors: the fast sensor's errors over as many samples (valid ones).
        X_CT_true: the true tag pose in C at the last camera sample (4 x 4).
        last_frame: the last rendered image (None if none).
        last_detection: the detector's result on it (None: no tag found).
        K: the camera's intrinsic matrix, px.
        failure: why the run could not measure a spread ("" when it could).
    """

    camera_readings: list[PoseMeasurement]
    t_raw: np.ndarray
    raw_errors: np.ndarray
    t_filtered: np.ndarray
    filtered_errors: np.ndarray
    profile: PoseNoiseProfile
    fast_errors: np.ndarray
    X_CT_true: np.ndarray
    last_frame: Any
    last_detection: Any
    K: np.ndarray
    failure: str = ""


def _camera_pass(
    config: PoseFilterConfig, model: Any, rng: np.random.Generator, on_sample: Callable[[], None]
) -> dict[str, Any]:
    camera = FiducialCameraSensor(camera_config(config), model)
    try:
        readings, truths = collect(make_plant(model, camera, rng), "camera", config, on_sample)
        return {
            "readings": readings,
            "valid": [(r, X) for r, X in zip(readings, truths, strict=True) if r.valid],
            "X_last": truths[-1],
            "frame": camera.last_frame,
            "detection": camera.last_detection,
            "K": camera.camera.K,
        }
    finally:
        camera.close()


def measure(
    config: PoseFilterConfig, on_sample: Callable[[], None] | None = None
) -> PoseFilterRecord:
    """Collect frames with the rendered camera, filter, fit and run the fast sensor."""
    tick = on_sample or (lambda: None)
    cam_rng, fast_rng = np.random.default_rng(config.seed).spawn(2)
    model = build_model(config)
    cam = _camera_pass(config, model, cam_rng, tick)
    readings, valid = cam["readings"], cam["valid"]
    raw = np.array([pose_error_C(r, X) for r, X in valid]).reshape(-1, 6)
    t_f, filt = filtered_errors([r for r, _ in valid], [X for _, X in valid], config.window)
    failure = ""
    if len(valid) < config.window + 2:
        failure = f"only {len(valid)} of {len(readings)} frames detected the tag"
        profile = PoseNoiseProfile()
    else:
        missed = [r for r in readings if not r.valid]
        profile = fit_noise_profile([r for r, _ in valid] + missed, X_CT_true=cam["X_last"])
    # The fast sensor over the same number of frames, from its own plant.
    fast = NoisyPoseSensor(fast_pose_config(config, profile), model)
    f_read, f_truth = collect(make_plant(model, fast, fast_rng), "fast_pose", config, tick)
    fast_err = np.array(
        [pose_error_C(r, X) for r, X in zip(f_read, f_truth, strict=True) if r.valid]
    ).reshape(-1, 6)
    return PoseFilterRecord(
        camera_readings=readings,
        t_raw=np.array([r.t for r, _ in valid]),
        raw_errors=raw,
        t_filtered=t_f,
        filtered_errors=filt,
        profile=profile,
        fast_errors=fast_err,
        X_CT_true=cam["X_last"],
        last_frame=cam["frame"],
        last_detection=cam["detection"],
        K=cam["K"],
        failure=failure,
    )


def pose_metrics(config: PoseFilterConfig, rec: PoseFilterRecord) -> dict[str, Any]:
    """Detection counts, and (when the tag was seen often enough) the spreads and reductions."""
    n_frames, n_valid = len(rec.camera_readings), len(rec.raw_errors)
    metrics: dict[str, Any] = {"frames": n_frames, "detected": n_valid}
    metrics["detection_rate"] = n_valid / max(1, n_frames)
    if not rec.failure:
        metrics |= spread_metrics(
            rec.raw_errors, rec.filtered_errors, rec.fast_errors, rec.profile, config.window
        )
    return metrics


def _table_axis(key: str) -> tuple[str, float]:
    """An axis key of the metrics (``x_cm``, ``roll_deg``) as the table shows it: its label in
    mm or deg, like the plot, and the factor from the metric's unit."""
    name, unit = key.rsplit("_", 1)
    return (f"{name} [mm]", 10.0) if unit == "cm" else (f"{name} [{unit}]", 1.0)


def _axis_table(m: dict[str, Any]) -> tuple[str, Sequence[str], Sequence[Sequence[Any]]]:
    """The per-axis spread as a table, positions in mm and angles in deg (``pose_series.png``'s
    units; results.json keeps s2 Table I's cm in its keys)."""
    header = ["axis", "raw std", "filtered std", "reduction", "paper raw", "paper filt"]
    header += ["raw mean err", "fast std"]
    rows = []
    for k in AXES:
        label, f = _table_axis(k)
        figures = (m["raw_std"][k] * f, m["filtered_std"][k] * f, m["reduction"][k])
        paper = (PAPER_RAW_STD[k] * f, PAPER_FILTERED_STD[k] * f)
        rest = (m["raw_mean_error"][k] * f, m["fast_sensor_std"].get(k, math.nan) * f)
        rows.append(
            [label, f"{figures[0]:.3g}", f"{figures[1]:.3g}", f"{figures[2]:.2f}"]
            + [f"{v:.3g}" for v in (*paper, *rest)]
        )
    return "per-axis spread (mm, deg)", header, rows


def plot_record(config: PoseFilterConfig, rec: PoseFilterRecord, out_dir: Path) -> list[str]:
    """The last frame with the detection drawn over it, and the raw / filtered error series."""
    from inhand.viz.camera import plot_detection_overlay, plot_pose_series

    out: list[str] = []
    det = rec.last_detection
    if rec.last_frame is not None:
        plot_detection_overlay(
            rec.last_frame,
            out_dir / "detection_overlay.png",
            K=rec.K,
            tag_size_m=config.tag_size_m,
            corners_px=None if det is None else det.corners_px,
            X_CT=None if det is None else det.X_CT,
            X_CT_true=rec.X_CT_true,
            title=f"pose-filter: {config.width}x{config.height} camera, tag "
            f"{config.tag_size_m * 1e3:g} mm at {config.distance_m:g} m, seed {config.seed}",
        )
        out.append("detection_overlay.png")
    if len(rec.raw_errors):
        scale = np.array([1e3] * 3 + [math.degrees(1.0)] * 3)
        plot_pose_series(
            rec.t_raw,
            rec.raw_errors * scale,
            rec.t_filtered,
            rec.filtered_errors * scale,
            out_dir / "pose_series.png",
            title=f"pose-filter: static tag {config.tag_size_m * 1e3:g} mm at "
            f"{config.distance_m:g} m, {config.width}x{config.height} camera, seed "
            f"{config.seed}: raw vs {config.window}-sample sliding mean (error vs truth)",
        )
        out.append("pose_series.png")
    return out


def _object(config: PoseFilterConfig, X_CT_true: Any) -> dict[str, Any]:
    return {
        "shape": "box",
        "half_extent_m": BOX_HALF_M,
        "mass_kg": BOX_MASS_KG,
        "tag": {"family": "tag36h11", "id": config.tag_id, "size_m": config.tag_size_m},
        "X_CT_true": X_CT_true,
    }


class PoseFilterExperiment(Experiment[PoseFilterConfig]):
    """s2 Table I: a static tag seen by the rendered camera, raw vs sliding-window filtered."""

    name = "pose-filter"
    summary = "s2 Table I: static AprilTag pose spread from a rendered camera, raw vs filtered"
    metric_descriptions: ClassVar[Mapping[str, str]] = METRIC_MEANINGS

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument("--frames", type=int, default=300, help="camera frames (30 Hz) to collect")
        p.add_argument("--window", type=int, default=10, help="filter window, samples (s2: 10)")

    def config_from_args(self, args: argparse.Namespace) -> PoseFilterConfig:
        return PoseFilterConfig(frames=args.frames, window=args.window, seed=args.seed)

    def default_config(self) -> PoseFilterConfig:
        return PoseFilterConfig()

    def fast_config(self) -> PoseFilterConfig:
        return PoseFilterConfig(frames=30, window=5)

    def run(self, config: PoseFilterConfig, ctx: RunContext) -> Outcome:
        done: dict[str, Any] = {"samples_done": 0, "samples": 2 * config.frames}
        ctx.keep(Outcome(metrics=done))  # partial: how far collection got (camera, then fast)
        update = ctx.progress(2 * config.frames, "frame")

        def on_sample() -> None:
            done["samples_done"] += 1
            update(1)

        rec = measure(config, on_sample)
        metrics = pose_metrics(config, rec)
        tables = [] if rec.failure else [_axis_table(metrics)]
        return Outcome(
            metrics=metrics,
            failure_reason=rec.failure,
            object=_object(config, rec.X_CT_true),
            data=rec,
            tables=tables,
        )

    def criteria(self, config: PoseFilterConfig, outcome: Outcome) -> list[Criterion]:
        reduction = outcome.metrics.get("reduction", {})
        return [
            at_least(
                f"reduction_{k}",
                reduction.get(k),
                REDUCTION_BAR,
                "raw / filtered std; s2 Sec. II: the 10-sample filter cuts variance 4-5x",
            )
            for k in AXES
        ]

    def plots(self, config: PoseFilterConfig, outcome: Outcome, out_dir: Path) -> list[str]:
        if not isinstance(outcome.data, PoseFilterRecord):
            return []
        return plot_record(config, outcome.data, out_dir)

    def headline(self, config: PoseFilterConfig) -> str:
        return (
            f"pose-filter: {config.frames} frames at 30 Hz, window {config.window}, "
            f"seed {config.seed}"
        )


register(PoseFilterExperiment())
