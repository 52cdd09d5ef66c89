"""Estimation: readings -> estimates, pure; stateful ones are update(state, ...) -> state."""

from __future__ import annotations

from inhand.estimation.fingertip_contact import FingertipContact, estimate_fingertip_contact
from inhand.estimation.touch_odometry import (
    TouchOdometryState,
    TwistEstimate,
    initial_touch_odometry,
    solve_object_twist,
    update_touch_odometry,
)

__all__ = [
    "FingertipContact",
    "TouchOdometryState",
    "TwistEstimate",
    "estimate_fingertip_contact",
    "initial_touch_odometry",
    "solve_object_twist",
    "update_touch_odometry",
]
