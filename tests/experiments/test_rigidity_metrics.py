"""The s3 trial metrics on traces whose answer is known (no simulation)."""

from __future__ import annotations

import numpy as np

from inhand.experiments.rigidity.metrics import trial_metrics
from inhand.experiments.rigidity.trajectories import ral_path_mm
from inhand.experiments.rigidity.trial import Trial
from inhand.sim.recorder import Recorder
from inhand.spatial.polyline import PathReference

_TRACK = 5.0  # the controller's phase index while it tracks the path


def _trial(path_B: np.ndarray, t: np.ndarray, tag_B: np.ndarray) -> Trial:
    rows = Recorder()
    for tk, p in zip(t, tag_B, strict=True):
        rows.record({"t": tk, "tag_B": p, "ctl_phase_index": _TRACK, "ctl_trd_pct": 0.0})
    return Trial(mode="method", rows=rows, path_B=path_B, tick_wall_s=[1e-3] * len(t))


def test_ral_waypoints_are_passed_in_order_where_the_path_returns_along_itself() -> None:
    # the A of "RAL" goes down its right leg through the end of its bar, then out along the
    # bar and back: a waypoint lies on the path three times. A tag that lags the reference
    # (first order, 50 ms) cuts each corner by well under 0.3 mm and passes every waypoint in
    # turn near the reference's arrival there
    path_B = np.column_stack([np.zeros(len(ral_path_mm())), ral_path_mm()]) * 1e-3
    ref = PathReference(path_B, 0.004, 0.0)
    dt, tau = 0.02, 0.05
    t = np.arange(0.0, ref.duration_s + 1.0, dt)
    tag_B = np.zeros((len(t), 3))
    for k in range(1, len(t)):
        tag_B[k] = tag_B[k - 1] + (ref.at(t[k])[0] - tag_B[k - 1]) * (dt / tau)
    m = trial_metrics(_trial(path_B, t, tag_B))
    assert m["path_completed"]
    assert m["max_waypoint_miss_mm"] < 0.3
    # (the tag creeps onto the last one until the trace ends)
    lag_s = np.asarray(m["waypoint_times_s"][:-1]) - ref.arrival_s[1:-1]
    assert np.all((lag_s > -dt) & (lag_s < 0.2))
    assert m["max_tracking_error_mm"] < 0.3


def test_a_waypoint_the_tag_cuts_short_is_missed_by_its_distance() -> None:
    path_B = np.array([[0.0, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.01, 0.01]])
    t = np.linspace(0.0, 1.0, 201)
    # a straight cut from the start to the end: the corner is missed by half its diagonal
    tag_B = np.outer(t, path_B[2])
    m = trial_metrics(_trial(path_B, t, tag_B))
    assert not m["path_completed"]
    np.testing.assert_allclose(m["max_waypoint_miss_mm"], 10.0 / np.sqrt(2.0), rtol=1e-3)
