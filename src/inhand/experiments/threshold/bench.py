"""``inhand bench threshold``: the s4 controllers' cost beside the bare physics of their world.

One paper-box trial (grasp, hardness, lift, twist) timed as it runs. The composed controller
ticks every servo period (2.5 ms: the joint targets ramp at the commanded rates) and runs its
sensor and finger controllers every 25 ms sample (Table 2); a sample's cost is the largest tick
of each block of ten, the other nine are servo ticks. Beside them: the bare physics step of the
same world times the steps in one servo tick. Criteria: a sample's p99 within a tenth of the
25 ms sample period, a servo tick's p99 within half of its 2.5 ms.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

import numpy as np

from inhand.experiments.budgets import budget_criterion
from inhand.experiments.criteria import Criterion, is_true
from inhand.experiments.registry import register
from inhand.experiments.skeleton import Experiment, Outcome, RunContext
from inhand.sim.timing import tick_beside_physics

from .config import ThresholdRunConfig
from .run import run_threshold_trial

__all__ = ["ThresholdBench", "bench_threshold"]

_BLOCK = 10


def bench_threshold(
    config: ThresholdRunConfig, progress: Callable[[float], None] | None = None
) -> dict[str, float]:
    """Servo-tick and sample p50 / p99 (us) over one trial, beside the bare physics."""
    world = config.world()
    c = config.controller_config()
    trial = run_threshold_trial(world, c, config.settings, progress=progress)
    ticks = np.asarray(trial.tick_wall_s, dtype=float)
    out = tick_beside_physics(trial.tick_wall_s, world.plant.model, world.plant.data, c.servo_dt)
    n = ticks.size // _BLOCK * _BLOCK
    blocks = np.sort(ticks[:n].reshape(-1, _BLOCK), axis=1) * 1e6
    samples, servo = blocks[:, -1], blocks[:, :-1].ravel()
    out["sample_p50_us"] = float(np.median(samples))
    out["sample_p99_us"] = float(np.percentile(samples, 99))
    out["servo_tick_p50_us"] = float(np.median(servo))
    out["servo_tick_p99_us"] = float(np.percentile(servo, 99))
    out["sample_period_s"] = c.dt
    return out


class ThresholdBench(Experiment[ThresholdRunConfig]):
    """The s4 controllers' cost per servo tick and per sample, beside the bare physics."""

    name = "threshold"
    summary = "s4 controller servo tick and 25 ms sample p50/p99 vs the bare physics of its world"
    kind = "benchmark"

    def config_from_args(self, args: argparse.Namespace) -> ThresholdRunConfig:
        return ThresholdRunConfig(object_name="paper-box", seed=args.seed)

    def default_config(self) -> ThresholdRunConfig:
        return ThresholdRunConfig(object_name="paper-box")

    def fast_config(self) -> ThresholdRunConfig:
        from .run import TrialSettings

        return ThresholdRunConfig(
            object_name="paper-box",
            settings=TrialSettings(lift_m=0.003, forward_m=0.0, twist_deg=2.0, hold_s=0.05),
        )

    def run(self, config: ThresholdRunConfig, ctx: RunContext) -> Outcome:
        progress = ctx.progress(round(config.settings.grasp_timeout_s + 6.0, 1), "sim s")
        return Outcome(metrics=bench_threshold(config, progress))

    def criteria(self, config: ThresholdRunConfig, outcome: Outcome) -> list[Criterion]:
        m = outcome.metrics
        ok = all(isinstance(v, float) and math.isfinite(v) and v > 0 for v in m.values())
        return [
            is_true("figures_finite_positive", ok, "every figure measured"),
            budget_criterion("threshold", "sample_p99_us", m),
            budget_criterion("threshold", "servo_tick_p99_us", m),
        ]

    def headline(self, config: ThresholdRunConfig) -> str:
        return f"bench threshold: one paper-box trial, seed {config.seed}"


register(ThresholdBench())
