"""``inhand bench haptic``: the tracker's cost per update beside the bare physics step, one run."""

from __future__ import annotations

import numpy as np

from inhand.errors import ConfigError
from inhand.sim.timing import bare_step_times_us

from .config import HapticConfig
from .run import run_trial

__all__ = ["bench_haptic"]


def bench_haptic(config: HapticConfig | None = None) -> dict[str, float]:
    """Per update of one ``haptic-dual`` trial: one ``update_haptic_tracker`` call exactly as
    the trial makes it (both hands' pose from the encoders, Eq. 8; their wrench-to-contact
    step and Eq. 6; the pose interpolation to each wrench's state time; Algorithm 1 with
    Eq. 13, alpha_h0's variance, the contact-model and start pose covariance; Eq. 14 fusion),
    timed inside the trial's loop on the ticks that give a fused estimate, us; beside a bare
    physics step of the same world (the held grasp at the trial's end), both in this process."""
    config = config or HapticConfig(mode="dual")
    outcome = run_trial(config)
    if not outcome.tracker_wall_s:
        raise ConfigError(f"the benchmark trial never tracked: {outcome.result.failure_reason}")
    us = np.asarray(outcome.tracker_wall_s) * 1e6
    bare = bare_step_times_us(outcome.world.model, outcome.world.plant.data, n_steps=2000)
    step = float(np.median(bare))
    return {
        "tracker_update_p50_us": float(np.median(us)),
        "tracker_update_p99_us": float(np.percentile(us, 99)),
        "bare_step_us": step,
        "tracker_over_step_ratio": float(np.median(us) / step),
        "updates": float(len(us)),
        "control_dt_s": config.control_dt,
        "trial_wall_s": float(outcome.result.metrics.get("wall_time_s", float("nan"))),
        "trial_sim_s": float(outcome.world.plant.time),
    }
