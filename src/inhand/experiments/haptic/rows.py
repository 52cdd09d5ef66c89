"""The rows a haptic trial records per tick: the tracker's estimate, and Truth beside it."""

from __future__ import annotations

import numpy as np

from inhand.estimation.haptic_tracker import HapticReadings, HapticTrackerState
from inhand.estimation.haptic_tracking import HandPoseEstimate
from inhand.sensors.readings import Wrench
from inhand.sim.truth import Truth

from .world import HAND_KEYS, truth_object_pose

__all__ = ["estimate_row", "truth_row"]


def _estimate_columns(row: dict[str, object], key: str, e: HandPoseEstimate, t: float) -> None:
    row[f"{key}_valid"] = e.valid
    row[f"{key}_est"] = e.pose
    row[f"{key}_cov"] = e.cov
    row[f"{key}_est_t"] = t


def estimate_row(state: HapticTrackerState, readings: HapticReadings) -> dict[str, object]:
    """The tick's estimate (``state.estimate``) and the wrenches it read, as a row.

    Keys: ``t``; per hand ``{hand}_pose`` (from the encoders), ``{hand}_f_H``, ``{hand}_tau_H``,
    ``{hand}_wrench_t`` (its state time), ``{hand}_theta_haptic`` (Eq. 6) and, once tracking,
    ``{hand}_valid``, ``{hand}_est``, ``{hand}_cov``, ``{hand}_est_t``; the same for ``fused``;
    and ``start_pose``, ``start_t``, ``start_cov`` (the start measurement) once tracking.
    """
    est = state.estimate
    if est is None:
        return {}
    row: dict[str, object] = {"t": est.t}
    for i, key in enumerate(HAND_KEYS):
        row[f"{key}_pose"] = np.array(est.X_WH[i])
        w = readings.wrenches[i]
        if isinstance(w, Wrench) and w.valid:
            row[f"{key}_f_H"] = np.array(w.force_S[:2], dtype=float)
            row[f"{key}_tau_H"] = float(w.torque_S[2])
            row[f"{key}_wrench_t"] = est.wrench_t[i]
        row[f"{key}_theta_haptic"] = est.theta_haptic[i]
        hand = est.hands[i]
        if hand is not None:
            _estimate_columns(row, key, hand, est.wrench_t[i])
    if est.fused is not None:
        _estimate_columns(row, "fused", est.fused, est.wrench_t[0])
    if state.tracking and state.start is not None:
        row["start_pose"] = state.start.pose
        row["start_t"] = state.start.t
        row["start_cov"] = state.start.cov
    return row


def truth_row(truth: Truth, state_lag_s: float) -> dict[str, object]:
    """Truth for the metrics: the object pose with the state time it describes (its stamp less
    ``state_lag_s``), and per hand contact and slip speed."""
    row: dict[str, object] = {
        "truth_pose": truth_object_pose(truth),
        "truth_t": float(truth.t) - state_lag_s,
    }
    for key in HAND_KEYS:
        row[f"{key}_contact_truth"] = bool(truth.finger_in_contact[key])
        row[f"{key}_slip_speed_m_s"] = float(truth.finger_slip_speed[key])
    return row
