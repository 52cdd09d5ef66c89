"""``inhand bench sensors``: the cost of every sensor model beside the bare physics step.

Each sensor is timed in the world it is used in (the fingertip force sensors on the Allegro hand
holding the default object, the tactile pad and the optical dome under their probes, the fiducial
camera looking at its tagged box), each beside the bare step of that same world in the same run.
"""

from __future__ import annotations

import mujoco
import numpy as np

from inhand.errors import ConfigError
from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.reorient.run import run_trial
from inhand.experiments.reorient.world import ReorientWorld
from inhand.experiments.sensing.dome_probe import bench_optical_dome
from inhand.experiments.sensing.pose_filter import bench_fiducial_camera
from inhand.experiments.sensing.tactile_probe import bench_tactile_array
from inhand.sim.timing import bare_step_times_us, step_with_times_us

__all__ = ["bench_fingertip_force", "bench_sensors"]


def bench_fingertip_force(n_steps: int = 2000) -> dict[str, float]:
    """Four 3-axis fingertip force sensors read every physics step, beside the bare step (us).

    Timed from the state in which the default reorientation trial starts rotating: the hand
    holds the object, each sensor has its contact to sum. Medians over chunks of 100 steps.
    """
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
    world, grasped = captured["world"]
    rng = np.random.default_rng(0)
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


def bench_sensors() -> dict[str, float]:
    """Every sensor's cost, prefixed by the sensor: ``fingertip_force.*``, ``tactile_array.*``..."""
    out: dict[str, float] = {}
    parts = (
        ("fingertip_force", bench_fingertip_force),
        ("tactile_array", bench_tactile_array),
        ("optical_dome", bench_optical_dome),
        ("fiducial_camera", bench_fiducial_camera),
    )
    for prefix, bench in parts:
        for key, value in bench().items():
            out[f"{prefix}.{key}"] = float(value)
    return out
