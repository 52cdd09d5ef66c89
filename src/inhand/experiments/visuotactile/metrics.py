"""The issue's metrics of a visuotactile trial, per target and for the run (all from truth).

- **settling time**: from the moment a target is set until the true position error stays
  within its steady-state value plus 2x the filtered pose's noise level (the std of the
  controller's estimate over the grasp hold), and the orientation error likewise (floors of
  0.1 mm and 0.05 deg: the noise level of a still, well-lit marker is below the physics' own
  jitter).
- **steady-state error**: mean true position (mm) and orientation (deg) error over the last
  second of the target.
- **force error**: true normal force of each pad against the planned force, RMS and peak over
  the targets, N.
- **slip**: how far the object's origin drifted in the worse pad's face plane from the grasp
  on (truth), mm; ``slip_path_mm`` is the pads' true sliding speed integrated (it also counts
  the soft contacts' back-and-forth micro-motion).
- **vision loss**: the peak error of the controller's object estimate against truth while the
  camera is blind (position mm, orientation deg), and the true tracking error then.
- **push recovery**: from the push's start until the position error is back within 2x the
  filtered noise (at least 0.2 mm) of its value before the push, and stays, s.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .run import PUSH_HOLD, Trial

__all__ = ["METRIC_MEANINGS", "trial_metrics"]

METRIC_MEANINGS: Mapping[str, str] = MappingProxyType(
    {
        "grasp_time_s": "when the grasp under vision was reached",
        "targets_completed": "targets held for their whole time",
        "max_settling_time_s": "worst time for a target's error to settle",
        "max_position_error_mm": "worst steady-state position error (last second of a target)",
        "max_orientation_error_deg": "worst steady-state orientation error",
        "force_rms_error_n": "pad normal force about the planned force, RMS",
        "force_peak_error_n": "pad normal force about the planned force, largest",
        "max_slip_mm": "object drift on the worse pad from the grasp on",
        "slip_path_mm": "pads' sliding speed integrated (includes micro-motion)",
        "filtered_noise_mm": "std of the controller's pose estimate while still",
        "filtered_noise_deg": "std of the controller's pose estimate while still",
        "tick_p50_ms": "controller tick wall time, median",
        "tick_p99_ms": "controller tick wall time, 99th percentile",
    }
)
"""What a visuotactile metric means, shown beside it in the summary."""

FloatArray = NDArray[np.float64]
_STEADY_S = 1.0


def _columns(trial: Trial) -> dict[str, FloatArray]:
    """Every recorded key as one array over the ticks."""
    keys = trial.rows.keys()  # a Recorder, not a dict: not iterable
    return {k: trial.rows.column(k) for k in keys}


def _settle_time(t: FloatArray, e: FloatArray, band: float) -> float:
    """First time after which e stays <= band (t relative to the target start); inf if never."""
    outside = np.flatnonzero(e > band)
    if outside.size == 0:
        return 0.0
    last = int(outside[-1])
    return float(t[last + 1]) if last + 1 < t.size else math.inf


def _target_metrics(trial: Trial, c: dict[str, FloatArray], k: int) -> dict[str, Any]:
    t0, name = trial.target_starts[k]
    t1 = trial.target_starts[k + 1][0] if k + 1 < len(trial.target_starts) else math.inf
    sel = (c["t"] >= t0) & (c["t"] < t1)
    tt = c["t"][sel] - t0
    e, r = c["e_mm"][sel], c["erot_deg"][sel]
    last = tt >= tt[-1] - _STEADY_S
    e_ss, r_ss = float(e[last].mean()), float(r[last].mean())
    band_p = e_ss + max(2e3 * trial.noise_position_m, 0.1)
    band_r = r_ss + max(2.0 * math.degrees(trial.noise_rotation_rad), 0.05)
    settle = max(_settle_time(tt, e, band_p), _settle_time(tt, r, band_r))
    return {
        "target": name,
        "settling_time_s": settle,
        "position_error_mm": e_ss,
        "orientation_error_deg": r_ss,
        "duration_s": float(tt[-1]),
    }


def _forces(c: dict[str, FloatArray], sel: NDArray[np.bool_]) -> tuple[float, float]:
    n = sum(1 for k in c if k.endswith("_true_n"))
    if not sel.any() or n == 0:
        return math.nan, math.nan
    err = np.concatenate([c[f"f{i}_true_n"][sel] - c[f"f{i}_plan_n"][sel] for i in range(1, n + 1)])
    return float(np.sqrt(np.mean(err**2))), float(np.max(np.abs(err)))


def _slip_mm(trial: Trial, c: dict[str, FloatArray]) -> tuple[float, float]:
    """(net, path) slip of the worse contact from the grasp on, mm: the net is how far the
    object's origin drifted in the pad's face plane (flat pads only; nan for round tips), the
    path the true sliding speed integrated."""
    start = trial.grasped_at_s
    sel = c["t"] >= start if start is not None else np.zeros(c["t"].shape, dtype=bool)
    if sel.sum() < 2:
        return 0.0, 0.0
    dt = np.diff(c["t"][sel])
    path = max((np.sum(c[k][sel][1:] * dt) for k in c if k.startswith("slip")), default=0.0)
    pads = sorted({k[: k.index("_")] for k in c if k.startswith("pad")})
    drift = [(c[f"{p}_x_mm"][sel], c[f"{p}_y_mm"][sel]) for p in pads]
    net = [math.hypot(x[-1] - x[0], y[-1] - y[0]) for x, y in drift]
    return (max(net) if net else math.nan), float(path)


def _push(trial: Trial, t: FloatArray, e: FloatArray) -> dict[str, Any]:
    if trial.push_window_s is None:
        return {}
    start, _ = trial.push_window_s
    before = e[(t >= start - 0.5) & (t < start)]
    base = float(before.mean()) if before.size else 0.0
    k = [name for _, name in trial.target_starts].index(PUSH_HOLD)
    end = trial.target_starts[k + 1][0] if k + 1 < len(trial.target_starts) else math.inf
    after = (t >= start) & (t < end)
    settle = _settle_time(t[after] - start, e[after], base + max(0.2, 2e3 * trial.noise_position_m))
    held = not trial.dropped or (trial.dropped_at_s is not None and trial.dropped_at_s >= end)
    recovered = held and math.isfinite(settle)
    return {"recovered": recovered, "recovery_time_s": settle if recovered else None,
            "push_peak_error_mm": float(e[after].max()) if after.any() else math.nan}  # fmt: skip


def _loss(trial: Trial, c: dict[str, FloatArray]) -> dict[str, Any]:
    if trial.loss_window_s is None:
        return {}
    a, b = trial.loss_window_s
    sel = (c["t"] >= a) & (c["t"] < b)
    if not sel.any():
        return {}
    return {
        "peak_position_error_during_loss_mm": float(c["est_err_mm"][sel].max()),
        "peak_orientation_error_during_loss_deg": float(c["est_err_deg"][sel].max()),
        "peak_tracking_error_during_loss_mm": float(c["e_mm"][sel].max()),
    }


def trial_metrics(trial: Trial) -> dict[str, Any]:
    """The results' metrics (the issue's names) and the per-target table."""
    c = _columns(trial) if len(trial.rows) else {"t": np.zeros(0), "e_mm": np.zeros(0)}
    t, e = c["t"], c["e_mm"]
    targets = [_target_metrics(trial, c, k) for k in range(len(trial.target_starts))]
    complete = [m for m in targets if m["duration_s"] >= trial.config.target_s - 0.05]
    scored = [m for m in complete if m["target"] != PUSH_HOLD]  # the push has its own metric
    moving = t >= trial.target_starts[0][0] if trial.target_starts else np.zeros(t.shape, bool)
    rms, peak = _forces(c, moving)
    slip_net, slip_path = _slip_mm(trial, c) if len(trial.rows) else (0.0, 0.0)
    worst = lambda k: max((m[k] for m in scored), default=math.nan)  # noqa: E731
    walls = np.array(trial.tick_wall_s) * 1e3
    return {
        "dropped": trial.dropped,
        "grasped": trial.grasped_at_s is not None,
        "grasp_time_s": trial.grasped_at_s,
        "targets_completed": len(complete),
        "targets_planned": trial.planned,
        "max_settling_time_s": worst("settling_time_s"),
        "max_position_error_mm": worst("position_error_mm"),
        "max_orientation_error_deg": worst("orientation_error_deg"),
        "force_rms_error_n": rms,
        "force_peak_error_n": peak,
        "max_slip_mm": slip_net,
        "slip_path_mm": slip_path,
        "filtered_noise_mm": 1e3 * trial.noise_position_m,
        "filtered_noise_deg": math.degrees(trial.noise_rotation_rad),
        "tick_p50_ms": float(np.percentile(walls, 50)) if walls.size else math.nan,
        "tick_p99_ms": float(np.percentile(walls, 99)) if walls.size else math.nan,
        **_push(trial, t, e),
        **_loss(trial, c),
        "per_target": targets,
    }
