"""A planar object pose and its covariance from one 6D pose measurement (s5 Sec. 5's start).

s5 starts Algorithm 1 from "an initial vision estimate" of the object pose at t0 (Sec. 1), taken
in its experiment from the motion capture that tracks LEDs on the object (Sec. 5). Such a
measurement is a 6D pose of a marker frame B in the tracker's reference frame A
(:class:`~inhand.sensors.readings.PoseMeasurement`: ``p_AB``, ``quat_AB``) with an error
``[dp (m), dtheta (rad)]`` in A whose covariance ``cov_A`` (6 x 6) the tracker's datasheet or a
fit gives (``R_meas = exp([dtheta]) R_true``, as
:class:`~inhand.sensors.fiducial_camera.PoseNoiseProfile`). With the calibration ``X_WA`` of A in
the plane frame W (s5 calibrated its motion capture to the robot's joints [28]) the planar pose is

    X_WB = X_WA X_AB,     pose = [x_WB, y_WB, atan2(R_WB[1, 0], R_WB[0, 0])]

and, to first order, ``dp_W = R_WA dp_A`` and the heading error is the vertical part of
``R_WA dtheta_A`` (B is level: its z axis is the plane's normal), so

    cov = J cov_A J^T,     J = [[R_WA[0, :], 0], [R_WA[1, :], 0], [0, R_WA[2, :]]]   (3 x 6).

The marker frame B must be mounted level with its origin over the object frame's origin and its
axes along the object's, so that B's planar pose is the object's (the experiment's world mounts
it so).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from inhand.errors import ConfigError, SensorError
from inhand.estimation.haptic_tracking import check_covariance
from inhand.sensors.readings import PoseMeasurement

__all__ = ["StartPose", "StartPoseSource", "planar_start_pose"]

FloatArray = NDArray[np.float64]


def _frozen(a: ArrayLike) -> FloatArray:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, kw_only=True)
class StartPoseSource:
    """Where the start pose measurement comes from and how accurate it is.

    Attributes:
        X_WA: pose of the measurement's reference frame A (the motion-capture or camera frame)
            in the plane frame W, 4 x 4 homogeneous, m (a calibration, not a measurement).
        cov_A: covariance of the measurement error [dp_A (m), dtheta_A (rad)] in A, 6 x 6,
            symmetric PSD (m^2, m rad, rad^2 blocks).
    """

    X_WA: FloatArray
    cov_A: FloatArray

    def __post_init__(self) -> None:
        X = np.asarray(self.X_WA, dtype=float)
        if X.shape != (4, 4) or not np.all(np.isfinite(X)):
            raise ConfigError(f"X_WA must be a finite 4 x 4 transform, got {self.X_WA!r}")
        R = X[:3, :3]
        if not np.allclose(R @ R.T, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0.0:
            raise ConfigError(f"X_WA's rotation must be orthonormal and proper, got {R.tolist()}")
        if not np.allclose(X[3], [0.0, 0.0, 0.0, 1.0]):
            raise ConfigError(f"X_WA's last row must be [0, 0, 0, 1], got {X[3].tolist()}")
        object.__setattr__(self, "X_WA", _frozen(X))
        object.__setattr__(self, "cov_A", _frozen(check_covariance(self.cov_A, 6, "cov_A")))


@dataclass(frozen=True, kw_only=True)
class StartPose:
    """The object's planar start pose in W and its covariance.

    Attributes:
        t: time the measurement was taken, s.
        pose: [x, y, theta] in W, m, m, rad (theta in (-pi, pi]), shape (3,).
        cov: its covariance, m^2 / rad^2, shape (3, 3), symmetric PSD.
    """

    t: float
    pose: FloatArray
    cov: FloatArray

    def __post_init__(self) -> None:
        pose = np.asarray(self.pose, dtype=float)
        if pose.shape != (3,) or not np.all(np.isfinite(pose)) or not math.isfinite(self.t):
            raise ConfigError(f"a start pose needs a finite time and (3,) pose, got {self!r}")
        object.__setattr__(self, "pose", _frozen(pose))
        object.__setattr__(self, "cov", _frozen(check_covariance(self.cov, 3, "cov")))


def planar_start_pose(reading: PoseMeasurement, source: StartPoseSource) -> StartPose:
    """The planar pose of the measured frame B in W and its covariance (module docstring).

    Raises:
        SensorError: the reading is not valid, is not finite, or its quaternion is not unit.
    """
    p = np.asarray(reading.p_AB, dtype=float)
    q = np.asarray(reading.quat_AB, dtype=float)
    if not reading.valid:
        raise SensorError(
            f"the start pose reading of {reading.frame!r} at t={reading.t} is invalid"
        )
    if (
        p.shape != (3,)
        or q.shape != (4,)
        or not (np.all(np.isfinite(p)) and np.all(np.isfinite(q)))
    ):
        raise SensorError(f"start pose reading at t={reading.t}: bad p_AB {p!r} / quat_AB {q!r}")
    if abs(float(np.linalg.norm(q)) - 1.0) > 1e-6:
        raise SensorError(f"start pose reading at t={reading.t}: quaternion {q.tolist()} not unit")
    X_WA = source.X_WA
    R_WA = X_WA[:3, :3]
    R_WB = R_WA @ Rotation.from_quat(q, scalar_first=True).as_matrix()
    p_WB = R_WA @ p + X_WA[:3, 3]
    pose = np.array([p_WB[0], p_WB[1], math.atan2(R_WB[1, 0], R_WB[0, 0])])
    J = np.zeros((3, 6))
    J[0, :3], J[1, :3], J[2, 3:] = R_WA[0], R_WA[1], R_WA[2]
    return StartPose(t=float(reading.t), pose=pose, cov=J @ source.cov_A @ J.T)
