"""What a haptic trial writes beside results.json: its rows and plots (s5 Figs. 2, 7)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from inhand.sim.recorder import Recorder
from inhand.spatial.se2 import wrap_angle

from .config import HapticConfig
from .metrics import interpolate_poses
from .run import HapticOutcome
from .world import HAND_KEYS

__all__ = ["run_title", "write_outputs"]

FloatArray = NDArray[np.float64]
Series = dict[str, tuple[FloatArray, FloatArray]]


def run_title(cfg: HapticConfig) -> str:
    """The figures' title: the experiment, robot, object, noise, seed and the shove (force,
    time) that injects a slip."""
    d = cfg.disturbance
    fusion = ", joint fusion" if cfg.estimator.joint_fusion else ""
    shove = ", no shove" if d.slip_at_s is None else f", {d.shove_n:g} N shove at {d.slip_at_s:g} s"
    return (
        f"{cfg.experiment}: planar dual arm, {cfg.scene.object_width_m * 1e3:g} x "
        f"{cfg.scene.object_length_m * 1e3:g} mm object, "
        f"noise {cfg.sensors.noise}{fusion}, seed {cfg.seed}" + shove
    )


def _plot_rolling(rec: Recorder, cfg: HapticConfig, out_dir: Path) -> list[str]:
    from inhand.viz.haptic import plot_rolling_orientation

    key = HAND_KEYS[0]
    plot_rolling_orientation(
        rec.column("t"),
        rec.column("truth_pose")[:, 2],
        rec.column(f"{key}_theta_haptic"),
        rec.column(f"{key}_contact_truth") > 0,
        out_dir / "orientation.png",
        slip_at_s=cfg.disturbance.slip_at_s,
        title=run_title(cfg),
    )
    return ["orientation.png"]


def _dual_series(rec: Recorder) -> tuple[Series, Series]:
    """Per estimate (hands, fused): (estimate, its std) and (error against aligned Truth, std)."""
    truth, truth_t = rec.column("truth_pose"), rec.column("truth_t")
    series: Series = {}
    errors: Series = {}
    for key in (*HAND_KEYS, "fused"):
        if f"{key}_est" not in rec:
            continue
        est = rec.column(f"{key}_est")
        valid = rec.column(f"{key}_valid") > 0
        est[~valid] = np.nan
        std = np.sqrt(np.maximum(np.diagonal(rec.column(f"{key}_cov"), axis1=1, axis2=2), 0))
        series[key] = (est, std)
        est_t = rec.column(f"{key}_est_t")
        ref = np.full_like(est, np.nan)
        ok = np.isfinite(est_t) & valid
        ref[ok] = interpolate_poses(truth_t, truth, est_t[ok])
        err = est - ref
        err[:, 2] = wrap_angle(err[:, 2])
        errors[key] = (err, std)
    return series, errors


def _plot_dual(rec: Recorder, cfg: HapticConfig, out_dir: Path) -> list[str]:
    from inhand.viz.haptic import plot_dual_errors, plot_dual_tracking

    t = rec.column("t")
    series, errors = _dual_series(rec)
    title = run_title(cfg)
    plot_dual_errors(
        t, errors, out_dir / "pose_errors.png", t0_s=cfg.t0_s,
        slip_at_s=cfg.disturbance.slip_at_s, title=title,
    )  # fmt: skip
    plot_dual_tracking(
        t,
        rec.column("truth_pose"),
        series,
        out_dir / "pose_tracking.png",
        t0_s=cfg.t0_s,
        slip_at_s=cfg.disturbance.slip_at_s,
        title=title,
    )
    return ["pose_errors.png", "pose_tracking.png"]


def write_outputs(outcome: HapticOutcome, out_dir: Path) -> list[str]:
    """Write the recorded rows (``trajectory.npz``) and the plots into ``out_dir`` (nothing
    when no row was recorded); returns the file names."""
    rec, cfg = outcome.recorder, outcome.config
    if not len(rec):
        return []
    rec.save_npz(out_dir / "trajectory.npz")
    plot = _plot_rolling if cfg.mode == "rolling" else _plot_dual
    return ["trajectory.npz", *plot(rec, cfg, out_dir)]
