"""``pose-filter``: s2 Table I in simulation: static fiducial pose spread, raw vs filtered.

Scene (our choice; s2 gives no distances): a 10 cm box (0.2 kg) resting on a table with a 6 cm
AprilTag 36h11 on its top face, seen by a VGA camera (640 x 480, 45 deg vertical field of view,
fy = 579 px) 0.8 m away, tilted 30 deg off the face normal (s2: "the camera observes the object
from the top"; its Fig. 1 notes the orientation error grows as the view approaches the marker
normal). The camera samples at 30 Hz with 2 DN of pixel noise (see
:class:`~inhand.sensors.fiducial_camera.FiducialCameraConfig`), and a sliding-window filter of
``window`` samples (s2: 10) smooths it. Axes are those of the camera's optical frame C
(x right, y down, z along the view); roll / pitch / yaw are rotations about C's x / y / z.
s2 does not say which frame its Table I uses, so the per-axis comparison is indicative.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from tqdm import tqdm

from inhand.errors import ConfigError
from inhand.estimation.pose_filter import filtered_pose, initial_pose_filter, update_pose_filter
from inhand.experiments.legacy import ExperimentEntry, register
from inhand.experiments.results import ExperimentResult
from inhand.experiments.table import format_table
from inhand.models.fiducials import PinholeCamera, add_camera, add_tag, camera_quat_looking_at
from inhand.sensors.fiducial_camera import (
    FiducialCameraConfig,
    FiducialCameraSensor,
    NoisyPoseConfig,
    NoisyPoseSensor,
    PoseNoiseProfile,
    fit_noise_profile,
    pose_error_C,
    tag_pose_in_camera,
)
from inhand.sensors.readings import JointState, PoseMeasurement
from inhand.sim.plant import SimPlant, SimPlantConfig, SimSensor
from inhand.sim.timing import bare_step_times_us

__all__ = [
    "AXES",
    "PAPER_FILTERED_STD",
    "PAPER_RAW_STD",
    "PoseFilterConfig",
    "PoseFilterOutcome",
    "bench_fiducial_camera",
    "build_model",
    "run_pose_filter",
    "spread",
]

AXES = ("x_cm", "y_cm", "z_cm", "roll_deg", "pitch_deg", "yaw_deg")
PAPER_RAW_STD = dict(zip(AXES, (0.052, 0.008, 0.052, 0.017, 0.013, 0.004), strict=True))
"""s2 Table I, raw static std (cm, deg)."""
PAPER_FILTERED_STD = dict(zip(AXES, (0.012, 0.002, 0.012, 0.004, 0.003, 0.001), strict=True))
"""s2 Table I, filtered (10 samples) static std (cm, deg)."""

CAMERA = "overhead"
TAG_SITE = "tag"
OBJECT_BODY = "object"
OBJECT_GEOM = "object_box"
_BOX_HALF_M = 0.05


@dataclass(frozen=True, kw_only=True)
class PoseFilterConfig:
    """The pose-filter experiment.

    Attributes:
        frames: camera frames to collect after the settle time.
        window: filter window, samples (s2: 10 in Sec. II, 20 in Sec. IV).
        seed: seed of the pixel noise and the fast sensor's noise.
        distance_m: camera to tag centre, m.
        view_tilt_deg: angle between the viewing direction and the tag normal, deg.
        tag_size_m: black-square edge of the tag, m.
        tag_id: tag36h11 id.
        width: image width, px.
        height: image height, px.
        fovy_deg: vertical field of view, deg.
        pixel_noise_std: pixel noise, 8-bit grey levels.
        settle_s: physics time before frames count, s (the box settles on the table; longer
            than the camera latency, so every counted reading is a delivered sample).
        timestep: physics step, s.
    """

    frames: int = 300
    window: int = 10
    seed: int = 0
    distance_m: float = 0.8
    view_tilt_deg: float = 30.0
    tag_size_m: float = 0.06
    tag_id: int = 3
    width: int = 640
    height: int = 480
    fovy_deg: float = 45.0
    pixel_noise_std: float = 2.0
    settle_s: float = 0.2
    timestep: float = 0.002

    def __post_init__(self) -> None:
        if isinstance(self.window, bool) or not isinstance(self.window, int) or self.window < 1:
            raise ConfigError(f"--window must be an integer >= 1, got {self.window!r}")
        if isinstance(self.frames, bool) or not isinstance(self.frames, int):
            raise ConfigError(f"--frames must be an integer, got {self.frames!r}")
        if self.frames < self.window + 2:
            raise ConfigError(
                f"--frames {self.frames} must be >= window + 2 = {self.window + 2} "
                "(a filtered spread needs several full windows)"
            )
        if self.frames > 100_000:
            raise ConfigError(f"--frames {self.frames} is above the limit of 100000")
        if not (math.isfinite(self.distance_m) and 0.1 <= self.distance_m <= 5.0):
            raise ConfigError(f"distance_m must be in [0.1, 5] m, got {self.distance_m}")
        if not (0.0 <= self.view_tilt_deg <= 70.0):
            raise ConfigError(f"view_tilt_deg must be in [0, 70] deg, got {self.view_tilt_deg}")
        if not (0.005 <= self.tag_size_m <= 0.08):  # printed 1.25x: fits the 10 cm face
            raise ConfigError(f"tag_size_m must be in [0.005, 0.08] m, got {self.tag_size_m}")
        if not (0.0 < self.timestep <= 0.01):
            raise ConfigError(f"timestep must be in (0, 0.01] s, got {self.timestep}")
        if not (math.isfinite(self.settle_s) and 0.1 <= self.settle_s <= 10.0):
            raise ConfigError(
                f"settle_s must be in [0.1, 10] s (> the latency), got {self.settle_s}"
            )
        PinholeCamera(name=CAMERA, fovy_deg=self.fovy_deg, width=self.width, height=self.height)
        FiducialCameraConfig(
            name="camera",
            camera=CAMERA,
            tag_id=self.tag_id,
            tag_size_m=self.tag_size_m,
            pixel_noise_std=self.pixel_noise_std,
        )


def build_model(config: PoseFilterConfig) -> mujoco.MjModel:
    """Table, tagged box resting on it, and the calibrated camera (see the module docstring)."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.timestep = config.timestep
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.noslip_iterations = 5
    wb = spec.worldbody
    wb.add_geom(
        name="table",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[1.0, 1.0, 0.01],
        rgba=[0.35, 0.35, 0.38, 1.0],
    )
    wb.add_light(
        pos=[0.0, 0.0, 2.0],
        dir=[0.0, 0.0, -1.0],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        castshadow=0,
        diffuse=[0.7, 0.7, 0.7],
        ambient=[0.25, 0.25, 0.25],
    )
    z = _BOX_HALF_M
    body = wb.add_body(
        name=OBJECT_BODY, pos=[0.0, 0.0, z], quat=[math.cos(0.2), 0, 0, math.sin(0.2)]
    )
    body.add_freejoint(name="object_free")
    body.add_geom(
        name=OBJECT_GEOM,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[_BOX_HALF_M] * 3,
        mass=0.2,
        rgba=[0.75, 0.6, 0.4, 1.0],
    )
    add_tag(
        spec,
        body,
        name=TAG_SITE,
        tag_id=config.tag_id,
        tag_size_m=config.tag_size_m,
        pos=[0.0, 0.0, _BOX_HALF_M],
    )
    target = np.array([0.0, 0.0, 2 * _BOX_HALF_M])
    tilt = math.radians(config.view_tilt_deg)
    eye = target + config.distance_m * np.array([0.0, -math.sin(tilt), math.cos(tilt)])
    camera = PinholeCamera(
        name=CAMERA, fovy_deg=config.fovy_deg, width=config.width, height=config.height
    )
    add_camera(spec, wb, camera, pos=eye, quat_wxyz=camera_quat_looking_at(eye, target))
    return spec.compile()


class _NoJoints:
    """The scene has no robot: an always-valid empty encoder reading."""

    def read(self, data: mujoco.MjData, rng: np.random.Generator) -> JointState:
        return JointState(t=float(data.time), q=np.zeros(0))


def _plant(model: mujoco.MjModel, sensor: SimSensor, rng: np.random.Generator) -> SimPlant:
    cfg = SimPlantConfig(
        actuators=(), palm_body="world", object_body=OBJECT_BODY, object_geom=OBJECT_GEOM
    )
    return SimPlant(model, config=cfg, joint_sensor=_NoJoints(), sensors=[sensor], rng=rng)


def camera_config(config: PoseFilterConfig) -> FiducialCameraConfig:
    """The rendered camera of this experiment."""
    return FiducialCameraConfig(
        name="camera",
        camera=CAMERA,
        tag_id=config.tag_id,
        tag_size_m=config.tag_size_m,
        width=config.width,
        height=config.height,
        pixel_noise_std=config.pixel_noise_std,
    )


def fast_config(config: PoseFilterConfig, noise: PoseNoiseProfile) -> NoisyPoseConfig:
    """The fast pose sensor of this experiment with the given noise profile."""
    return NoisyPoseConfig(
        name="fast_pose",
        camera=CAMERA,
        tag_site=TAG_SITE,
        tag_id=config.tag_id,
        tag_size_m=config.tag_size_m,
        width=config.width,
        height=config.height,
        noise=noise,
    )


def _collect(
    plant: SimPlant, name: str, config: PoseFilterConfig, bar: Any
) -> tuple[list[PoseMeasurement], list[np.ndarray]]:
    """Step until ``frames`` samples taken after ``settle_s`` are delivered: (readings, X_CT).

    A sample is new when its time ``t`` changes; ``settle_s`` exceeds the latency, so every
    counted reading is a delivered sample (valid or a missed detection), and its truth is the
    tag pose at the step it was taken.
    """
    readings: list[PoseMeasurement] = []
    truths: list[np.ndarray] = []
    truth_at: dict[int, np.ndarray] = {}
    last_t = -math.inf
    dt = plant.physics_dt
    max_steps = 2 * int((config.settle_s + (config.frames + 5) / 30.0 + 1.0) / dt)
    for _ in range(max_steps):
        truth_at[round(plant.time / dt)] = tag_pose_in_camera(
            plant.model, plant.data, camera=CAMERA, site=TAG_SITE
        )
        r = plant.read().readings[name]
        assert isinstance(r, PoseMeasurement)
        if r.t > last_t + 1e-9 and r.t >= config.settle_s - 1e-9:
            last_t = r.t
            readings.append(r)
            truths.append(truth_at[round(r.t / dt)])
            bar.update(1)
            if len(readings) >= config.frames:
                break
        plant.step()
    return readings, truths


def spread(errors: np.ndarray) -> dict[str, float]:
    """Per-axis std of (n, 6) errors [m, rad] in the table's units (cm, deg)."""
    s = np.std(errors, axis=0, ddof=1)
    return _to_table_units(s)


def _to_table_units(v: np.ndarray) -> dict[str, float]:
    scale = np.array([100.0] * 3 + [math.degrees(1.0)] * 3)
    return {k: float(x) for k, x in zip(AXES, np.asarray(v) * scale, strict=True)}


def _filtered_errors(
    readings: list[PoseMeasurement], truths: list[np.ndarray], window: int
) -> tuple[np.ndarray, np.ndarray]:
    state = initial_pose_filter(window)
    t_out, e_out = [], []
    truth_by_t = {r.t: X for r, X in zip(readings, truths, strict=True)}
    for r in readings:
        state = update_pose_filter(state, r)
        if len(state.samples) == window:
            f = filtered_pose(state)
            X_true = truth_by_t[state.samples[-1].t]
            t_out.append(state.samples[-1].t)
            e_out.append(pose_error_C(f, X_true))
    return np.asarray(t_out), np.asarray(e_out).reshape(-1, 6)


@dataclass
class PoseFilterOutcome:
    """What a run produced (for tests and benchmarks)."""

    result: ExperimentResult
    camera_readings: list[PoseMeasurement]
    raw_errors: np.ndarray
    filtered_errors: np.ndarray
    profile: PoseNoiseProfile
    fast_errors: np.ndarray


def _profile_table(p: PoseNoiseProfile) -> dict[str, Any]:
    return {
        "std": _to_table_units(np.asarray(p.std)),
        "bias": _to_table_units(np.asarray(p.bias)),
        "correlation": [list(r) for r in p.correlation],
        "dropout_prob": p.dropout_prob,
        "n_samples": p.n_samples,
    }


def run_pose_filter(
    config: PoseFilterConfig, out_dir: Path | None = None, show_progress: bool = False
) -> PoseFilterOutcome:
    """Collect frames with the rendered camera, filter, fit the fast sensor, write results."""
    from inhand.viz.camera import plot_detection_overlay, plot_pose_series

    rng = np.random.default_rng(config.seed)
    cam_rng, fast_rng = rng.spawn(2)
    model = build_model(config)
    camera = FiducialCameraSensor(camera_config(config), model)
    bar = tqdm(total=2 * config.frames, unit="frame", disable=not show_progress, leave=False)
    try:
        plant = _plant(model, camera, cam_rng)
        readings, truths = _collect(plant, "camera", config, bar)
        valid = [(r, X) for r, X in zip(readings, truths, strict=True) if r.valid]
        X_truth_last = truths[-1]
        frame, det = camera.last_frame, camera.last_detection
    finally:
        camera.close()
    n_valid = len(valid)
    raw = np.array([pose_error_C(r, X) for r, X in valid]).reshape(-1, 6)
    t_raw = np.array([r.t for r, _ in valid])
    t_f, filt = _filtered_errors([r for r, _ in valid], [X for _, X in valid], config.window)
    failure = ""
    if n_valid < config.window + 2:
        failure = f"only {n_valid} of {len(readings)} frames detected the tag"
        profile = PoseNoiseProfile()
    else:
        profile = fit_noise_profile(
            [r for r, _ in valid] + [r for r in readings if not r.valid], X_CT_true=X_truth_last
        )
    # The fast sensor over the same number of frames, from its own plant.
    fast = NoisyPoseSensor(fast_config(config, profile), model)
    f_readings, f_truths = _collect(_plant(model, fast, fast_rng), "fast_pose", config, bar)
    bar.close()
    fast_err = np.array(
        [pose_error_C(r, X) for r, X in zip(f_readings, f_truths, strict=True) if r.valid]
    ).reshape(-1, 6)

    metrics: dict[str, Any] = {"frames": len(readings), "detected": n_valid}
    metrics["detection_rate"] = n_valid / max(1, len(readings))
    if not failure:
        raw_std, filt_std = spread(raw), spread(filt)
        reduction = {k: raw_std[k] / filt_std[k] if filt_std[k] > 0 else math.inf for k in AXES}
        metrics |= {
            "raw_std": raw_std,
            "filtered_std": filt_std,
            "paper_raw_std": PAPER_RAW_STD,
            "paper_filtered_std": PAPER_FILTERED_STD,
            "reduction": reduction,
            "expected_white_noise_reduction": math.sqrt(config.window),
            "raw_over_paper": {k: raw_std[k] / PAPER_RAW_STD[k] for k in AXES},
            "raw_within_3x_of_paper": {
                k: bool(1 / 3 <= raw_std[k] / PAPER_RAW_STD[k] <= 3) for k in AXES
            },
            "raw_mean_error": _to_table_units(raw.mean(axis=0)),
            "filtered_mean_error": _to_table_units(filt.mean(axis=0)),
            "fast_sensor_profile": _profile_table(profile),
            "fast_sensor_std": spread(fast_err) if len(fast_err) > 2 else {},
            "fast_sensor_mean_error": _to_table_units(fast_err.mean(axis=0))
            if len(fast_err)
            else {},
        }
        bad = [k for k in AXES if not reduction[k] >= 2.0]
        if bad:
            failure = f"filtered std not 2x below raw on {', '.join(bad)}"
    result = ExperimentResult(
        experiment="pose-filter",
        status="failed" if failure else "ok",
        failure_reason=failure,
        seed=config.seed,
        config=config,
        object={
            "shape": "box",
            "half_extent_m": _BOX_HALF_M,
            "mass_kg": 0.2,
            "tag": {"family": "tag36h11", "id": config.tag_id, "size_m": config.tag_size_m},
            "X_CT_true": X_truth_last,
        },
        metrics=metrics,
    )
    if out_dir is not None and frame is not None:
        plot_detection_overlay(
            frame,
            out_dir / "detection_overlay.png",
            K=camera.camera.K,
            tag_size_m=config.tag_size_m,
            corners_px=None if det is None else det.corners_px,
            X_CT=None if det is None else det.X_CT,
            X_CT_true=X_truth_last,
            title=f"{config.width}x{config.height}, tag {config.tag_size_m * 100:g} cm at "
            f"{config.distance_m:g} m",
        )
        result.artifacts.append("detection_overlay.png")
    if out_dir is not None and len(raw):
        scale = np.array([1e3] * 3 + [math.degrees(1.0)] * 3)
        plot_pose_series(
            t_raw,
            raw * scale,
            t_f,
            filt * scale,
            out_dir / "pose_series.png",
            title=f"static tag: raw vs {config.window}-sample sliding mean (error vs truth)",
        )
        result.artifacts.append("pose_series.png")
    if out_dir is not None:
        result.write(out_dir)
    return PoseFilterOutcome(
        result=result,
        camera_readings=readings,
        raw_errors=raw,
        filtered_errors=filt,
        profile=profile,
        fast_errors=fast_err,
    )


def bench_fiducial_camera(config: PoseFilterConfig | None = None) -> dict[str, float]:
    """Cost per sample of the rendered camera (render + detect) and of the fast sensor, us,
    beside the bare physics step of the same model (all timed in this one process)."""
    config = config or PoseFilterConfig(frames=30)
    model = build_model(config)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    rng = np.random.default_rng(config.seed)
    cam = FiducialCameraSensor(camera_config(config), model)
    try:
        n_cam = max(5, config.frames)
        render, detect = [], []
        for _ in range(n_cam):
            t0 = time.perf_counter()
            img = cam.capture(data, rng)
            t1 = time.perf_counter()
            cam.detect(img, 0.0)
            t2 = time.perf_counter()
            render.append(t1 - t0)
            detect.append(t2 - t1)
    finally:
        cam.close()
    profile = PoseNoiseProfile(std=(1e-4,) * 3 + (1e-3,) * 3)
    fast = NoisyPoseSensor(fast_config(config, profile), model)
    d2 = mujoco.MjData(model)
    mujoco.mj_forward(model, d2)
    n_fast = 500
    t0 = time.perf_counter()
    for k in range(n_fast):
        fast.reset()
        d2.time = k * 1e-3
        fast.read(d2, rng)
    fast_us = (time.perf_counter() - t0) / n_fast * 1e6
    bare = float(np.median(bare_step_times_us(model, data, n_steps=2000)))
    cam_us = (float(np.median(render)) + float(np.median(detect))) * 1e6
    return {
        "camera_sample_us": cam_us,
        "camera_render_us": float(np.median(render)) * 1e6,
        "camera_detect_us": float(np.median(detect)) * 1e6,
        "fast_sensor_sample_us": fast_us,
        "bare_step_us": bare,
        "camera_over_bare_step": cam_us / bare,
        "fast_over_bare_step": fast_us / bare,
        "camera_over_fast": cam_us / fast_us,
        "image_width_px": float(config.width),
        "image_height_px": float(config.height),
    }


# -- command line ---------------------------------------------------------------------------


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--frames", type=int, default=300, help="camera frames (30 Hz) to collect")
    p.add_argument("--window", type=int, default=10, help="filter window, samples (s2: 10)")
    p.add_argument("--seed", type=int, default=0, help="seed of the pixel and fast-sensor noise")
    p.add_argument("--out", default="out/pose-filter", help="output folder")


def _from_args(args: argparse.Namespace) -> PoseFilterConfig:
    return PoseFilterConfig(frames=args.frames, window=args.window, seed=args.seed)


def _run(config: PoseFilterConfig, out_dir: Path, show_progress: bool) -> ExperimentResult:
    outcome = run_pose_filter(config, out_dir, show_progress)
    res = outcome.result
    m = res.metrics
    print(
        f"pose-filter: {m['detected']}/{m['frames']} frames detected, window {config.window}, "
        f"seed {config.seed}"
    )
    if "raw_std" in m:
        rows = [
            [
                k,
                *(f"{v:.3g}" for v in (m["raw_std"][k], m["filtered_std"][k])),
                f"{m['reduction'][k]:.2f}",
                *(
                    f"{v:.3g}"
                    for v in (
                        PAPER_RAW_STD[k],
                        PAPER_FILTERED_STD[k],
                        m["raw_mean_error"][k],
                        m["fast_sensor_std"][k],
                    )
                ),
            ]
            for k in AXES
        ]
        print(
            format_table(
                [
                    "axis",
                    "raw std",
                    "filtered std",
                    "reduction",
                    "paper raw",
                    "paper filt",
                    "raw mean err",
                    "fast std",
                ],
                rows,
            )
        )
    print(f"status: {res.status}" + (f" ({res.failure_reason})" if res.failure_reason else ""))
    print(f"wrote {out_dir / 'results.json'} and {', '.join(res.artifacts)}")
    return res


register(
    ExperimentEntry(
        name="pose-filter",
        summary="s2 Table I: static AprilTag pose spread from a rendered camera, raw vs filtered",
        add_arguments=_add_arguments,
        from_args=_from_args,
        run=_run,
        default_config=PoseFilterConfig,
    )
)
