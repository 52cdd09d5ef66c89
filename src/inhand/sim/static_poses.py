"""Hold a mocap-carried rig at a sequence of static poses and record a wrist F/T sensor there.

Used by the F/T calibration experiment (s5, Appendix A.1, Fig. A1b): at each pose the rig is
set, a settling time passes (it also drains the samples the sensor's delay still holds from the
previous pose), then every sample delivered during the hold is kept, together with chosen
MuJoCo sensors (e.g. the rig's IMU accelerometer) read at the same physics steps.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError, ModelError
from inhand.sensors.wrist_ft import WristFTSensor
from inhand.sim.watch import world_built

__all__ = ["StaticPoseSamples", "hold_static_poses"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class StaticPoseSamples:
    """What was recorded during one static pose.

    Attributes:
        quat_WF: the mocap body's orientation in the world, wxyz, shape (4,).
        t: time each kept sample was taken, s, shape (k,).
        wrench_S: the sensor's readings [f N, tau N m] in S, shape (k, 6).
        sensordata: per MuJoCo sensor name, its values at the steps that delivered the kept
            samples, shape (k, dim).
    """

    quat_WF: FloatArray
    t: FloatArray
    wrench_S: FloatArray
    sensordata: dict[str, FloatArray]


def hold_static_poses(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    *,
    mocap_body: str,
    quats_WF: ArrayLike,
    sensor: WristFTSensor,
    rng: np.random.Generator,
    hold_s: float,
    settle_s: float,
    mj_sensors: Sequence[str] = (),
    progress: Callable[[int], None] | None = None,
) -> list[StaticPoseSamples]:
    """Pose the rig at each orientation and record the sensor while it is held.

    Args:
        model, data: the compiled rig and its data.
        mocap_body: the mocap body that carries the rig (its position is kept).
        quats_WF: orientations, wxyz, shape (N, 4).
        sensor: the wrist F/T sensor, read every physics step.
        rng: the generator the sensor's noise is drawn from.
        hold_s: recording time per pose, s, > 0.
        settle_s: time discarded after each pose change, s, >= the sensor's delay.
        mj_sensors: MuJoCo sensors to record beside it.
        progress: called with 1 after each pose.

    Raises:
        ModelError: unknown or non-mocap body, unknown MuJoCo sensor.
        ConfigError: bad quaternions or times.
    """
    b = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, mocap_body))
    if b < 0 or int(model.body_mocapid[b]) < 0:
        raise ModelError(f"{mocap_body!r} is not a mocap body of the model")
    mocap = int(model.body_mocapid[b])
    q = np.asarray(quats_WF, dtype=float)
    if q.ndim != 2 or q.shape[1] != 4 or not np.all(np.isfinite(q)) or len(q) == 0:
        raise ConfigError(f"quats_WF must be a finite (N, 4) array, got shape {q.shape}")
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    if not (math.isfinite(hold_s) and hold_s > 0.0):
        raise ConfigError(f"hold_s must be > 0 s, got {hold_s}")
    if not (math.isfinite(settle_s) and settle_s >= sensor.config.delay_s):
        raise ConfigError(
            f"settle_s must be >= the sensor delay {sensor.config.delay_s:g} s, got {settle_s}"
        )
    slices = {}
    for name in mj_sensors:
        s = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name))
        if s < 0:
            raise ModelError(f"the model has no sensor named {name!r}")
        adr, dim = int(model.sensor_adr[s]), int(model.sensor_dim[s])
        slices[name] = slice(adr, adr + dim)
    dt = float(model.opt.timestep)
    n_settle = math.ceil(settle_s / dt - 1e-9)
    n_hold = math.ceil(hold_s / dt - 1e-9)
    out: list[StaticPoseSamples] = []
    watched = world_built(model, data)  # a viewer, when the run has one
    for quat in q:
        data.mocap_quat[mocap] = quat
        mujoco.mj_forward(model, data)
        t_keep = float(data.time) + n_settle * dt - 1e-9
        last_t = -math.inf
        ts: list[float] = []
        ws: list[FloatArray] = []
        extra: dict[str, list[FloatArray]] = {name: [] for name in slices}
        for _ in range(n_settle + n_hold):
            mujoco.mj_step(model, data)
            if watched is not None:
                watched()
            reading = sensor.read(data, rng)
            if not reading.valid or reading.t <= last_t or reading.t < t_keep:
                continue
            last_t = reading.t
            ts.append(reading.t)
            ws.append(np.concatenate([reading.force_S, reading.torque_S]))
            for name, sl in slices.items():
                extra[name].append(np.array(data.sensordata[sl]))
        out.append(
            StaticPoseSamples(
                quat_WF=quat.copy(),
                t=np.array(ts),
                wrench_S=np.array(ws).reshape(-1, 6),
                sensordata={k: np.array(v).reshape(len(ts), -1) for k, v in extra.items()},
            )
        )
        if progress is not None:
            progress(1)
    return out
