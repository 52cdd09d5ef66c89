"""Metrics of the ``pose-filter`` experiment: per-axis spread of raw and filtered pose errors.

Errors are :func:`~inhand.sensors.fiducial_camera.pose_error_C` against the true tag pose at the
instant each sample was taken, in the camera's optical frame C; the table's units are cm and deg.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np

from inhand.estimation.pose_filter import filtered_pose, initial_pose_filter, update_pose_filter
from inhand.sensors.fiducial_camera import PoseNoiseProfile, pose_error_C
from inhand.sensors.readings import PoseMeasurement

from .pose_config import AXES, PAPER_FILTERED_STD, PAPER_RAW_STD

__all__ = [
    "METRIC_MEANINGS",
    "filtered_errors",
    "profile_table",
    "spread",
    "spread_metrics",
    "to_table_units",
]

METRIC_MEANINGS: Mapping[str, str] = MappingProxyType(
    {
        "detected": "frames in which the tag was found",
        "detection_rate": "share of frames in which the tag was found",
        "expected_white_noise_reduction": "sqrt(window): averaging white noise would give this",
        "raw_std": "per-axis std of raw pose errors, cm and deg (s2 Table I)",
        "filtered_std": "the same after the sliding-window filter",
        "reduction": "raw std over filtered std, per axis (judged)",
    }
)
"""What a pose-filter metric means, shown beside it in the summary."""


def to_table_units(v: np.ndarray) -> dict[str, float]:
    """A 6-vector [m, m, m, rad, rad, rad] per axis in the table's units (cm, deg)."""
    scale = np.array([100.0] * 3 + [math.degrees(1.0)] * 3)
    return {k: float(x) for k, x in zip(AXES, np.asarray(v) * scale, strict=True)}


def spread(errors: np.ndarray) -> dict[str, float]:
    """Per-axis std of (n, 6) errors [m, rad] in the table's units (cm, deg)."""
    s = np.std(errors, axis=0, ddof=1)
    return to_table_units(s)


def filtered_errors(
    readings: list[PoseMeasurement], truths: list[np.ndarray], window: int
) -> tuple[np.ndarray, np.ndarray]:
    """(times, (n, 6) errors) of the sliding-window filter, once its window is full."""
    state = initial_pose_filter(window)
    t_out, e_out = [], []
    truth_by_t = {r.t: X for r, X in zip(readings, truths, strict=True)}
    for r in readings:
        state = update_pose_filter(state, r)
        if len(state.samples) == window:
            f = filtered_pose(state)
            X_true = truth_by_t[state.samples[-1].t]
            t_out.append(state.samples[-1].t)
            e_out.append(pose_error_C(f, X_true))
    return np.asarray(t_out), np.asarray(e_out).reshape(-1, 6)


def profile_table(p: PoseNoiseProfile) -> dict[str, Any]:
    """A fitted noise profile in the table's units."""
    return {
        "std": to_table_units(np.asarray(p.std)),
        "bias": to_table_units(np.asarray(p.bias)),
        "correlation": [list(r) for r in p.correlation],
        "dropout_prob": p.dropout_prob,
        "n_samples": p.n_samples,
    }


def spread_metrics(
    raw: np.ndarray,
    filt: np.ndarray,
    fast: np.ndarray,
    profile: PoseNoiseProfile,
    window: int,
) -> dict[str, Any]:
    """Raw and filtered spread beside s2 Table I, the reduction, the fast sensor's figures."""
    raw_std, filt_std = spread(raw), spread(filt)
    reduction = {k: raw_std[k] / filt_std[k] if filt_std[k] > 0 else math.inf for k in AXES}
    return {
        "raw_std": raw_std,
        "filtered_std": filt_std,
        "paper_raw_std": PAPER_RAW_STD,
        "paper_filtered_std": PAPER_FILTERED_STD,
        "reduction": reduction,
        "expected_white_noise_reduction": math.sqrt(window),
        "raw_over_paper": {k: raw_std[k] / PAPER_RAW_STD[k] for k in AXES},
        "raw_within_3x_of_paper": {
            k: bool(1 / 3 <= raw_std[k] / PAPER_RAW_STD[k] <= 3) for k in AXES
        },
        "raw_mean_error": to_table_units(raw.mean(axis=0)),
        "filtered_mean_error": to_table_units(filt.mean(axis=0)),
        "fast_sensor_profile": profile_table(profile),
        "fast_sensor_std": spread(fast) if len(fast) > 2 else {},
        "fast_sensor_mean_error": to_table_units(fast.mean(axis=0)) if len(fast) else {},
    }
