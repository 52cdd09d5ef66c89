"""How long a reorientation trial is expected to take, in simulated seconds, from its config
alone: the progress bar's total (the time limits are only its upper bound).

The grasp closes each fingertip from the opening at the approach speed and then settles; the
rotation follows the s1 controller's step rule (:class:`~inhand.control.reorient_config.
RotationSpeedConfig`: the start ramp, with touch feedback the ramp-down near the goal and its
floor, the stop within ``done_tolerance_deg``) tick by tick, as if the object turned exactly as
commanded; the release settling and the final hold are fixed. Measured on cube_50 (seed 0)
over the paper's cases (x 35 deg, y 15, z 50), 10 deg about x and -20 deg about (1, 1, 0), in
both feedback modes, real trials took 0.86 to 1.14 times the estimate (the default demo: 17.1 s
against 15.1 s): the object lags or leads the command, and a grasp closes short of the whole
opening.
"""

from __future__ import annotations

import math

from inhand.control.circular_reorientation import FeedbackMode

from .config import ReorientExperimentConfig

__all__ = ["grasp_time_estimate_s", "rotation_time_estimate_s", "trial_time_estimate_s"]

_RAMP_DOWN_SHARE = 2.0 / 3.0
"""The slow zone is at most this share of the task's angle (as in the s1 controller)."""


def grasp_time_estimate_s(config: ReorientExperimentConfig) -> float:
    """The grasp: every fingertip closing across the whole opening at the approach speed, then
    the settle time (at most the grasp's time limit), s."""
    opening = config.world.opening_m or 0.0
    closing = opening / config.grasp.approach_speed_m_s + config.grasp.settle_time_s
    return min(closing, config.handover.grasp_time_limit_s)


def rotation_time_estimate_s(config: ReorientExperimentConfig) -> float:
    """The rotation phase if the object turned as commanded (at most its time limit), s."""
    ctrl = config.controller
    speed, dt = ctrl.speed, ctrl.control_dt
    goal = math.radians(abs(config.angle_deg))
    full = math.radians(speed.step_deg)
    touch = ctrl.feedback is FeedbackMode.TOUCH
    tolerance = math.radians(ctrl.stopping.done_tolerance_deg) if touch else 1e-12
    zone = min(math.radians(speed.ramp_down_deg), _RAMP_DOWN_SHARE * goal) if touch else 0.0
    limit_ticks = math.ceil(config.time_limit_s / dt)
    turned, ticks = 0.0, 0
    while goal - turned > tolerance and ticks < limit_ticks:
        step = full * (min(1.0, ticks * dt / speed.ramp_s) if speed.ramp_s > 0 else 1.0)
        remaining = goal - turned
        if zone > 0:
            step *= min(1.0, max(remaining / zone, speed.ramp_down_floor))
        turned += min(step, remaining)
        ticks += 1
    return ticks * dt


def trial_time_estimate_s(config: ReorientExperimentConfig) -> float:
    """Grasp, release settling, rotation and final hold, s."""
    hand = config.handover
    return (
        grasp_time_estimate_s(config)
        + hand.release_settle_s
        + rotation_time_estimate_s(config)
        + hand.final_hold_s
    )
