"""``inhand bench haptic``: the tracker's cost per update beside the bare physics step, one run."""

from __future__ import annotations

import time

import numpy as np

from inhand.errors import ConfigError
from inhand.estimation.gaussian_fusion import fuse_hand_estimates
from inhand.estimation.haptic_tracking import estimate_object_pose, init_haptic_track
from inhand.sim.timing import bare_step_times_us

from .config import HapticConfig
from .run import run_trial
from .world import HAND_KEYS, planar_covariance

__all__ = ["bench_haptic"]


def bench_haptic(config: HapticConfig | None = None) -> dict[str, float]:
    """Per update: Algorithm 1 + Eq. 13 on both hands + Eq. 14 fusion (us), median over the
    recorded samples of one ``haptic-dual`` trial replayed, vs a bare physics step of the same world
    (held grasp at the trial's end), both timed in this process."""
    config = config or HapticConfig(mode="dual")
    outcome = run_trial(config)
    rec = outcome.recorder
    if "fused_est" not in rec:
        raise ConfigError(f"the benchmark trial never tracked: {outcome.result.failure_reason}")
    t = rec.column("t")
    rows = np.flatnonzero(t >= config.t0_s - 1e-9)
    r0 = config.robot.hand_radius_m
    sigma = [planar_covariance(c) for c in outcome.world.ft_configs]
    floor = np.array([1e-8, 1e-8, 3e-6])
    f = [rec.column(f"{k}_f_H") for k in HAND_KEYS]
    tau = [rec.column(f"{k}_tau_H") for k in HAND_KEYS]
    X = [rec.column(f"{k}_pose") for k in HAND_KEYS]
    truth0 = rec.column("truth_pose")[rows[0]]
    k0 = rows[0]
    inits = [init_haptic_track(f[i][k0], tau[i][k0], truth0, X[i][k0], r0) for i in range(2)]
    times = []
    for k in rows:
        t_start = time.perf_counter()
        est = [
            estimate_object_pose(
                inits[i], X[i][k], f[i][k], tau[i][k], r0, sigma[i], cov_floor=floor
            )
            for i in range(2)
        ]
        fuse_hand_estimates(est)
        times.append(time.perf_counter() - t_start)
    us = np.asarray(times) * 1e6
    bare = bare_step_times_us(outcome.world.model, outcome.world.plant.data, n_steps=2000)
    step = float(np.median(bare))
    return {
        "tracker_update_p50_us": float(np.median(us)),
        "tracker_update_p99_us": float(np.percentile(us, 99)),
        "bare_step_us": step,
        "tracker_over_step_ratio": float(np.median(us) / step),
        "updates": float(len(us)),
        "trial_wall_s": float(outcome.result.metrics.get("wall_time_s", float("nan"))),
        "trial_sim_s": float(outcome.world.plant.time),
    }
