"""Parameters of the s1 controller (:mod:`inhand.control.circular_reorientation`), by concern.

:class:`ReorientConfig` holds the force keeping, the orientation loop and the IK settings, with
the rotation speed (:class:`RotationSpeedConfig`) and the stopping rules (:class:`StoppingConfig`)
nested. Where a default departs from s1 and why: docs/reorient.md.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from inhand.checks import check_fields, check_int
from inhand.control.grasp_keeping import ForceKeepingConfig
from inhand.errors import ConfigError

__all__ = [
    "FeedbackMode",
    "PushDirection",
    "ReorientConfig",
    "RotationSpeedConfig",
    "StoppingConfig",
]


class FeedbackMode(enum.Enum):
    """What closes the loop on the object's orientation."""

    NONE = "none"
    """The paper's method: open loop, stop at the commanded angle."""
    TOUCH = "touch"
    """Touch odometry: stop at the estimated angle, steer out the off-axis swing."""


class PushDirection(enum.Enum):
    """Along which axis the force law moves the commanded fingertip point."""

    CONTACT_NORMAL = "contact_normal"
    """z_c from this tick's force direction (s1 Sec. II.B literally)."""
    FINGERTIP_FRAME = "fingertip_frame"
    """z_f of the commanded fingertip frame {F}, fixed on the sensor at the initial contact."""
    CARRIED_NORMAL = "carried_normal"
    """The contact normal at the start, rotated by the rotation commanded since: the normal of
    the object's surface under the finger if the object turns as commanded. Unlike z_f it does
    not depend on the fingertip orientation a 4-DOF finger cannot follow, and unlike z_c it is
    not tilted by friction."""


@dataclass(frozen=True, kw_only=True)
class RotationSpeedConfig:
    """The rotation step theta per tick and its ramps.

    Attributes:
        step_deg: the full rotation step theta per tick, deg (s1 Sec. III: 0.005 deg; the
            default is 10x larger).
        ramp_s: the step grows linearly from 0 to ``step_deg`` over this time from the start of
            the rotation, s (0: the full step from the first tick, as in s1).
        ramp_down_deg: TOUCH only: within this estimated angle of the goal (at most two thirds
            of the task's angle) the step shrinks linearly with the estimated rotation still to
            go, deg (0: the full step to the end). NONE keeps the paper's constant theta.
        ramp_down_floor: the ramp-down never shrinks the step below this fraction of
            ``step_deg``, in (0, 1].
    """

    step_deg: float = 0.05
    ramp_s: float = 2.0
    ramp_down_deg: float = 10.0
    ramp_down_floor: float = 0.1

    def __post_init__(self) -> None:
        check_fields(self, positive=("step_deg",), non_negative=("ramp_s", "ramp_down_deg"))
        if not 0 < self.ramp_down_floor <= 1:
            raise ConfigError(
                f"RotationSpeedConfig.ramp_down_floor must be in (0, 1], got "
                f"{self.ramp_down_floor!r}"
            )


@dataclass(frozen=True, kw_only=True)
class StoppingConfig:
    """When the rotation ends, and with which status.

    Attributes:
        command_bound: TOUCH only: also DONE when the commanded rotation reaches this multiple
            of gamma, >= 1 (None: no bound; beyond the paper).
        done_tolerance_deg: TOUCH only: DONE when the estimated rotation still to go is within
            this angle, deg.
        reach_patience_ticks: consecutive ticks in which some finger cannot reach its target
            before REACH_LIMIT.
        contact_patience_ticks: consecutive ticks with some finger out of contact before
            LOST_CONTACT.
        slip_alarm_m_s: TOUCH only: SLIPPING when the filtered odometry residual (RMS
            contact-velocity misfit) exceeds this, m/s.
        slip_window_s: time constant of the residual's first-order low-pass filter, s; the
            alarm is armed only after this long.
        estimate_tolerance_deg: the estimate is flagged (telemetry ``estimate_flagged``)
            while touch odometry and the surface-normal cue
            (:mod:`~inhand.estimation.surface_normal_cue`, taxel domes only) disagree by more
            than this, deg (5: the tolerance the suite's bar allows the estimate, issue 12),
            and while the cue, valid earlier in the rotation, is not (nothing checks it).
        odometry_weight: TOUCH only, while the surface-normal cue is valid: the weight of
            touch odometry's twist about the task axis in the fused twist the loop steers and
            stops by, w theta_odometry + (1 - w) theta_cue, in [0, 1] (1: odometry alone, the
            cue only flags). From the two cues' errors on the tuning suite (seed 0, taxel domes:
            RMS 1.95 and 5.13 deg at the end; the fused one's least, 1.77, near 0.75).
        cue_command_bound: TOUCH only, while the cue is valid: the command bound in place of
            ``command_bound`` (the fused twist, not the command, should end the rotation; None:
            ``command_bound``).
    """

    command_bound: float | None = 1.0
    done_tolerance_deg: float = 0.5
    reach_patience_ticks: int = 25
    contact_patience_ticks: int = 50
    slip_alarm_m_s: float = 0.004
    slip_window_s: float = 0.5
    estimate_tolerance_deg: float = 5.0
    odometry_weight: float = 0.75
    cue_command_bound: float | None = 1.3

    def __post_init__(self) -> None:
        if not 0.0 <= self.odometry_weight <= 1.0:
            raise ConfigError(
                f"StoppingConfig.odometry_weight must be in [0, 1], got {self.odometry_weight!r}"
            )
        check_fields(
            self,
            positive=(
                "done_tolerance_deg",
                "slip_alarm_m_s",
                "slip_window_s",
                "estimate_tolerance_deg",
            ),
        )
        for name in ("command_bound", "cue_command_bound"):
            bound = getattr(self, name)
            if bound is not None and not (np.isfinite(bound) and bound >= 1.0):
                raise ConfigError(f"StoppingConfig.{name} must be None or >= 1, got {bound!r}")
        for name in ("reach_patience_ticks", "contact_patience_ticks"):
            check_int(self, name, minimum=1)


def _rotation_keeping() -> ForceKeepingConfig:
    return ForceKeepingConfig(loop_gain=0.01)


@dataclass(frozen=True, kw_only=True)
class ReorientConfig:
    """Parameters of the s1 controller.

    Attributes:
        keeping: the force law, balanced targets and centroid hold (:class:`ForceKeepingConfig`;
            loop gain 0.01 while rotating, against the grasp's 0.05).
        speed: the rotation step and its ramps (:class:`RotationSpeedConfig`).
        stopping: when the rotation ends (:class:`StoppingConfig`).
        feedback: what closes the loop on the object's orientation.
        push: the axis of the force adjustment (see :class:`PushDirection`).
        rolling_compensation: move each dome centre so its contact rolls without sliding when
            the finger cannot turn its tip as the object turns (beyond the paper); False: rotate
            {F} rigidly as s1 Sec. II.C states.
        min_contact_force_n: a fingertip force below this is no contact, N.
        orientation_weight: kappa in [0, 1]: the IK is asked to turn the distal link by
            kappa x theta with each step (1: the paper's full T_wf' in position and orientation,
            s1 Sec. II.D; 0: position only). The thumb is always position only (s1 Sec. III).
        max_joint_step_rad: when a step would move any joint target by more than this, theta
            is scaled down for that tick, rad (beyond the paper).
        control_dt: control period, s (the odometry differentiates encoders over it).
    """

    keeping: ForceKeepingConfig = field(default_factory=_rotation_keeping)
    speed: RotationSpeedConfig = field(default_factory=RotationSpeedConfig)
    stopping: StoppingConfig = field(default_factory=StoppingConfig)
    feedback: FeedbackMode = FeedbackMode.TOUCH
    push: PushDirection = PushDirection.CARRIED_NORMAL
    rolling_compensation: bool = True
    min_contact_force_n: float = 0.5
    orientation_weight: float = 0.5
    max_joint_step_rad: float = 0.002
    control_dt: float = 0.01

    def __post_init__(self) -> None:
        for name, kind in (
            ("keeping", ForceKeepingConfig),
            ("speed", RotationSpeedConfig),
            ("stopping", StoppingConfig),
            ("feedback", FeedbackMode),
            ("push", PushDirection),
        ):
            value = getattr(self, name)
            if not isinstance(value, kind):
                raise ConfigError(f"ReorientConfig.{name} must be a {kind.__name__}, got {value!r}")
        check_fields(
            self,
            positive=("min_contact_force_n", "max_joint_step_rad", "control_dt"),
            finite=("orientation_weight",),
        )
        if not 0.0 <= self.orientation_weight <= 1.0:
            raise ConfigError(
                f"ReorientConfig.orientation_weight must be in [0, 1], got "
                f"{self.orientation_weight!r}"
            )
