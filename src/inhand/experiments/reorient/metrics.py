"""Metrics of a reorientation trial, from the recorder's rows (truth and controller telemetry)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inhand.experiments.criteria import Criterion, at_most, is_true, within
from inhand.spatial.rotations import swing_twist

__all__ = [
    "SUCCESS_BAND",
    "SUCCESS_OFF_AXIS_DEG",
    "ReorientMetrics",
    "goal_missed_reason",
    "rotation_about_axis",
    "success",
    "trial_criteria",
]

FloatArray = NDArray[np.float64]

#: A trial succeeds when it achieves 80-120 % of the commanded angle ...
SUCCESS_BAND = (0.8, 1.2)
#: ... with at most this off-axis rotation, deg, and the object not dropped.
SUCCESS_OFF_AXIS_DEG = 10.0


def rotation_about_axis(
    R_PO_0: FloatArray, R_PO: FloatArray, axis_P: FloatArray
) -> tuple[float, float]:
    """(twist, swing) in deg of the object's rotation since R_PO_0, about the palm-frame axis.

    The rotation since the start, in the palm frame, is R_PO R_PO_0^T; swing-twist splits it
    into the part about u (the achieved angle) and the rest (the off-axis angle).
    """
    twist, swing = swing_twist(R_PO @ R_PO_0.T, axis_P)
    return float(np.degrees(twist)), float(np.degrees(swing))


@dataclass(frozen=True, kw_only=True)
class ReorientMetrics:
    """The figures of one trial (units in the names; angles from simulator truth unless said).

    Attributes:
        commanded_angle_deg: gamma.
        achieved_angle_deg: the object's rotation about u (palm frame) from the start of the
            rotation phase to its end (not after the final hold), the twist of a swing-twist
            split; the success criterion judges this one.
        achieved_angle_end_of_rotation_deg: the same, named for when it is taken.
        achieved_angle_after_hold_deg: the same rotation at the end of the final hold (what
            the hand still holds the object at when the trial ends).
        off_axis_deg: the swing of that split at the end of the rotation: rotation about axes
            other than u (judged by the success criterion).
        off_axis_after_hold_deg: the same at the end of the final hold.
        dropped: fewer than two fingertips touch the object at the end of the final hold, or it
            moved more than 30 mm during that hold.
        broken: one contact's normal force (one hand body's) on the object exceeded its crush
            force at some physics step (fragile objects only).
        force_rms_error_n: per finger, the RMS of (|f| - target) while rotating, where the
            target is that finger's f_d (the balanced target when balancing is on); then RMS
            over fingers.
        force_rms_error_nominal_n: the same about the nominal f_d (s1: 5 N) for every finger.
        estimated_angle_deg: what the controller believed at the end of the rotation: touch
            odometry's twist, fused with the surface-normal cue where that is valid
            (``StoppingConfig.odometry_weight``).
        odometry_angle_deg: touch odometry's own twist at the end of the rotation.
        surface_normal_angle_deg: the second cue at the end of the rotation: how far the
            sensed surface normals turned about u (taxel domes only; NaN where no finger
            senses one, as with three-axis force sensors).
        estimate_flagged: the controller said at the end of the rotation that its estimate is
            not trustworthy: odometry and the surface-normal cue disagreed by more than
            ``StoppingConfig.estimate_tolerance_deg`` (never with three-axis force sensors).
        rotation_rate_deg_s: achieved angle over the rotation phase's duration.
        peak_force_n: largest fingertip force magnitude of the whole trial.
        max_slip_mm: the largest, over fingers, tangential sliding speed between fingertip and
            object integrated over the rotation (sampled at the control rate, so vibration
            inflates it).
        sim_time_s: simulated time of the whole trial.
        wall_time_s: wall-clock time of the whole trial.
        rotation_time_s: simulated time of the rotation phase.
        controller_status: the controller's last status in the rotation phase.
        grasp_settled: the grasp met its settle criterion before the hand-over was released;
            False: it was let go at the grasp time limit with every finger touching
            (``ReorientExperimentConfig.release_at_time_limit``) and held.
        achieved_fraction: achieved / commanded.
        success: 80-120 % of gamma, off-axis <= 10 deg, not dropped, not broken (the suite's
            criterion).
    """

    commanded_angle_deg: float
    achieved_angle_deg: float
    achieved_angle_end_of_rotation_deg: float
    achieved_angle_after_hold_deg: float
    off_axis_deg: float
    off_axis_after_hold_deg: float
    dropped: bool
    broken: bool
    force_rms_error_n: float
    force_rms_error_nominal_n: float
    estimated_angle_deg: float
    odometry_angle_deg: float
    surface_normal_angle_deg: float
    estimate_flagged: bool
    rotation_rate_deg_s: float
    peak_force_n: float
    max_slip_mm: float
    sim_time_s: float
    wall_time_s: float
    rotation_time_s: float
    controller_status: str
    grasp_settled: bool
    achieved_fraction: float
    success: bool


def force_rms_error(forces_n: FloatArray, f_desired_n: FloatArray | float) -> float:
    """RMS over fingers of each finger's RMS force error about its f_d; forces (ticks, fingers).

    ``f_desired_n`` is one nominal force or, with balanced targets, each tick's per-finger
    target (ticks, fingers).
    """
    if forces_n.size == 0:
        return float("nan")
    per_finger = np.sqrt(np.nanmean((forces_n - f_desired_n) ** 2, axis=0))
    return float(np.sqrt(np.mean(per_finger**2)))


def success(
    commanded_deg: float,
    achieved_deg: float,
    off_axis_deg: float,
    dropped: bool,
    broken: bool = False,
) -> bool:
    """The suite's success criterion (see SUCCESS_BAND, SUCCESS_OFF_AXIS_DEG)."""
    frac = achieved_deg / commanded_deg
    lo, hi = SUCCESS_BAND
    ok = lo <= frac <= hi and off_axis_deg <= SUCCESS_OFF_AXIS_DEG
    return bool(ok and not dropped and not broken)


def goal_missed_reason(metrics: ReorientMetrics) -> str:
    """Why a trial that ran to its end missed :func:`success`: each broken limit, then the
    limits it kept in parentheses (e.g. "goal missed: off-axis 13.4 deg > 10 deg (achieved 35.8
    of 35 deg, within 80-120 %)")."""
    m = metrics
    lo, hi = SUCCESS_BAND
    band = f"{lo * 100:.0f}-{hi * 100:.0f} %"
    achieved = f"achieved {m.achieved_angle_deg:.1f} of {m.commanded_angle_deg:g} deg"
    frac = m.achieved_angle_deg / m.commanded_angle_deg
    broken: list[str] = []
    kept: list[str] = []
    if lo <= frac <= hi:
        kept.append(f"{achieved}, within {band}")
    else:
        broken.append(f"{achieved} = {frac * 100:.0f} %, outside {band}")
    off = f"off-axis {m.off_axis_deg:.1f} deg"
    if m.off_axis_deg <= SUCCESS_OFF_AXIS_DEG:
        kept.append(f"{off} <= {SUCCESS_OFF_AXIS_DEG:g} deg")
    else:
        broken.append(f"{off} > {SUCCESS_OFF_AXIS_DEG:g} deg")
    if m.dropped:
        broken.append("dropped in the final hold: under two fingertips on it or moved > 30 mm")
    if m.broken:
        broken.append("crushed: a contact exceeded the object's crush force")
    reason = f"goal missed: {'; '.join(broken)}"
    return f"{reason} ({', '.join(kept)})" if kept else reason


def trial_criteria(metrics: ReorientMetrics | None) -> list[Criterion]:
    """A trial's success as criteria (:func:`success`): each part judged on its own."""
    lo, hi = SUCCESS_BAND
    m = metrics
    return [
        within(
            "achieved_fraction",
            m.achieved_fraction if m else None,
            lo,
            hi,
            "80-120 % of the commanded angle",
        ),
        at_most(
            "off_axis_deg",
            m.off_axis_deg if m else None,
            SUCCESS_OFF_AXIS_DEG,
            "rotation about other axes",
        ),
        is_true("not_dropped", (not m.dropped) if m else None, "object still held"),
        is_true("not_broken", (not m.broken) if m else None, "crush force never exceeded"),
    ]
