"""Metrics and criteria of a grasp trial, from the recorder's rows (truth and telemetry)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from inhand.experiments.criteria import Criterion, at_least, at_most, is_true

__all__ = [
    "MAX_MOTION_MM",
    "METRIC_MEANINGS",
    "MIN_FINGERS",
    "GraspMetrics",
    "force_rms_error",
    "grasp_criteria",
]

METRIC_MEANINGS: Mapping[str, str] = MappingProxyType(
    {
        "grasp_settled": "HOLDING before the hand-over let go (no: let go at the time limit)",
        "time_to_hold_s": "from the start until every finger settled (HOLDING)",
        "fingers_touching": "fingertips on the object at the end of the hold (judged)",
        "object_motion_mm": "largest distance from where the hand-over let go (judged)",
        "object_final_motion_mm": "that distance at the end of the hold",
        "object_rotation_deg": "rotation at the end of the hold from the release",
        "force_rms_error_n": "fingertip force RMS about each finger's own target, hold (judged)",
        "peak_force_n": "largest fingertip force of the trial",
        "broken": "the object's crush force was exceeded (judged)",
    }
)
"""What a grasp metric means, shown beside it in the summary."""

FloatArray = NDArray[np.float64]

MAX_MOTION_MM = 10.0
"""The object may move at most this far after the hand-over lets go, mm: the reorient trials'
release bar (``release_max_motion_m``), under one fingertip diameter; a grasp that lets the
object walk further is sliding, not holding."""
MIN_FINGERS = 2
"""Fingertips that must still touch at the end: two opposing ones are the fewest that hold an
object against gravity by friction."""


@dataclass(frozen=True, kw_only=True)
class GraspMetrics:
    """The figures of one grasp trial (units in the names; object motion from simulator truth).

    Attributes:
        grasp_settled: the controller reported HOLDING before the hand-over let go; False: it
            was let go at the grasp time limit with every finger touching.
        time_to_hold_s: simulated time from the start to HOLDING (NaN when it never settled).
        fingers: fingers of the hand.
        fingers_touching: fingertips touching the object at the end of the hold.
        object_motion_mm: largest distance of the object from where it was when the hand-over
            let go, over the hold, in the base frame.
        object_final_motion_mm: that distance at the end of the hold.
        object_rotation_deg: the object's rotation at the end of the hold relative to the
            release, in the base frame.
        force_rms_error_n: per finger, the RMS of (|f| - its target) over the hold (truth
            force, the controller's balanced target); then RMS over fingers.
        peak_force_n: largest fingertip force magnitude of the whole trial.
        broken: the object's crush force was exceeded.
        sim_time_s: simulated time of the whole trial.
        wall_time_s: wall-clock time of the whole trial.
    """

    grasp_settled: bool
    time_to_hold_s: float
    fingers: int
    fingers_touching: int
    object_motion_mm: float
    object_final_motion_mm: float
    object_rotation_deg: float
    force_rms_error_n: float
    peak_force_n: float
    broken: bool
    sim_time_s: float
    wall_time_s: float


def force_rms_error(forces_n: FloatArray, targets_n: FloatArray) -> float:
    """RMS over fingers of each finger's RMS of (force - target); arrays (ticks, fingers)."""
    if forces_n.size == 0:
        return float("nan")
    per_finger = np.sqrt(np.nanmean((forces_n - targets_n) ** 2, axis=0))
    return float(np.sqrt(np.mean(per_finger**2)))


def grasp_criteria(metrics: GraspMetrics | None, force_tolerance_n: float) -> list[Criterion]:
    """Held where it was taken, by at least two fingertips, at the force asked, unbroken.

    ``force_tolerance_n`` is the controller's own settle tolerance
    (``GraspConfig.force_tolerance_n``): a finger further from its target than that has not
    settled, so the RMS over the hold must stay within it.
    """
    m = metrics
    return [
        at_most(
            "object_motion_mm",
            m.object_motion_mm if m else None,
            MAX_MOTION_MM,
            "object held where it was taken after the hand-over let go",
        ),
        at_least(
            "fingers_touching",
            m.fingers_touching if m else None,
            MIN_FINGERS,
            "two opposing fingertips at least still hold it",
        ),
        at_most(
            "force_rms_error_n",
            m.force_rms_error_n if m else None,
            force_tolerance_n,
            "forces about their targets within the controller's settle tolerance",
        ),
        is_true("not_broken", (not m.broken) if m else None, "crush force never exceeded"),
    ]
