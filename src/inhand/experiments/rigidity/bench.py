"""``inhand bench rigidity``: the s3 controller's tick beside the bare physics of its world.

One ``rigidity-cup`` trial (method only: close, press test, hold, two waypoints) timed as it
runs: per control tick the controller's ``step`` (the camera window, the rigid motion, the
force plan's least squares and QP, the SLSQP penetration IK) plus the safety filter, as the loop
measures it; beside it the bare physics step of the same world (the held cup at the trial's
end) times the steps in one tick. The criterion: the p99 fits in half the 20 ms period of the
controller's 50 Hz (s3 gives no rate; its camera runs at 30 Hz).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from dataclasses import dataclass, field

from inhand.checks import check_int
from inhand.errors import ConfigError
from inhand.experiments.budgets import budget_criterion
from inhand.experiments.criteria import Criterion, is_true
from inhand.experiments.registry import register
from inhand.experiments.skeleton import Experiment, Outcome, RunContext
from inhand.sim.timing import tick_beside_physics

from .config import RigidityRunConfig
from .run import run_trial

__all__ = ["RigidityBench", "RigidityBenchConfig", "bench_rigidity"]


def bench_rigidity(
    config: RigidityRunConfig, progress: Callable[[float], None] | None = None
) -> dict[str, float]:
    """Controller tick p50 / p99 (us) over one trial, beside the bare physics per tick."""
    trial = run_trial(config, "method", progress=progress)
    if not trial.tick_wall_s or trial.world is None:
        raise ConfigError(f"the benchmark trial ran no tick: {trial.failure}")
    plant = trial.world.hand_world.plant
    return tick_beside_physics(trial.tick_wall_s, plant.model, plant.data, config.controller.dt)


@dataclass(frozen=True, kw_only=True)
class RigidityBenchConfig:
    """The benchmark's trial.

    Attributes:
        seed: the trial's seed.
        trial: the timed trial (the seed must match).
    """

    seed: int = 0
    trial: RigidityRunConfig = field(
        default_factory=lambda: RigidityRunConfig(task="cup", baseline=False)
    )

    def __post_init__(self) -> None:
        check_int(self, "seed", minimum=0)
        if self.trial.seed != self.seed:
            raise ConfigError(f"seed {self.seed} differs from trial.seed {self.trial.seed}")


class RigidityBench(Experiment[RigidityBenchConfig]):
    """The s3 controller's cost per tick in its loop beside the bare physics step."""

    name = "rigidity"
    summary = "s3 controller tick p50/p99 (force QP + SLSQP IK) vs the bare physics of its world"
    kind = "benchmark"

    def config_from_args(self, args: argparse.Namespace) -> RigidityBenchConfig:
        trial = RigidityRunConfig(task="cup", baseline=False, seed=args.seed)
        return RigidityBenchConfig(seed=args.seed, trial=trial)

    def default_config(self) -> RigidityBenchConfig:
        return RigidityBenchConfig()

    def fast_config(self) -> RigidityBenchConfig:
        return RigidityBenchConfig(
            trial=RigidityRunConfig(task="cup", baseline=False, cup_step_mm=2.0, tail_s=0.2)
        )

    def run(self, config: RigidityBenchConfig, ctx: RunContext) -> Outcome:
        t = config.trial
        total = t.grasp_timeout_s + t.release_s + 2 * t.cup_step_mm / t.speed_mm_s
        return Outcome(metrics=bench_rigidity(t, ctx.progress(round(total, 1), "sim s")))

    def criteria(self, config: RigidityBenchConfig, outcome: Outcome) -> list[Criterion]:
        m = outcome.metrics
        ok = all(isinstance(v, float) and math.isfinite(v) and v > 0 for v in m.values())
        return [
            is_true("figures_finite_positive", ok, "every figure measured"),
            budget_criterion("rigidity", "controller_tick_p99_us", m),
        ]

    def headline(self, config: RigidityBenchConfig) -> str:
        return f"bench rigidity: one cup trial (method), seed {config.seed}"


register(RigidityBench())
