"""The rolling contact model's own error in a recorded ``dual`` trial, measured against Truth.

This is how ``slip_std_m``, ``normal_std_m`` and ``floor_angle_std_deg`` of
:class:`~.config.EstimatorConfig` were measured (on a calibration motion other than the default).
It reads Truth, so it is a metric, never part of the tracker.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from inhand.errors import ConfigError
from inhand.estimation.haptic_tracking import HapticTrackInit, track_object_pose
from inhand.sim.recorder import Recorder
from inhand.spatial.se2 import wrap_angle

from .config import HapticConfig
from .metrics import interpolate_poses
from .world import HAND_KEYS

__all__ = ["contact_model_residuals"]

FloatArray = NDArray[np.float64]

#: Angle from the object's x axis to the contact normal direction, per hand (hand 1 touches the
#: side at -x, so its rim contact faces +x of the object; hand 2 the side at +x).
_CONTACT_NORMAL_OFFSET_RAD = (0.0, math.pi)


def _true_contact_errors(
    r0: float, a: FloatArray, X_T: FloatArray, X_H: FloatArray
) -> tuple[list[float], list[float]]:
    """Algorithm 1 on the true contact angles a from the first sample: its position error
    along the object side (tangent) and across it (normal), per sample, m."""
    init = HapticTrackInit(alpha_h0_rad=float(a[0]), X_W3_0=X_T[0], X_WH_0=X_H[0])
    tang, norm = [], []
    for k in range(len(a)):
        push = -np.array([math.cos(a[k]), math.sin(a[k])])  # pure normal force: alpha* = a
        pose = track_object_pose(init, X_H[k], push, 0.0, r0)
        e = pose[:2] - X_T[k, :2]
        th = X_T[k, 2]
        norm.append(math.cos(th) * e[0] + math.sin(th) * e[1])
        tang.append(-math.sin(th) * e[0] + math.cos(th) * e[1])
    return tang, norm


def _start_heading_error(rec: Recorder) -> float:
    """The start pose measurement's heading error against Truth at its time, rad."""
    start, start_t = rec.column("start_pose"), rec.column("start_t")
    k = int(np.flatnonzero(np.isfinite(start_t))[0])
    X_T = interpolate_poses(rec.column("truth_t"), rec.column("truth_pose"), start_t[k : k + 1])
    return float(wrap_angle(start[k, 2] - X_T[0, 2]))


def _hand_residuals(config: HapticConfig, rec: Recorder, i: int) -> dict[str, float]:
    key = HAND_KEYS[i]
    truth, truth_t = rec.column("truth_pose"), rec.column("truth_t")
    est_t = rec.column(f"{key}_est_t")
    rows = np.flatnonzero(np.isfinite(est_t) & (rec.column(f"{key}_valid") > 0))
    te = est_t[rows]
    X_T = interpolate_poses(truth_t, truth, te)
    X_H = interpolate_poses(rec.column("t"), rec.column(f"{key}_pose"), te)
    a = np.asarray(wrap_angle(X_T[:, 2] + _CONTACT_NORMAL_OFFSET_RAD[i] - X_H[:, 2]))
    tang, norm = _true_contact_errors(config.scene.robot.hand_radius_m, a, X_T, X_H)
    # the tracker's orientation error beyond its predicted variance, both without the start
    # pose's part (its error passes unchanged into the orientation, its variance likewise) and
    # without the angle floor; the run above is exact in orientation
    est, cov = rec.column(f"{key}_est")[rows], rec.column(f"{key}_cov")[rows]
    e_th = np.asarray(wrap_angle(est[:, 2] - X_T[:, 2])) - _start_heading_error(rec)
    start_var = float(rec.column("start_cov")[rows[0], 2, 2])
    floor_var = math.radians(config.estimator.floor_angle_std_deg) ** 2
    excess = float(np.mean(e_th**2) - np.mean(cov[:, 2, 2] - start_var - floor_var))
    return {
        "tangent": float(np.sqrt(np.mean(np.square(tang)))),
        "normal": float(np.sqrt(np.mean(np.square(norm)))),
        "orientation": math.degrees(math.sqrt(max(excess, 0.0))),
        "excess_var": excess,
    }


def contact_model_residuals(config: HapticConfig, rec: Recorder) -> dict[str, float]:
    """The contact model error of a recorded ``dual`` trial, measured against Truth.

    Per hand, Algorithm 1 is run on the **true** contact angles (from Truth: the rim point
    facing the object side, ``theta_3 + offset - theta_H``), with the same hand poses and the
    true initial pose, so the wrench noise and the start pose error are absent and what is left
    is the rolling model's error (creep, penetration, encoder quantisation). Its position part
    is split along the contact tangent (the object side) and normal. The orientation of that run
    is exact by construction, so the orientation's model error is measured as the excess of the
    tracker's orientation error (less its start pose error, which Truth gives) over its
    predicted variance without the angle floor and the start term.

    Returns:
        ``{hand}_tangent_rms_m``, ``{hand}_normal_rms_m``, ``{hand}_orientation_excess_std_deg``
        (0 when the predicted variance is the larger) and its signed variance
        ``{hand}_orientation_excess_var_rad2`` (for pooling over trials) for each hand, and the
        pooled ``tangent_rms_m``, ``normal_rms_m``, ``orientation_excess_std_deg`` (root mean
        square over both hands).

    Raises:
        ConfigError: the trial is not ``dual`` or never tracked.
    """
    if config.mode != "dual" or f"{HAND_KEYS[0]}_est" not in rec:
        raise ConfigError(f"need a recorded dual trial that tracked, got mode {config.mode!r}")
    out: dict[str, float] = {}
    pooled: dict[str, list[float]] = {"tangent": [], "normal": [], "orientation": []}
    for i, key in enumerate(HAND_KEYS):
        v = _hand_residuals(config, rec, i)
        out[f"{key}_tangent_rms_m"] = v["tangent"]
        out[f"{key}_normal_rms_m"] = v["normal"]
        out[f"{key}_orientation_excess_std_deg"] = v["orientation"]
        out[f"{key}_orientation_excess_var_rad2"] = v["excess_var"]
        for name in pooled:
            pooled[name].append(v[name])
    for name in pooled:
        rms = float(np.sqrt(np.mean(np.square(pooled[name]))))
        out["orientation_excess_std_deg" if name == "orientation" else f"{name}_rms_m"] = rms
    return out
