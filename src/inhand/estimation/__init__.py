"""Estimation: readings -> estimates, pure; stateful ones are update(state, ...) -> state."""

from __future__ import annotations

from inhand.estimation.fingertip_contact import FingertipContact, estimate_fingertip_contact
from inhand.estimation.gaussian_fusion import (
    chi2_interval,
    fuse_gaussians,
    fuse_hand_estimates,
    nees,
)
from inhand.estimation.haptic_tracking import (
    HandPoseEstimate,
    HapticTrackInit,
    estimate_object_pose,
    init_haptic_track,
    track_object_pose,
    tracking_jacobian,
)
from inhand.estimation.servo_force import (
    ServoTipForce,
    estimate_servo_tip_force,
    estimate_servo_tip_forces,
)
from inhand.estimation.tip_stiffness import TipStiffnessFit, fit_tip_stiffness
from inhand.estimation.touch_odometry import (
    TouchOdometryState,
    TwistEstimate,
    initial_touch_odometry,
    solve_object_twist,
    update_touch_odometry,
)
from inhand.estimation.wrench_contact import (
    CircularContact,
    estimate_circular_contact,
    object_orientation_from_tangent,
)

__all__ = [
    "CircularContact",
    "FingertipContact",
    "HandPoseEstimate",
    "HapticTrackInit",
    "ServoTipForce",
    "TipStiffnessFit",
    "TouchOdometryState",
    "TwistEstimate",
    "chi2_interval",
    "estimate_circular_contact",
    "estimate_fingertip_contact",
    "estimate_object_pose",
    "estimate_servo_tip_force",
    "estimate_servo_tip_forces",
    "fit_tip_stiffness",
    "fuse_gaussians",
    "fuse_hand_estimates",
    "init_haptic_track",
    "initial_touch_odometry",
    "nees",
    "object_orientation_from_tangent",
    "solve_object_twist",
    "track_object_pose",
    "tracking_jacobian",
    "update_touch_odometry",
]
