"""``inhand bench``: costs measured side by side in one run (never in timed tests)."""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import ClassVar

import mujoco
import numpy as np

from inhand.errors import ConfigError
from inhand.experiments.budgets import budget_criterion
from inhand.experiments.criteria import Criterion, at_most
from inhand.experiments.haptic.bench import HapticBench
from inhand.experiments.registry import register
from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.reorient.run import TrialOutcome, run_trial
from inhand.experiments.reorient.world import ReorientWorld
from inhand.experiments.sensing.bench import SensorsBench
from inhand.experiments.skeleton import Experiment, Outcome, RunContext
from inhand.sim.timing import (
    StateTape,
    bare_step_times_us,
    replayed_again_step_us,
    replayed_step_us,
)

__all__ = ["CLOSED_LOOP_RATIO_LIMIT", "ReorientBench", "ReorientBenchConfig", "bench_reorient"]

CLOSED_LOOP_RATIO_LIMIT = 5.0
"""The s1 closed loop may cost at most this many times its own bare physics (issue 13)."""

_REPLAY_EVERY = 20
"""Ticks between the tape's bare replays during the rotation (0.2 s of the loop, then its 100
physics steps replayed: the two sampled over the same seconds of a machine whose speed drifts)."""


def bench_reorient(
    config: ReorientExperimentConfig | None = None, *, profile_to: Path | None = None
) -> dict[str, float]:
    """Bare physics step vs the full closed loop on the same reorientation world.

    The trial runs as usual, but without the recorder in its rotation phase, and is timed
    against two bare figures in this one process (no sensors, estimation, controller or
    safety layer):

    - ``bare_replay_step_us``: the rotation's own physics steps, replayed from the states the
      loop passed through (one per tick, its commands included; :func:`replayed_step_us`),
      in batches of 20 ticks while the loop runs (each stepped twice, the second pass timed,
      so the caches hold the physics), so that both figures are sampled over the same seconds
      (the batches' time is left out of the loop's).
      ``closed_over_replay_ratio`` is the closed loop's cost over this: what the software adds.
      ``bare_replay_after_step_us``: the same states replayed again after the run in one go
      (the figure of the previous version: its caches hold only the physics, and on a machine
      whose speed drifts it may come from another speed than the loop's).
    - ``bare_step_us``: the state at the rotation's start stepped with its commands held (the
      figure of earlier versions; the grasp settles, so its contacts solve faster than the
      moving ones of the rotation, and ``overhead_ratio`` over it counts that too).

    ``profile_to``: also profile the rotation phase's loop (cProfile) and write its top functions
    there; the figures then carry the profiler's own cost.
    """
    config = config or ReorientExperimentConfig()
    watch = _RotationWatch(
        cProfile.Profile() if profile_to is not None else None, config.control_dt
    )
    outcome = run_trial(
        config, phase_hook=watch.on_phase, frame_hook=watch.on_tick, record_rotation=False
    )
    if watch.profiler is not None and profile_to is not None:
        watch.profiler.disable()
        _write_profile(watch.profiler, profile_to)
    if watch.tape is None or watch.start is None or not {"rotate", "hold"} <= set(watch.marks):
        raise ConfigError(f"the benchmark trial never rotated: {outcome.result.failure_reason}")
    return _figures(watch, watch.tape, watch.start, outcome, config.control_dt)


def _figures(
    watch: _RotationWatch,
    tape: StateTape,
    start: mujoco.MjData,
    outcome: TrialOutcome,
    control_dt: float,
) -> dict[str, float]:
    """:func:`bench_reorient`'s figures from the rotation the watch saw."""
    marks, world = watch.marks, outcome.world
    rot_wall = marks["hold"] - marks["rotate"] - watch.hook_s  # the tape's own time left out
    rot_sim = marks["hold_sim"] - marks["rotate_sim"]
    n_phys = max(1, round(rot_sim / world.plant.physics_dt))
    bare = float(np.median(bare_step_times_us(
        world.model, start, n_steps=min(5000, max(1000, n_phys)))))  # fmt: skip
    replayed = replayed_step_us(tape)
    ticks = np.asarray(outcome.rotate_tick_wall_s) * 1e6
    cpu = np.asarray(outcome.rotate_tick_cpu_s) * 1e6  # the tick's own CPU time, same ticks
    closed = rot_wall / n_phys * 1e6
    return {
        "bare_step_us": bare,
        "bare_replay_step_us": replayed,
        "bare_replay_after_step_us": replayed_again_step_us(tape),
        "closed_loop_step_us": float(closed),
        "overhead_ratio": float(closed / bare),
        "closed_over_replay_ratio": float(closed / replayed),
        "tick_over_physics_ratio": float(
            np.median(ticks) / (bare * control_dt / world.plant.physics_dt)
        ),
        "controller_tick_p50_us": float(np.percentile(ticks, 50)),
        "controller_tick_p99_us": float(np.percentile(ticks, 99)),
        "controller_tick_cpu_p50_us": float(np.percentile(cpu, 50)),
        "controller_tick_cpu_p99_us": float(np.percentile(cpu, 99)),
        "real_time_factor": float(rot_sim / rot_wall),
        "physics_dt_s": world.plant.physics_dt,
        "control_dt_s": control_dt,
        "rotation_sim_s": float(rot_sim),
    }


class _RotationWatch:
    """The trial's hooks for the benchmark: wall and simulated time as each phase starts, the
    state at the rotation's start, the rotation's physics states (one per tick) and, when
    profiling, the profiler switched on for the rotation only."""

    def __init__(self, profiler: cProfile.Profile | None, control_dt: float) -> None:
        self.profiler = profiler
        self._control_dt = control_dt
        self.marks: dict[str, float] = {}
        self.start: mujoco.MjData | None = None
        self.tape: StateTape | None = None
        self.hook_s = 0.0  # wall time the tape took inside the rotation, s
        self._rotating = False

    def on_phase(self, phase: str, world: ReorientWorld) -> None:
        if self.profiler is not None and phase == "hold":
            self.profiler.disable()
        self.marks[phase] = time.perf_counter()
        self.marks[f"{phase}_sim"] = world.plant.time
        self._rotating = phase == "rotate"
        if phase == "rotate":
            self.start = mujoco.MjData(world.model)
            mujoco.mj_copyData(self.start, world.model, world.plant.data)
            n_sub = round(self._control_dt / world.plant.physics_dt)
            self.tape = StateTape(world.model, substeps=n_sub, replay_every=_REPLAY_EVERY)
            if self.profiler is not None:
                self.profiler.enable()

    def on_tick(self, world: ReorientWorld) -> Callable[[], None]:
        def record() -> None:  # after the tick's command is written, before its physics
            if self._rotating and self.tape is not None:
                self.hook_s += self.tape.record(world.plant.data)

        return record


def _write_profile(profiler: cProfile.Profile, path: Path) -> None:
    """The profile's top functions by own time and by cumulative time, as text."""
    text = io.StringIO()
    stats = pstats.Stats(profiler, stream=text).strip_dirs()
    text.write("s1 rotation phase (controller, safety, plant), cProfile: by own time\n")
    stats.sort_stats("tottime").print_stats(30)
    text.write("\nby cumulative time\n")
    stats.sort_stats("cumulative").print_stats(30)
    path.write_text(text.getvalue())


@dataclass(frozen=True, kw_only=True)
class ReorientBenchConfig:
    """The reorientation benchmark: the default trial (``trial``), its seed.

    Attributes:
        seed: the trial's seed.
        trial: the timed trial.
        profile: also write ``tick_profile.txt``, the rotation loop's cProfile (its figures
            then carry the profiler's cost).
    """

    seed: int = 0
    trial: ReorientExperimentConfig = field(default_factory=ReorientExperimentConfig)
    profile: bool = False


class ReorientBench(Experiment[ReorientBenchConfig]):
    """Bare physics vs the full closed loop of the s1 trial, side by side in one process."""

    name = "reorient"
    summary = "s1 closed loop vs the bare physics step; controller tick p50 / p99"
    kind = "benchmark"
    metric_descriptions: ClassVar[Mapping[str, str]] = MappingProxyType(
        {
            "bare_step_us": "the rotation's first state stepped with its commands held",
            "bare_replay_step_us": "the rotation's own physics replayed bare, during the loop",
            "bare_replay_after_step_us": "the same replayed again after the loop, in one go",
            "closed_over_replay_ratio": "closed loop per step over its own physics replayed",
            "overhead_ratio": "closed loop per step over the held-commands bare step",
            "controller_tick_cpu_p99_us": "the tick's own CPU time (not other processes')",
        }
    )

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        parser.add_argument(
            "--profile",
            action="store_true",
            help="also write tick_profile.txt: cProfile of the rotation loop (slows it)",
        )

    def config_from_args(self, args: argparse.Namespace) -> ReorientBenchConfig:
        return ReorientBenchConfig(
            seed=args.seed,
            trial=ReorientExperimentConfig(seed=args.seed),
            profile=bool(getattr(args, "profile", False)),
        )

    def default_config(self) -> ReorientBenchConfig:
        return ReorientBenchConfig()

    def fast_config(self) -> ReorientBenchConfig:
        return ReorientBenchConfig(
            trial=ReorientExperimentConfig(angle_deg=3.0, rotation_time_limit_s=0.5)
        )

    def headline(self, config: ReorientBenchConfig) -> str:
        t = config.trial
        profiled = ", profiled (cProfile adds its cost)" if config.profile else ""
        return (
            f"bench reorient: one s1 trial ({t.object_name}, {t.angle_deg:g} deg), the "
            f"rotation loop timed beside the bare physics, seed {config.seed}{profiled}"
        )

    def run(self, config: ReorientBenchConfig, ctx: RunContext) -> Outcome:
        if not config.profile:
            return Outcome(metrics=bench_reorient(config.trial))
        path = ctx.out_dir / "tick_profile.txt"
        return Outcome(metrics=bench_reorient(config.trial, profile_to=path), artifacts=[path.name])

    def criteria(self, config: ReorientBenchConfig, outcome: Outcome) -> list[Criterion]:
        m = outcome.metrics
        return [
            budget_criterion("reorient", "controller_tick_p99_us", m),
            at_most(
                "closed_over_replay_ratio",
                m["closed_over_replay_ratio"],
                CLOSED_LOOP_RATIO_LIMIT,
                "the closed loop over its own physics replayed bare",
            ),
        ]


register(ReorientBench())
register(HapticBench())
register(SensorsBench())
