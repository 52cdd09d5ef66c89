"""The s3 metrics (issue 10 part 7) of one trial, from its rows (truth) and its telemetry.

- tracking error: the distance of the true tag origin from the target path, mm, over the rows
  from the path's start to its end plus the tail (the letters' shape; the reference's lag
  along the path is reported apart as ``max_lag_mm``);
- TRD: s3 Sec. III.B.1's total relative deviation of the fingertip pairs, %, from the
  encoders' forward kinematics against the distances at the grasp;
- the peak one-contact normal force against the crush force; crushed; dropped;
- the times between waypoints (the paper: 2.79-6.89 s): when the true tag passed closest to
  each waypoint in turn; the path counts as completed when every one of those passes lies
  within ``WAYPOINT_TOL_M`` (1 mm);
- the controller tick's wall time.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np

from inhand.spatial.polyline import path_error_m

from .run import Trial

__all__ = ["METRIC_MEANINGS", "WAYPOINT_TOL_M", "trial_metrics"]

METRIC_MEANINGS: Mapping[str, str] = MappingProxyType(
    {
        "peak_force_n": "largest one-contact normal force on the object",
        "crushed": "a contact exceeded the object's crush force",
        "k_mm_per_n": "the controller's penetration per newton, per finger",
        "max_tracking_error_mm": "true tag origin's largest distance from the target path",
        "rms_tracking_error_mm": "the same, RMS over the path",
        "trd_max_pct": "largest total relative deviation of fingertip pairs (s3 III.B.1)",
        "waypoint_times_s": "when the tag passed each waypoint, from the path's start",
        "time_between_waypoints_s": "time from one waypoint to the next (s3: 2.79-6.89 s)",
        "max_waypoint_miss_mm": "largest distance of the tag from a waypoint it passed",
        "path_completed": "every waypoint passed within 1 mm",
        "tick_p50_ms": "controller tick wall time, median",
        "tick_p99_ms": "controller tick wall time, 99th percentile",
    }
)
"""What a rigidity metric means, shown beside it in the summary."""

WAYPOINT_TOL_M = 0.001
_TRACK = 5.0  # the controller's phase index of "track" (rigidity._PHASES)


def _tracking_rows(trial: Trial) -> np.ndarray:
    rows = trial.rows
    if len(rows) == 0 or "ctl_phase_index" not in rows:
        return np.zeros(0, dtype=bool)
    return np.asarray(rows.column("ctl_phase_index") == _TRACK)


def _waypoint_passes(trial: Trial, t: np.ndarray, p: np.ndarray) -> list[tuple[float, float]]:
    """Per waypoint after the first, in order: (time, distance) of the tag's pass, s and m.

    The passes are the rows, one per waypoint and each later than the last, that bring the
    tag closest to its waypoints in total (a monotone alignment by dynamic programming): a
    path that comes back to a waypoint (the A of "RAL" returns along its bar) is matched
    visit by visit, not to whichever visit lies nearest.
    """
    w = trial.path_B[1:]
    n, m = len(p), len(w)
    if m == 0 or n < m:
        return []
    d = np.linalg.norm(p[None, :, :] - w[:, None, :], axis=2)  # (m, n)
    cost = d[0].copy()
    best_before = np.zeros((m, n), dtype=int)  # argmin of the previous row's cost up to k - 1
    for i in range(1, m):
        arg = _running_argmin(cost)  # the cheapest pass of waypoint i - 1 up to each row
        nxt = np.full(n, np.inf)
        nxt[1:] = cost[arg[:-1]] + d[i, 1:]  # waypoint i at row k after one before k
        best_before[i, 1:] = arg[:-1]
        cost = nxt
    k = int(np.argmin(cost))
    rows = [k]
    for i in range(m - 1, 0, -1):
        k = int(best_before[i, k])
        rows.append(k)
    rows.reverse()
    return [(float(t[k]), float(d[i, k])) for i, k in enumerate(rows)]


def _running_argmin(x: np.ndarray) -> np.ndarray:
    """Index of the smallest of x[: k + 1] for every k (the first, on ties)."""
    run = np.minimum.accumulate(x)
    new_low = np.concatenate([[True], run[1:] < run[:-1]])
    return np.maximum.accumulate(np.where(new_low, np.arange(len(x)), 0))


def trial_metrics(trial: Trial) -> dict[str, Any]:
    """The metrics of one trial (module docstring); NaN where a run ended before the path."""
    out: dict[str, Any] = {
        "peak_force_n": trial.peak_force_n,
        "crush_force_n": trial.crush_force_n,
        "crushed": trial.crushed,
        "dropped": trial.dropped,
        "k_mm_per_n": [round(float(v) * 1e3, 3) for v in trial.k_m_per_n[:, 0]]
        if trial.k_m_per_n.size
        else [],
    }
    track = _tracking_rows(trial)
    nan = math.nan
    if not np.any(track) or len(trial.path_B) < 2:
        out.update(
            max_tracking_error_mm=nan,
            rms_tracking_error_mm=nan,
            trd_max_pct=nan,
            waypoint_times_s=[],
            time_between_waypoints_s=[],
            max_waypoint_miss_mm=nan,
            path_completed=False,
        )
    else:
        t = trial.rows.column("t")[track]
        p = trial.rows.column("tag_B")[track]
        err = np.array([path_error_m(x, trial.path_B) for x in p]) * 1e3
        passes = _waypoint_passes(trial, t, p)
        times = [a for a, _ in passes]
        t_start = float(t[0])
        misses = [d * 1e3 for _, d in passes]
        out.update(
            max_tracking_error_mm=float(np.max(err)),
            rms_tracking_error_mm=float(np.sqrt(np.mean(err**2))),
            trd_max_pct=float(np.max(trial.rows.column("ctl_trd_pct")[track])),
            waypoint_times_s=[round(x - t_start, 3) for x in times],
            time_between_waypoints_s=[
                round(b - a, 3) for a, b in zip([t_start, *times][: len(times)], times, strict=True)
            ],
            max_waypoint_miss_mm=float(max(misses)) if misses else nan,
            path_completed=bool(misses) and max(misses) < WAYPOINT_TOL_M * 1e3,
        )
    walls = np.asarray(trial.tick_wall_s, dtype=float)
    out["tick_p50_ms"] = float(np.percentile(walls, 50) * 1e3) if walls.size else nan
    out["tick_p99_ms"] = float(np.percentile(walls, 99) * 1e3) if walls.size else nan
    return out
