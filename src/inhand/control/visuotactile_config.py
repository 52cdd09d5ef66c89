"""Settings and tasks of the visuotactile controller (paper s2, Secs. III-V).

Gains are continuous-time (per second), so they do not change with the control rate; the step of
Eq. 2 at one tick of length dt is ``dt (k_p e + k_i integral(e))``. Defaults were tuned on the
default box, seed 0 (docs/visuotactile.md gives the runs that judge them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields
from inhand.control.interface import Task
from inhand.errors import ConfigError
from inhand.estimation.blob_window import BlobWindowConfig
from inhand.estimation.grasped_pose import GraspedPoseConfig

__all__ = ["MoveObjectTask", "VisionGraspTask", "VisuotactileConfig"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class VisuotactileConfig:
    """The local manipulation controller's settings.

    Attributes:
        rate_hz: control rate, Hz (s2 Sec. IV: 125, KUKA FRI).
        f_desired_n: planned grasp force per contact, N (Fig. 5 magnitudes for two pads).
        f_contact_n: the lowest force the grasp ramp starts from, N (a pad stops approaching
            when its blob shows contact, ``tactile.contact_force_n``).
        ramp_s: time to ramp the grasp force from f_contact to f_desired, s.
        kp_position, ki_position: PI gains of Eq. 2 on position, 1/s and 1/s^2.
        kp_rotation, ki_rotation: PI gains of Eq. 2 on orientation, 1/s and 1/s^2 (s2 Sec. IV:
            rotational gains are the more conservative).
        integral_zone_m, integral_zone_rad: the integrals accumulate only while the errors are
            inside these bounds, m and rad (conditional integration: the incremental joint
            command already integrates, so during a large move the I term would only wind up
            and overshoot).
        integral_limit_m, integral_limit_rad: anti-windup bounds of the integrals, m s, rad s.
        max_speed_m_s, max_rotation_deg_s: bounds of the Eq. 2 step per second.
        max_accel_m_s2, max_angular_accel_deg_s2: bounds of its change (the object's commanded
            acceleration), m/s^2 and deg/s^2.
        k_force_m_per_ns: P gain of the force loop: contact displacement per N of force error
            per second, m/(N s) (s2 Sec. V: force is the subordinate, P-controlled variable).
        approach_speed_m_s: how fast the pads close on the object, m/s.
        approach_gain: P gain that brings each pad's line of approach onto the grasp point, 1/s.
        approach_gate_m: a pad closes only once its line passes this near the grasp point, m.
        grasp_offset_m: z0 of Sec. IV a): the grasp point lies this far below the marker, m
            (s2: a constant set by the sensor module's size; ours: half the pad's 8 cm height
            less 1 cm, so the pad's face covers the side of a 4-8 cm tall object).
        force_bounds: the planned force per contact is kept within these multiples of f_d.
        settled_force_fraction: the grasp holds (HOLDING) once every contact's force is within
            this fraction of its plan after the ramp.
        max_joint_accel_rad_s2: a safety bound on the change of joint velocity, rad/s^2 (the
            object-level bound above does the smoothing; see the controller's docstring).
        servo_lag_s: the position servo's velocity lag kv / kp, s; the command leads by
            ``servo_lag_s * qdot`` (velocity feed-forward). 0 disables it.
        lost_contact_s: a pad without contact this long while holding ends the task, s.
        pose: the fiducial pose filter (window of 20 frames, relative to the tips).
        tactile: the tactile blob window (20 frames).
    """

    rate_hz: float = 125.0
    f_desired_n: float = 10.0
    f_contact_n: float = 0.5
    ramp_s: float = 1.0
    kp_position: float = 2.0
    ki_position: float = 0.4
    kp_rotation: float = 1.5
    ki_rotation: float = 0.3
    integral_zone_m: float = 0.005
    integral_zone_rad: float = 0.035
    integral_limit_m: float = 0.002
    integral_limit_rad: float = 0.01
    max_speed_m_s: float = 0.05
    max_rotation_deg_s: float = 15.0
    max_accel_m_s2: float = 0.1
    max_angular_accel_deg_s2: float = 30.0
    k_force_m_per_ns: float = 4e-4
    approach_speed_m_s: float = 0.02
    approach_gain: float = 2.0
    approach_gate_m: float = 0.005
    grasp_offset_m: float = 0.03
    force_bounds: tuple[float, float] = (0.2, 3.0)
    settled_force_fraction: float = 0.2
    max_joint_accel_rad_s2: float = 50.0
    servo_lag_s: float = 0.1
    lost_contact_s: float = 0.15
    pose: GraspedPoseConfig = field(default_factory=GraspedPoseConfig)
    tactile: BlobWindowConfig = field(default_factory=BlobWindowConfig)

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=(
                "rate_hz",
                "f_desired_n",
                "f_contact_n",
                "ramp_s",
                "kp_position",
                "kp_rotation",
                "integral_zone_m",
                "integral_zone_rad",
                "integral_limit_m",
                "integral_limit_rad",
                "max_speed_m_s",
                "max_rotation_deg_s",
                "max_accel_m_s2",
                "max_angular_accel_deg_s2",
                "approach_speed_m_s",
                "approach_gain",
                "approach_gate_m",
                "settled_force_fraction",
                "max_joint_accel_rad_s2",
                "lost_contact_s",
            ),
            non_negative=("ki_position", "ki_rotation", "k_force_m_per_ns", "servo_lag_s"),
            finite=("grasp_offset_m",),
        )
        lo, hi = self.force_bounds
        if not 0 < lo <= 1 <= hi:
            raise ConfigError(f"force_bounds must be 0 < low <= 1 <= high, got {self.force_bounds}")
        if self.f_contact_n >= self.f_desired_n:
            raise ConfigError(
                f"f_contact_n {self.f_contact_n} N must be below f_desired_n {self.f_desired_n} N"
            )

    @property
    def dt(self) -> float:
        """Control period, s."""
        return 1.0 / self.rate_hz

    @property
    def max_rotation_rad_s(self) -> float:
        """The rotation bound in rad/s."""
        return math.radians(self.max_rotation_deg_s)

    @property
    def max_angular_accel_rad_s2(self) -> float:
        """The angular acceleration bound in rad/s^2."""
        return math.radians(self.max_angular_accel_deg_s2)


@dataclass(frozen=True, kw_only=True)
class VisionGraspTask(Task):
    """Grasp the object the camera sees (s2 Sec. IV a): close on the point z0 below the marker
    until every pad touches, then ramp the force to ``f_desired_n`` and hold."""


@dataclass(frozen=True, kw_only=True)
class MoveObjectTask(Task):
    """Bring the held object's (marker) frame to ``X_BO_goal`` and hold it there (Eqs. 2-3).

    Attributes:
        X_BO_goal: the goal pose of the object frame O in the robot base frame B, 4x4.
    """

    X_BO_goal: FloatArray

    def __post_init__(self) -> None:
        X = np.asarray(self.X_BO_goal, dtype=float)
        R = X[:3, :3] if X.shape == (4, 4) else np.zeros((3, 3))
        if (
            X.shape != (4, 4)
            or not np.all(np.isfinite(X))
            or not np.allclose(R @ R.T, np.eye(3), atol=1e-6)
        ):
            raise ConfigError(f"X_BO_goal must be a finite 4x4 rigid transform, got {X!r}")
        object.__setattr__(self, "X_BO_goal", X)
