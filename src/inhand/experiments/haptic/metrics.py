"""Metrics of the haptic trials: RMS pose errors and NEES consistency against Truth."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from inhand.estimation.gaussian_fusion import chi2_interval, nees
from inhand.spatial.se2 import wrap_angle

__all__ = [
    "DUAL_MEANINGS",
    "ROLLING_MEANINGS",
    "interpolate_poses",
    "orientation_metrics",
    "pose_errors",
    "tracking_metrics",
]

ROLLING_MEANINGS: Mapping[str, str] = MappingProxyType(
    {
        "orientation_rms_error_deg": "orientation from hand 1's wrench against truth (judged)",
        "orientation_max_error_deg": "the largest such error",
        "n_samples": "samples in contact that were scored",
        "rolled_range_deg": "how far the object rolled on the hand",
        "contact_time_s": "time the object touched the hand",
        "sim_time_s": "simulated time of the trial",
    }
)
"""What a haptic-rolling metric means."""

DUAL_MEANINGS: Mapping[str, str] = MappingProxyType(
    {
        "position_rms_error_mm": "position estimate against truth from t0, RMS (judged: fused)",
        "position_max_error_mm": "the largest such error",
        "orientation_rms_error_deg": "orientation estimate against truth, RMS (judged: fused)",
        "orientation_max_error_deg": "the largest such error",
        "nees_in_interval_fraction": "share of samples whose NEES is in its 95 % interval",
        "nees_below_upper_fraction": "share below the interval's top (not overconfident)",
        "nees_median": "median NEES (about 2.4 when consistent, 3 dof)",
        "valid_fraction": "share of samples with a valid estimate",
        "n_samples": "samples scored (one per estimate update)",
        "nees_given_start_in_interval_fraction": "the same, start error taken out (judged: fused)",
        "nees_given_start_median": "median NEES of the tracking part alone",
        "start.position_error_mm": "the motion-capture start pose's error",
        "start.heading_error_deg": "the motion-capture start pose's error",
        "start.nees": "the start error's NEES (one draw per trial)",
        "object_motion.x_range_mm": "how far the object truly moved, from t0",
        "object_motion.y_range_mm": "how far the object truly moved, from t0",
        "object_motion.theta_range_deg": "how far the object truly turned, from t0",
        "max_slip_speed_mm_s": "fastest true sliding of a hand on the object, from t0",
        "sim_time_s": "simulated time of the trial",
    }
)
"""What a haptic-dual metric means: inner names for the per-hand and fused estimates, ``group.name``
for the other groups."""

FloatArray = NDArray[np.float64]


def pose_errors(est: FloatArray, truth: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Per sample, position error norm (m) and wrapped orientation error (rad) of est - truth."""
    est, truth = np.atleast_2d(est), np.atleast_2d(truth)
    pos = np.linalg.norm(est[:, :2] - truth[:, :2], axis=1)
    ang = np.asarray(wrap_angle(est[:, 2] - truth[:, 2]))
    return pos, ang


def _rms(x: FloatArray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else float("nan")


def orientation_metrics(theta_est: FloatArray, theta_truth: FloatArray) -> dict[str, float]:
    """RMS and max orientation error (deg) over the given samples."""
    err = np.degrees(np.asarray(wrap_angle(np.asarray(theta_est) - np.asarray(theta_truth))))
    return {
        "orientation_rms_error_deg": _rms(err),
        "orientation_max_error_deg": float(np.max(np.abs(err))) if err.size else float("nan"),
        "n_samples": int(err.size),
    }


def tracking_metrics(
    est: FloatArray, cov: FloatArray, valid: NDArray[np.bool_], truth: FloatArray
) -> dict[str, float]:
    """Errors and NEES of pose estimates (n, 3) with covariances (n, 3, 3) against truth (n, 3).

    ``nees_in_interval_fraction``: fraction of the valid samples whose 3-dof NEES lies inside
    the two-sided 95 % chi-square interval; ``nees_below_upper_fraction`` the fraction below its
    upper end only; ``valid_fraction`` the fraction of samples with a valid estimate.
    """
    n = len(valid)
    ok = np.asarray(valid, dtype=bool)
    e, S, tr = est[ok], cov[ok], truth[ok]
    pos, ang = pose_errors(e, tr) if ok.any() else (np.zeros(0), np.zeros(0))
    lo, hi = chi2_interval(3, 0.95)
    values = []
    for k in range(len(e)):
        err = np.array([*(e[k, :2] - tr[k, :2]), ang[k]])
        try:
            values.append(nees(err, S[k]))
        except Exception:  # a singular covariance: NEES undefined, counted outside
            values.append(float("inf"))
    v = np.asarray(values)
    return {
        "position_rms_error_mm": _rms(pos) * 1e3,
        "position_max_error_mm": float(np.max(pos)) * 1e3 if pos.size else float("nan"),
        "orientation_rms_error_deg": float(np.degrees(_rms(ang))),
        "orientation_max_error_deg": float(np.degrees(np.max(np.abs(ang))))
        if ang.size
        else float("nan"),
        "nees_in_interval_fraction": float(np.mean((v >= lo) & (v <= hi))) if v.size else 0.0,
        "nees_below_upper_fraction": float(np.mean(v <= hi)) if v.size else 0.0,
        "nees_median": float(np.median(v)) if v.size else float("nan"),
        "valid_fraction": float(ok.mean()) if n else 0.0,
        "n_samples": int(ok.sum()),
    }


def interpolate_poses(t_rows: FloatArray, poses: FloatArray, t_query: FloatArray) -> FloatArray:
    """Poses [x, y, theta] (n, 3) at times t_rows, linearly interpolated at t_query (m,).

    The angle is unwrapped before and wrapped to (-pi, pi] after; queries outside the rows are
    clamped to the first / last row.
    """
    P = np.array(poses, dtype=float, ndmin=2)
    th = np.unwrap(P[:, 2])
    out = np.column_stack(
        [np.interp(t_query, t_rows, P[:, j]) for j in range(2)] + [np.interp(t_query, t_rows, th)]
    )
    out[:, 2] = wrap_angle(out[:, 2])
    return out
