"""The F/T sensor calibration rig of s5, Fig. A1: a known mass on the sensor, with an IMU.

A robot flange (a mocap body: the robot of Fig. A1b holds each pose exactly) carries the sensor;
on the sensor's tool side sits the calibration body: a known mass with its centre of mass at a
known offset ``p_S_com`` from the sensor frame S, and an IMU whose frame {IMU} is at a known pose
in S. Everything on the tool side is one rigid body, so the sensor measures exactly the weight
of the calibration mass when the rig is static.

Frames: S is the site :data:`SENSOR_SITE` on :data:`LOAD_BODY` (its origin is the sensor's
measuring face); {IMU} is :data:`IMU_SITE`; the flange is :data:`FLANGE_BODY`. The MuJoCo
accelerometer :data:`IMU_SENSOR` reports the specific force in {IMU}, m/s^2 (static: -g, i.e.
+9.81 m/s^2 "up").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from inhand.checks import check_fields
from inhand.errors import ConfigError

__all__ = [
    "FLANGE_BODY",
    "IMU_SENSOR",
    "IMU_SITE",
    "LOAD_BODY",
    "SENSOR_SITE",
    "FTCalibrationRigConfig",
    "build_ft_calibration_rig",
]

FLANGE_BODY = "ft_rig_flange"
LOAD_BODY = "ft_rig_load"
SENSOR_SITE = "ft_rig_sensor"
IMU_SITE = "ft_rig_imu"
IMU_SENSOR = "ft_rig_imu_accel"

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


@dataclass(frozen=True, kw_only=True)
class FTCalibrationRigConfig:
    """The rig's known quantities (what the paper measured on a scale and by construction).

    Attributes:
        mass_kg: calibration mass m (all of the tool side), kg, > 0.
        p_S_com: its centre of mass r_COM in S, m. It must not lie along a sensor axis, or the
            torque about that axis is always zero and its gain cannot be calibrated.
        half_size_m: half extents of the calibration block, m (sets the inertia only).
        p_S_imu: origin of {IMU} in S, m.
        quat_S_imu: orientation of {IMU} in S, unit quaternion wxyz.
        sensor_offset_m: distance from the flange to the measuring face S along the flange
            z axis, m (the sensor's thickness).
        timestep: physics step, s.
        gravity_m_s2: magnitude of gravity, m/s^2, along the world's -z.
    """

    mass_kg: float = 0.5
    p_S_com: Vec3 = (0.02, -0.03, 0.05)
    half_size_m: Vec3 = (0.03, 0.03, 0.02)
    p_S_imu: Vec3 = (-0.03, 0.0, 0.02)
    quat_S_imu: Quat = (math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))
    sensor_offset_m: float = 0.012
    timestep: float = 0.001
    gravity_m_s2: float = 9.81

    def __post_init__(self) -> None:
        check_fields(self, positive=("mass_kg", "gravity_m_s2"), non_negative=("sensor_offset_m",))
        for name in ("p_S_com", "half_size_m", "p_S_imu"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise ConfigError(f"{name} must be three finite values (m), got {v.tolist()}")
            object.__setattr__(self, name, tuple(float(x) for x in v))
        if min(self.half_size_m) <= 0.0:
            raise ConfigError(f"half_size_m must be > 0 m, got {self.half_size_m}")
        r = np.asarray(self.p_S_com)
        for k, axis in enumerate("xyz"):
            if np.linalg.norm(np.delete(r, k)) < 1e-3:
                raise ConfigError(
                    f"p_S_com {self.p_S_com} lies along the sensor's {axis} axis: the torque "
                    f"about {axis} would be zero in every pose; offset it by >= 1 mm off that axis"
                )
        q = np.asarray(self.quat_S_imu, dtype=float)
        if q.shape != (4,) or not np.all(np.isfinite(q)) or abs(np.linalg.norm(q) - 1.0) > 1e-6:
            raise ConfigError(f"quat_S_imu must be a unit quaternion wxyz, got {q.tolist()}")
        object.__setattr__(self, "quat_S_imu", tuple(float(x) for x in q))
        if not (math.isfinite(self.timestep) and 0.0 < self.timestep <= 0.01):
            raise ConfigError(f"timestep must be in (0, 0.01] s, got {self.timestep}")


def build_ft_calibration_rig(config: FTCalibrationRigConfig | None = None) -> mujoco.MjSpec:
    """The rig as an MjSpec (compile it with ``spec.compile()``).

    Bodies: the mocap flange at 0.5 m height and, welded to it, the tool side carrying the
    sensor site S, the calibration block (mass at ``p_S_com``) and the IMU site with its
    accelerometer. The model has no degrees of freedom: set ``data.mocap_quat`` to pose it.
    """
    cfg = config or FTCalibrationRigConfig()
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.modelname = "ft_calibration_rig"
    spec.option.timestep = cfg.timestep
    spec.option.gravity = [0.0, 0.0, -cfg.gravity_m_s2]
    box = mujoco.mjtGeom.mjGEOM_BOX
    flange = spec.worldbody.add_body(name=FLANGE_BODY, mocap=True, pos=[0.0, 0.0, 0.5])
    flange.add_geom(
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[0.025, 0.005, 0.0],
        pos=[0.0, 0.0, 0.005],
        contype=0,
        conaffinity=0,
        rgba=[0.4, 0.4, 0.45, 1.0],
    )
    load = flange.add_body(name=LOAD_BODY, pos=[0.0, 0.0, -cfg.sensor_offset_m])
    load.add_site(name=SENSOR_SITE, size=[0.004, 0.0, 0.0])
    load.add_geom(
        name="ft_rig_mass",
        type=box,
        size=list(cfg.half_size_m),
        pos=list(cfg.p_S_com),
        mass=cfg.mass_kg,
        contype=0,
        conaffinity=0,
        rgba=[0.8, 0.5, 0.2, 1.0],
    )
    load.add_site(
        name=IMU_SITE, pos=list(cfg.p_S_imu), quat=list(cfg.quat_S_imu), size=[0.003, 0, 0]
    )
    spec.add_sensor(
        name=IMU_SENSOR,
        type=mujoco.mjtSensor.mjSENS_ACCELEROMETER,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname=IMU_SITE,
    )
    spec.worldbody.add_light(pos=[0.0, 0.0, 1.5], dir=[0.0, 0.0, -1.0])
    return spec
