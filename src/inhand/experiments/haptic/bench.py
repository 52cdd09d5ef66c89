"""``inhand bench haptic``: the tracker's cost per update beside the bare physics step, one run.

docs/haptic.md states no time budget for the tracker, and s5 states no control period (its one
rate is the F/T sensors' 1000 Hz recording, App. A.2). The criteria are that every figure is
measured, finite and > 0, and that the median update fits in the period it runs at here, the
trial's ``control_dt`` (once per control tick, s5's "real-time haptic feedback"): a tracker
slower than that could not run online at this rate.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from inhand.checks import check_int
from inhand.errors import ConfigError
from inhand.experiments.budgets import budget_criterion
from inhand.experiments.criteria import Criterion, is_true
from inhand.experiments.skeleton import Experiment, Outcome, RunContext
from inhand.sim.timing import bare_step_times_us

from .config import FAST_MOTION, HapticConfig
from .run import run_trial

__all__ = ["HapticBench", "HapticBenchConfig", "bench_haptic"]


def bench_haptic(
    config: HapticConfig | None = None, progress: Callable[[float], None] | None = None
) -> dict[str, float]:
    """Per update of one ``haptic-dual`` trial: one ``update_haptic_tracker`` call exactly as
    the trial makes it (both hands' pose from the encoders, Eq. 8; their wrench-to-contact
    step and Eq. 6; the pose interpolation to each wrench's state time; Algorithm 1 with
    Eq. 13, alpha_h0's variance, the contact-model and start pose covariance; Eq. 14 fusion),
    timed inside the trial's loop on the ticks that give a fused estimate, us; beside a bare
    physics step of the same world (the held grasp at the trial's end), both in this process."""
    config = config or HapticConfig(mode="dual")
    outcome = run_trial(config, progress=progress)
    if outcome.error is not None:
        raise outcome.error
    if not outcome.tracker_wall_s:
        raise ConfigError(f"the benchmark trial never tracked: {outcome.failure_reason}")
    us = np.asarray(outcome.tracker_wall_s) * 1e6
    bare = bare_step_times_us(outcome.world.model, outcome.world.plant.data, n_steps=2000)
    step = float(np.median(bare))
    wall = outcome.metrics.get("wall_time_s")
    return {
        "tracker_update_p50_us": float(np.median(us)),
        "tracker_update_p99_us": float(np.percentile(us, 99)),
        "bare_step_us": step,
        "tracker_over_step_ratio": float(np.median(us) / step),
        "updates": float(len(us)),
        "control_dt_s": config.control_dt,
        "trial_wall_s": float(wall) if isinstance(wall, float) else math.nan,
        "trial_sim_s": float(outcome.world.plant.time),
    }


@dataclass(frozen=True, kw_only=True)
class HapticBenchConfig:
    """The haptic benchmark: one ``haptic-dual`` trial timed as it runs.

    Attributes:
        seed: the run's seed; the trial's own must be the same (set both, nothing is copied).
        trial: the timed trial (mode "dual").
    """

    seed: int = 0
    trial: HapticConfig = field(default_factory=lambda: HapticConfig(mode="dual"))

    def __post_init__(self) -> None:
        check_int(self, "seed", minimum=0)
        if not isinstance(self.trial, HapticConfig) or self.trial.mode != "dual":
            raise ConfigError(
                f"HapticBenchConfig.trial must be a dual HapticConfig, got {self.trial!r}"
            )
        if self.trial.seed != self.seed:
            raise ConfigError(
                f"HapticBenchConfig.seed {self.seed} differs from trial.seed {self.trial.seed}: "
                "set both"
            )


class HapticBench(Experiment[HapticBenchConfig]):
    """The s5 tracker's cost per update in the trial's loop beside the bare physics step."""

    name = "haptic"
    summary = "s5 tracker cost per update vs the bare physics step"
    kind = "benchmark"

    def config_from_args(self, args: argparse.Namespace) -> HapticBenchConfig:
        return HapticBenchConfig(seed=args.seed, trial=HapticConfig(mode="dual", seed=args.seed))

    def default_config(self) -> HapticBenchConfig:
        return HapticBenchConfig()

    def fast_config(self) -> HapticBenchConfig:
        return HapticBenchConfig(trial=HapticConfig(mode="dual", motion=FAST_MOTION))

    def run(self, config: HapticBenchConfig, ctx: RunContext) -> Outcome:
        update = ctx.progress(round(config.trial.duration_s, 2), "sim s")
        return Outcome(metrics=bench_haptic(config.trial, update))

    def criteria(self, config: HapticBenchConfig, outcome: Outcome) -> list[Criterion]:
        m = outcome.metrics
        values = [v for v in m.values() if isinstance(v, (int, float))]
        ok = bool(values) and all(math.isfinite(v) and v > 0 for v in values)
        return [
            is_true(
                "figures_finite_positive",
                ok,
                "docs/haptic.md states no time budget: every figure measured, finite, > 0",
            ),
            budget_criterion("haptic", "tracker_update_p50_us", m),
        ]

    def headline(self, config: HapticBenchConfig) -> str:
        return f"bench haptic: one haptic-dual trial, seed {config.seed}"
