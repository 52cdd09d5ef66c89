"""A haptic trial's metrics and criteria from its recorded rows (estimates beside Truth).

Each estimate is compared with Truth interpolated at the state time the estimate describes (its
wrench's; see :mod:`inhand.estimation.haptic_tracker`), Truth rows being stamped with their own
state time (``truth_t``).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from inhand.experiments.criteria import Criterion, at_least, at_most
from inhand.sim.recorder import Recorder
from inhand.spatial.se2 import wrap_angle

from .config import HapticConfig
from .metrics import interpolate_poses, orientation_metrics, tracking_metrics
from .world import HAND_KEYS

FloatArray = NDArray[np.float64]

__all__ = [
    "DUAL_NEES_FRACTION_BAR",
    "DUAL_ORIENTATION_BAR_DEG",
    "DUAL_POSITION_BAR_MM",
    "ROLLING_ORIENTATION_BAR_DEG",
    "compute_metrics",
    "trial_criteria",
]

DUAL_POSITION_BAR_MM = 1.0
"""haptic-dual: fused position RMS bar, mm (issue 4)."""
DUAL_ORIENTATION_BAR_DEG = 0.5
"""haptic-dual: fused orientation RMS bar, deg (issue 4)."""
DUAL_NEES_FRACTION_BAR = 0.9
"""haptic-dual: fraction of the tracking part's samples with NEES in its 95 % interval (issue 4)."""
ROLLING_ORIENTATION_BAR_DEG = 0.5
"""haptic-rolling: Eq. 6 orientation RMS bar, deg."""


def _windows(config: HapticConfig, t: NDArray[np.float64]) -> dict[str, NDArray[np.bool_]]:
    """Sample masks: before the slip (all, when none) and after it."""
    slip = config.disturbance.slip_at_s
    if slip is None:
        return {"": np.ones_like(t, dtype=bool)}
    return {"": t < slip, "_after_slip": t >= slip}


def _rolling_metrics(config: HapticConfig, rec: Recorder) -> dict[str, object]:
    """Hand 1's Eq. 6 orientation against Truth over the contact phase."""
    t, truth = rec.column("t"), rec.column("truth_pose")
    key = HAND_KEYS[0]
    th = rec.column(f"{key}_theta_haptic")
    contact = (rec.column(f"{key}_contact_truth") > 0) & np.isfinite(th)
    ref = truth[:, 2].copy()
    if f"{key}_wrench_t" in rec:
        w_t = rec.column(f"{key}_wrench_t")
        ok = np.isfinite(w_t)
        ref[ok] = interpolate_poses(rec.column("truth_t"), truth, w_t[ok])[:, 2]
    out: dict[str, object] = {}
    for suffix, win in _windows(config, t).items():
        m = orientation_metrics(th[contact & win], ref[contact & win])
        out.update({f"{k}{suffix}": v for k, v in m.items()})
    rel = np.degrees(np.asarray(wrap_angle(truth[:, 2] - rec.column(f"{key}_pose")[:, 2])))
    rel = rel[contact]
    out["rolled_range_deg"] = float(np.ptp(rel)) if rel.size else 0.0
    out["contact_time_s"] = float(contact.sum() * config.control_dt)
    return out


def _start_error(rec: Recorder) -> tuple[FloatArray, FloatArray, FloatArray] | None:
    """The start pose measurement, its error against Truth at its time and its covariance."""
    if "start_t" not in rec:
        return None
    start_t = rec.column("start_t")
    k = int(np.flatnonzero(np.isfinite(start_t))[0])
    start = rec.column("start_pose")[k]
    X_T = interpolate_poses(rec.column("truth_t"), rec.column("truth_pose"), start_t[k : k + 1])
    e0 = start - X_T[0]
    e0[2] = float(wrap_angle(e0[2]))
    return start, e0, rec.column("start_cov")[k]


def _start_metrics(rec: Recorder) -> dict[str, float]:
    """The start pose measurement's error against Truth and its 3-dof NEES."""
    found = _start_error(rec)
    if found is None:
        return {}
    _, e0, S0 = found
    regular = np.linalg.eigvalsh(S0)[0] > 1e-12 * max(float(np.max(np.abs(S0))), 1e-300)
    return {
        "position_error_mm": float(np.hypot(e0[0], e0[1]) * 1e3),
        "heading_error_deg": float(np.degrees(e0[2])),
        "nees": float(e0 @ np.linalg.solve(S0, e0)) if regular else float("nan"),
    }


def _given_start(
    rec: Recorder, est: FloatArray, cov: FloatArray
) -> tuple[FloatArray, FloatArray] | None:
    """The estimates less their start pose error (``B e0``, B = diag(R(theta - theta_0), 1)),
    with their covariance less the start term ``B Sigma_0 B^T``: the tracker's own part."""
    found = _start_error(rec)
    if found is None:
        return None
    start, e0, S0 = found
    rot = est[:, 2] - start[2]
    B = np.zeros((len(est), 3, 3))
    B[:, 0, 0], B[:, 0, 1], B[:, 1, 0], B[:, 1, 1] = (
        np.cos(rot),
        -np.sin(rot),
        np.sin(rot),
        np.cos(rot),
    )
    B[:, 2, 2] = 1.0
    shifted = est - B @ e0
    shifted[:, 2] = wrap_angle(shifted[:, 2])
    return shifted, cov - B @ S0 @ np.transpose(B, (0, 2, 1))


def _estimate_metrics(config: HapticConfig, rec: Recorder, key: str) -> dict[str, object]:
    """One estimate's (a hand's or the fused) errors and NEES from t0, per window; and the NEES
    of its tracking part alone (``nees_given_start_*``: the start pose error and its variance,
    shared by every sample of a trial, taken out; see :func:`_given_start`)."""
    t, truth = rec.column("t"), rec.column("truth_pose")
    tracking = t >= config.t0_s - 1e-9
    est, cov = rec.column(f"{key}_est"), rec.column(f"{key}_cov")
    valid = (rec.column(f"{key}_valid") > 0) & np.all(np.isfinite(est), axis=1)
    est_t = rec.column(f"{key}_est_t")
    ref = truth.copy()
    ok = np.isfinite(est_t)
    ref[ok] = interpolate_poses(rec.column("truth_t"), truth, est_t[ok])
    own = _given_start(rec, est, cov)
    out: dict[str, object] = {}
    for suffix, win in _windows(config, t).items():
        w = tracking & win
        m = tracking_metrics(est[w], cov[w], valid[w], ref[w])
        out.update({f"{k}{suffix}": v for k, v in m.items()})
        if own is not None:
            g = tracking_metrics(own[0][w], own[1][w], valid[w], ref[w])
            for k in ("nees_in_interval_fraction", "nees_median"):
                out[f"{k.replace('nees', 'nees_given_start')}{suffix}"] = g[k]
    return out


def _dual_metrics(config: HapticConfig, rec: Recorder) -> dict[str, object]:
    """Each hand's and the fused estimate's metrics, the object's motion and the slip."""
    out: dict[str, object] = {
        key: _estimate_metrics(config, rec, key)
        for key in (*HAND_KEYS, "fused")
        if f"{key}_est" in rec
    }
    if "start_t" in rec:
        out["start"] = _start_metrics(rec)
    t, truth = rec.column("t"), rec.column("truth_pose")
    tracking = t >= config.t0_s - 1e-9
    if tracking.any():
        p = truth[tracking]
        out["object_motion"] = {
            "x_range_mm": float(np.ptp(p[:, 0]) * 1e3),
            "y_range_mm": float(np.ptp(p[:, 1]) * 1e3),
            "theta_range_deg": float(np.degrees(np.ptp(p[:, 2]))),
        }
    slip = np.column_stack([rec.column(f"{k}_slip_speed_m_s") for k in HAND_KEYS])
    out["max_slip_speed_mm_s"] = float(np.max(slip[tracking]) * 1e3) if tracking.any() else 0.0
    return out


def compute_metrics(config: HapticConfig, rec: Recorder) -> dict[str, object]:
    """The experiment's metrics from the recorded rows (see :mod:`.metrics`)."""
    if len(rec) == 0:
        return {}
    if config.mode == "rolling":
        return _rolling_metrics(config, rec)
    return _dual_metrics(config, rec)


def trial_criteria(config: HapticConfig, m: Mapping[str, object]) -> list[Criterion]:
    """The done criteria of a trial, judged before any slip (metrics without a suffix).

    rolling: hand 1's Eq. 6 orientation RMS. dual: the fused estimate's position and orientation
    RMS against Truth (start error included), and the NEES consistency of its tracking part
    (``nees_given_start_in_interval_fraction``): the start error is one draw per trial, shared by
    every sample, so a per-sample fraction cannot test it; its NEES is the metric ``start.nees``
    (docs/haptic.md, "The NEES criterion").
    """
    if config.mode == "rolling":
        return [
            at_most(
                "orientation_rms_error_deg",
                _number(m.get("orientation_rms_error_deg")),
                ROLLING_ORIENTATION_BAR_DEG,
                "docs/haptic.md (haptic issue): Eq. 6 orientation RMS over the contact phase",
            )
        ]
    fused = m.get("fused")
    f: Mapping[str, object] = fused if isinstance(fused, Mapping) else {}
    return [
        at_most(
            "fused.position_rms_error_mm",
            _number(f.get("position_rms_error_mm")),
            DUAL_POSITION_BAR_MM,
            "issue 4 (docs/haptic.md): fused position RMS against Truth, start error included",
        ),
        at_most(
            "fused.orientation_rms_error_deg",
            _number(f.get("orientation_rms_error_deg")),
            DUAL_ORIENTATION_BAR_DEG,
            "issue 4 (docs/haptic.md): fused orientation RMS against Truth, start error included",
        ),
        at_least(
            "fused.nees_given_start_in_interval_fraction",
            _number(f.get("nees_given_start_in_interval_fraction")),
            DUAL_NEES_FRACTION_BAR,
            "issue 4 (docs/haptic.md): samples with 3-dof NEES in the 95 % chi-square interval, "
            "of the tracking part (the one start draw per trial taken out; its NEES: start.nees)",
        ),
    ]


def _number(v: object) -> float | None:
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None
