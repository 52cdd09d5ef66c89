"""``inhand bench sensors``: the cost of every sensor model beside the bare physics step.

Each sensor is timed in the world it is used in (the fingertip force sensors on the Allegro hand
holding the default object, the tactile pad and the optical dome under their probes, the fiducial
camera looking at its tagged box), each beside the bare step of that same world in the same run.

docs/sensing.md states no per-sensor time budget, so the criteria are that every figure of each
sensor is finite and positive, and that the fast noisy-pose sensor is cheaper per sample than the
rendered camera it stands in for (docs/sensing.md: "the fast noisy-pose sensor is the one for
long sweeps").
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from inhand.errors import ConfigError
from inhand.experiments.criteria import Criterion, at_least, is_true
from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.reorient.run import run_trial
from inhand.experiments.reorient.world import ReorientWorld
from inhand.experiments.skeleton import Experiment, Outcome, RunContext, check_seed
from inhand.sensors.fiducial_camera import FiducialCameraSensor, NoisyPoseSensor, PoseNoiseProfile
from inhand.sensors.optical_dome import OpticalDomeConfig, OpticalDomeSensor
from inhand.sensors.tactile_array import TactileArrayConfig, TactileArraySensor
from inhand.sim import dome_probe_rig
from inhand.sim.probe import PAD_NAME, ProbeRig, ProbeRigConfig, build_probe_rig
from inhand.sim.timing import bare_step_times_us, step_with_times_us

from .pose_config import PoseFilterConfig
from .pose_scene import build_model, camera_config, fast_pose_config

__all__ = [
    "SENSORS",
    "SensorsBench",
    "SensorsBenchConfig",
    "bench_fiducial_camera",
    "bench_fingertip_force",
    "bench_optical_dome",
    "bench_sensors",
    "bench_tactile_array",
]


def _grasped_world() -> tuple[ReorientWorld, mujoco.MjData]:
    """The default reorientation world in the state where it starts rotating (object held)."""
    captured: dict[str, tuple[ReorientWorld, mujoco.MjData]] = {}

    def on_phase(phase: str, world: ReorientWorld) -> None:
        if phase == "rotate":
            snapshot = mujoco.MjData(world.model)
            mujoco.mj_copyData(snapshot, world.model, world.plant.data)
            captured["world"] = (world, snapshot)

    config = ReorientExperimentConfig(rotation_time_limit_s=0.02)
    run_trial(config, phase_hook=on_phase, record_rotation=False)
    if "world" not in captured:
        raise ConfigError("the fingertip-force benchmark trial never reached a grasp")
    return captured["world"]


def bench_fingertip_force(n_steps: int = 2000, seed: int = 0) -> dict[str, float]:
    """Four 3-axis fingertip force sensors read every physics step, beside the bare step (us).

    Timed from the state in which the default reorientation trial starts rotating: the hand
    holds the object, each sensor has its contact to sum. Medians over chunks of 100 steps.
    """
    world, grasped = _grasped_world()
    rng = np.random.default_rng(seed)
    sensors = world.plant.sensors

    def read_all(data: mujoco.MjData) -> None:
        for sensor in sensors:
            sensor.read(data, rng)

    bare = float(np.median(bare_step_times_us(world.model, grasped, n_steps=n_steps)))
    with_sensors = float(
        np.median(step_with_times_us(world.model, grasped, read_all, n_steps=n_steps))
    )
    return {
        "bare_step_us": bare,
        "step_with_sensors_us": with_sensors,
        "per_sensor_us": (with_sensors - bare) / max(1, len(sensors)),
        "n_sensors": float(len(sensors)),
    }


def _time_tactile_pad(oversample: int, n_steps: int, seed: int) -> dict[str, float]:
    """bare / mujoco / read step times (us) of one pad with ``oversample`` vertices per taxel."""
    model = build_probe_rig(ProbeRigConfig(oversample=oversample))
    rig = ProbeRig(model)
    rig.place(0.0025, 0.0025)
    rig.press(0.0025, 0.0025, 1.0, 100)
    physics_hz = 1.0 / float(model.opt.timestep)  # a sample on every step
    sensor = TactileArraySensor(
        TactileArrayConfig(name=PAD_NAME, delay_s=0.0, rate_hz=physics_hz), model
    )
    rng = np.random.default_rng(seed)
    flags = int(model.opt.disableflags)
    timings: dict[str, float] = {}
    try:
        for label in ("bare", "mujoco", "read"):
            model.opt.disableflags = flags | (
                int(mujoco.mjtDisableBit.mjDSBL_SENSOR) if label == "bare" else 0
            )
            cb = (lambda d, s=sensor, g=rng: s.read(d, g)) if label == "read" else None
            t0 = time.perf_counter()
            rig.press(0.0025, 0.0025, 1.0, n_steps, cb)
            timings[label] = (time.perf_counter() - t0) / n_steps * 1e6
    finally:
        model.opt.disableflags = flags
    return timings


def bench_tactile_array(n_steps: int = 2000, seed: int = 0) -> dict[str, float]:
    """Cost per physics step (us) of the tactile array beside the bare step of the same model.

    The probe presses 1 N on the pad (in contact, where the sensor costs; zero without
    contact). For skins of 1 and 4 vertices per taxel per axis: ``bare``: MuJoCo sensors
    disabled; ``mujoco``: with MuJoCo's tactile depths; ``read``: plus this sensor's Python
    ``read`` every step (rate = physics rate, so every step takes a sample).
    """
    out: dict[str, float] = {}
    for os_ in (1, 4):
        for label, us in _time_tactile_pad(os_, n_steps, seed).items():
            out[f"step_{label}_os{os_}_us"] = us
        rig_cfg = ProbeRigConfig(oversample=os_)
        out[f"vertices_os{os_}"] = float(rig_cfg.rows * rig_cfg.cols * os_**2)
    return out


def bench_optical_dome(n_steps: int = 3000, seed: int = 0) -> dict[str, float]:
    """Cost of the dome sensor per physics step and per 30 Hz frame beside the bare step (us)."""
    model = dome_probe_rig.build_probe_rig(dome_probe_rig.ProbeRigConfig())
    sensor = OpticalDomeSensor(
        OpticalDomeConfig(name="dome", prefix=dome_probe_rig.DOME_PREFIX), model
    )
    rig = dome_probe_rig.ProbeRig(model, sensor)
    return dome_probe_rig.time_dome_sensor(rig, np.random.default_rng(seed), n_steps=n_steps)


def _time_camera(
    config: PoseFilterConfig, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator
) -> tuple[float, float]:
    """Median render and detect time per frame of the rendered camera, s."""
    cam = FiducialCameraSensor(camera_config(config), model)
    try:
        render, detect = [], []
        for _ in range(max(5, config.frames)):
            t0 = time.perf_counter()
            img = cam.capture(data, rng)
            t1 = time.perf_counter()
            cam.detect(img, 0.0)
            t2 = time.perf_counter()
            render.append(t1 - t0)
            detect.append(t2 - t1)
    finally:
        cam.close()
    return float(np.median(render)), float(np.median(detect))


def _time_fast_pose(
    config: PoseFilterConfig, model: mujoco.MjModel, rng: np.random.Generator, n: int
) -> float:
    """Mean time per sample of the fast noisy-pose sensor, us."""
    profile = PoseNoiseProfile(std=(1e-4,) * 3 + (1e-3,) * 3)
    fast = NoisyPoseSensor(fast_pose_config(config, profile), model)
    d2 = mujoco.MjData(model)
    mujoco.mj_forward(model, d2)
    t0 = time.perf_counter()
    for k in range(n):
        fast.reset()
        d2.time = k * 1e-3
        fast.read(d2, rng)
    return (time.perf_counter() - t0) / n * 1e6


def bench_fiducial_camera(
    config: PoseFilterConfig | None = None, *, fast_samples: int = 500, n_steps: int = 2000
) -> dict[str, float]:
    """Cost per sample of the rendered camera (render + detect) and of the fast sensor, us,
    beside the bare physics step of the same model (all timed in this one process)."""
    config = config or PoseFilterConfig(frames=30)
    model = build_model(config)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    rng = np.random.default_rng(config.seed)
    render_s, detect_s = _time_camera(config, model, data, rng)
    fast_us = _time_fast_pose(config, model, rng, fast_samples)
    bare = float(np.median(bare_step_times_us(model, data, n_steps=n_steps)))
    cam_us = (render_s + detect_s) * 1e6
    return {
        "camera_sample_us": cam_us,
        "camera_render_us": render_s * 1e6,
        "camera_detect_us": detect_s * 1e6,
        "fast_sensor_sample_us": fast_us,
        "bare_step_us": bare,
        "camera_over_bare_step": cam_us / bare,
        "fast_over_bare_step": fast_us / bare,
        "camera_over_fast": cam_us / fast_us,
        "image_width_px": float(config.width),
        "image_height_px": float(config.height),
    }


@dataclass(frozen=True, kw_only=True)
class SensorsBenchConfig:
    """How much of each sensor is timed.

    Attributes:
        seed: seed of every sensor's noise while timed.
        n_steps: physics steps per timed figure (force sensors, tactile pad, bare steps).
        dome_steps: physics steps per timed dome figure (best of 3).
        camera_frames: rendered camera frames timed (at least 5).
        fast_samples: fast noisy-pose sensor samples timed.
    """

    seed: int = 0
    n_steps: int = 2000
    dome_steps: int = 3000
    camera_frames: int = 30
    fast_samples: int = 500

    def __post_init__(self) -> None:
        check_seed(self.seed)
        for name in ("n_steps", "dome_steps", "camera_frames", "fast_samples"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ConfigError(f"{name} must be an integer >= 1, got {v!r}")
        if self.camera_frames < 12:  # the pose-filter config needs frames >= window + 2
            raise ConfigError(f"camera_frames must be >= 12, got {self.camera_frames}")


def _parts(config: SensorsBenchConfig) -> dict[str, Callable[[], dict[str, float]]]:
    camera = PoseFilterConfig(frames=config.camera_frames, seed=config.seed)
    return {
        "fingertip_force": lambda: bench_fingertip_force(config.n_steps, config.seed),
        "tactile_array": lambda: bench_tactile_array(config.n_steps, config.seed),
        "optical_dome": lambda: bench_optical_dome(config.dome_steps, config.seed),
        "fiducial_camera": lambda: bench_fiducial_camera(
            camera, fast_samples=config.fast_samples, n_steps=config.n_steps
        ),
    }


SENSORS = ("fingertip_force", "tactile_array", "optical_dome", "fiducial_camera")
"""The sensors timed, in order; each figure is named ``SENSOR.figure``."""


def bench_sensors(
    config: SensorsBenchConfig | None = None,
    out: dict[str, float] | None = None,
    on_sensor: Callable[[], None] | None = None,
) -> dict[str, float]:
    """Every sensor's cost, prefixed by the sensor: ``fingertip_force.*``, ``tactile_array.*``...

    The figures are added to ``out`` (a new dict by default) as each sensor finishes;
    ``on_sensor()`` is called after each.
    """
    out = {} if out is None else out
    parts = _parts(config or SensorsBenchConfig())
    for prefix in SENSORS:
        for key, value in parts[prefix]().items():
            out[f"{prefix}.{key}"] = float(value)
        if on_sensor is not None:
            on_sensor()
    return out


def _finite_positive(metrics: dict[str, float], prefix: str) -> bool | None:
    values = [v for k, v in metrics.items() if k.startswith(prefix + ".")]
    if not values:
        return None
    return all(math.isfinite(v) and v > 0 for v in values)


class SensorsBench(Experiment[SensorsBenchConfig]):
    """Each sensor model's cost beside the bare physics step of its world, in one process."""

    name = "sensors"
    summary = "each sensor model's cost beside the bare physics step of its world"
    kind = "benchmark"

    def config_from_args(self, args: argparse.Namespace) -> SensorsBenchConfig:
        return SensorsBenchConfig(seed=args.seed)

    def default_config(self) -> SensorsBenchConfig:
        return SensorsBenchConfig()

    def fast_config(self) -> SensorsBenchConfig:
        return SensorsBenchConfig(n_steps=200, dome_steps=200, camera_frames=12, fast_samples=50)

    def run(self, config: SensorsBenchConfig, ctx: RunContext) -> Outcome:
        figures: dict[str, float] = {}
        outcome = Outcome(metrics=figures)
        ctx.keep(outcome)  # partial: the sensors timed so far
        update = ctx.progress(len(SENSORS), "sensor")
        bench_sensors(config, figures, lambda: update(1))
        return outcome

    def criteria(self, config: SensorsBenchConfig, outcome: Outcome) -> list[Criterion]:
        m = dict(outcome.metrics)
        out = [
            is_true(
                f"{s}_figures_finite_positive",
                _finite_positive(m, s),
                "docs/sensing.md states no time budget: every figure measured, finite, > 0",
            )
            for s in SENSORS
        ]
        out.append(
            at_least(
                "fiducial_camera.camera_over_fast",
                m.get("fiducial_camera.camera_over_fast"),
                1.0,
                "docs/sensing.md: the fast noisy-pose sensor is the cheap one for long sweeps",
            )
        )
        return out
