"""Metrics of a reorientation trial, from the recorder's rows (truth and controller telemetry)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inhand.spatial.rotations import swing_twist

__all__ = [
    "SUCCESS_BAND",
    "SUCCESS_OFF_AXIS_DEG",
    "ReorientMetrics",
    "rotation_about_axis",
    "success",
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
    """The figures of one trial (units in the names)."""

    commanded_angle_deg: float
    achieved_angle_deg: float
    off_axis_deg: float
    dropped: bool
    force_rms_error_n: float
    estimated_angle_deg: float
    rotation_rate_deg_s: float
    peak_force_n: float
    max_slip_mm: float
    sim_time_s: float
    wall_time_s: float
    rotation_time_s: float
    controller_status: str
    achieved_fraction: float
    success: bool


def force_rms_error(forces_n: FloatArray, f_desired_n: float) -> float:
    """RMS over fingers of each finger's RMS force error about f_d; forces (ticks, fingers)."""
    if forces_n.size == 0:
        return float("nan")
    per_finger = np.sqrt(np.nanmean((forces_n - f_desired_n) ** 2, axis=0))
    return float(np.sqrt(np.mean(per_finger**2)))


def success(commanded_deg: float, achieved_deg: float, off_axis_deg: float, dropped: bool) -> bool:
    """The suite's success criterion (see SUCCESS_BAND, SUCCESS_OFF_AXIS_DEG)."""
    frac = achieved_deg / commanded_deg
    lo, hi = SUCCESS_BAND
    return bool(lo <= frac <= hi and off_axis_deg <= SUCCESS_OFF_AXIS_DEG and not dropped)
