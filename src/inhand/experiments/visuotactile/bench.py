"""``inhand bench visuotactile``: the s2 controller's tick beside the bare physics of its world.

One ``visuotactile`` trial (rotate-z: grasp, lift, turn) timed as it runs: per control tick the
controller's ``step`` (marker and tactile windows, Eqs. 2-3, the Fig. 5 plan, the differential
IK of both arms) plus the safety filter, as the loop measures it; beside it the bare physics
step of the same world (the held grasp at the trial's end) times the steps in one tick. The
criterion: the controller's p99 fits in its 8 ms period (125 Hz, KUKA FRI in s2) with room for
the rest of the loop (half of it).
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

from .config import VisuotactileRunConfig
from .run import run_trial

__all__ = ["VisuotactileBench", "VisuotactileBenchConfig", "bench_visuotactile"]


def bench_visuotactile(
    config: VisuotactileRunConfig, progress: Callable[[float], None] | None = None
) -> dict[str, float]:
    """Controller tick p50 / p99 (us) over one trial, beside the bare physics per tick."""
    trial = run_trial(config, progress=progress)
    if not trial.tick_wall_s or trial.world is None:
        raise ConfigError(f"the benchmark trial ran no tick: {trial.failure}")
    plant = trial.world.plant
    return tick_beside_physics(trial.tick_wall_s, plant.model, plant.data, config.controller.dt)


@dataclass(frozen=True, kw_only=True)
class VisuotactileBenchConfig:
    """The benchmark's trial.

    Attributes:
        seed: the trial's seed.
        trial: the timed trial (the seed must match).
    """

    seed: int = 0
    trial: VisuotactileRunConfig = field(
        default_factory=lambda: VisuotactileRunConfig(phase="rotate-z", target_s=5.0)
    )

    def __post_init__(self) -> None:
        check_int(self, "seed", minimum=0)
        if self.trial.seed != self.seed:
            raise ConfigError(f"seed {self.seed} differs from trial.seed {self.trial.seed}")


class VisuotactileBench(Experiment[VisuotactileBenchConfig]):
    """The s2 controller's cost per tick in its loop beside the bare physics step."""

    name = "visuotactile"
    summary = "s2 controller tick p50/p99 vs the bare physics of its world"
    kind = "benchmark"

    def config_from_args(self, args: argparse.Namespace) -> VisuotactileBenchConfig:
        trial = VisuotactileRunConfig(phase="rotate-z", target_s=5.0, seed=args.seed)
        return VisuotactileBenchConfig(seed=args.seed, trial=trial)

    def default_config(self) -> VisuotactileBenchConfig:
        return VisuotactileBenchConfig()

    def fast_config(self) -> VisuotactileBenchConfig:
        return VisuotactileBenchConfig(trial=VisuotactileRunConfig(phase="grasp", hold_s=0.5))

    def run(self, config: VisuotactileBenchConfig, ctx: RunContext) -> Outcome:
        t = config.trial
        total = t.grasp_timeout_s + t.hold_s + 2 * t.target_s
        return Outcome(metrics=bench_visuotactile(t, ctx.progress(round(total, 1), "sim s")))

    def criteria(self, config: VisuotactileBenchConfig, outcome: Outcome) -> list[Criterion]:
        m = outcome.metrics
        ok = all(isinstance(v, float) and math.isfinite(v) and v > 0 for v in m.values())
        return [
            is_true("figures_finite_positive", ok, "every figure measured"),
            budget_criterion("visuotactile", "controller_tick_p99_us", m),
        ]

    def headline(self, config: VisuotactileBenchConfig) -> str:
        return f"bench visuotactile: one {config.trial.phase} trial, seed {config.seed}"


register(VisuotactileBench())
