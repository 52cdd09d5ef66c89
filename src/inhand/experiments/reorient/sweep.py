"""``inhand sweep reorient``: s1 trials over the cartesian product of ``--param`` values.

Every grid point runs the same ``--trials N`` trials: trial ``i`` has reorient-suite's seed,
object draw and axis draw for the sweep's ``--seed`` (:func:`~.suite.suite_trials`), so points
differ only in the swept settings. Settings not swept are the suite's: a random object and a
random axis per trial, 20 deg, touch feedback. The trials run through
:func:`~inhand.experiments.parallel.map_trials` (``--workers``, ``--backend``), trial by trial
across the points, so a sweep cut short has the same trials at every point.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, ClassVar

from inhand.errors import ConfigError
from inhand.experiments.criteria import Criterion, at_most
from inhand.experiments.parallel import (
    ParallelConfig,
    add_parallel_arguments,
    default_workers,
    map_trials,
    parallel_from_args,
)
from inhand.experiments.skeleton import Experiment, Outcome, RunContext, check_seed
from inhand.experiments.sweep.grid import SweepParam, grid_points, marginal_rates, success_rate
from inhand.experiments.sweep.tables import RowFiles, write_csv

from .config import ReorientExperimentConfig
from .suite import SuiteConfig, mode_counts, suite_trials, trial_row
from .sweep_params import ROTATION_SPEED, apply_params, parse_param

__all__ = [
    "ReorientSweepConfig",
    "ReorientSweepExperiment",
    "SweepJob",
    "point_summaries",
    "sweep_jobs",
    "sweep_row",
]

SWEEP_ANGLE_DEG = 20.0
"""The rotation per trial unless ``angle_deg`` is swept, deg (reorient-suite's default)."""


@dataclass(frozen=True, kw_only=True)
class ReorientSweepConfig:
    """A sweep of s1 trials.

    Attributes:
        params: the swept settings (:func:`~.sweep_params.parse_param`), one grid axis each.
        trials: trials per grid point, 1 to 1000 (the same seeds at every point).
        seed: seed of the trials' draws (trial i uses seed*1000 + i, as in reorient-suite).
        parallel: how many trials run at once, and where; the rows do not depend on it.
    """

    params: tuple[SweepParam, ...]
    trials: int = 10
    seed: int = 0
    parallel: ParallelConfig = field(default_factory=ParallelConfig)

    def __post_init__(self) -> None:
        check_seed(self.seed)
        if not self.params:
            raise ConfigError("a sweep needs at least one --param NAME=V1,V2,...")
        names = [p.name for p in self.params]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ConfigError(f"--param {twice[0]} is given twice; give its values once")
        SuiteConfig(trials=self.trials, seed=self.seed)  # checks the trial count
        base = self.base_trials()[0]
        for point in grid_points(self.params):  # every point makes a valid trial
            self.point_config(base, point)

    def base_trials(self) -> list[ReorientExperimentConfig]:
        """Each trial before the swept settings: the suite's draw for seed and trial index."""
        suite = SuiteConfig(trials=self.trials, angle_deg=SWEEP_ANGLE_DEG, seed=self.seed)
        return suite_trials(suite)

    def point_config(
        self, base: ReorientExperimentConfig, point: tuple[int, ...]
    ) -> ReorientExperimentConfig:
        """``base`` at grid point ``point`` (one value index per parameter)."""
        return apply_params(base, list(zip(self.params, point, strict=True)))

    def cells(self, point: tuple[int, ...]) -> tuple[tuple[str, Any], ...]:
        """The row cells (parameter name, value) of grid point ``point``."""
        return tuple((p.name, p.cell(i)) for p, i in zip(self.params, point, strict=True))


@dataclass(frozen=True, kw_only=True)
class SweepJob:
    """One trial at one grid point (picklable: it goes to a worker).

    Attributes:
        point: the grid point's index.
        cells: the point's parameter values as (name, cell).
        trial: the trial's index (the same seed at every point).
        config: the trial's full config.
    """

    point: int
    cells: tuple[tuple[str, Any], ...]
    trial: int
    config: ReorientExperimentConfig


def sweep_jobs(config: ReorientSweepConfig) -> list[SweepJob]:
    """Every trial of the sweep, trial by trial across the grid points."""
    points = grid_points(config.params)
    return [
        SweepJob(point=k, cells=config.cells(pt), trial=i, config=config.point_config(base, pt))
        for i, base in enumerate(config.base_trials())
        for k, pt in enumerate(points)
    ]


def sweep_row(job: SweepJob) -> dict[str, Any]:
    """One trial's row: grid point, its parameter values, then reorient-suite's trial row."""
    return {"point": job.point, **dict(job.cells), **trial_row((job.trial, job.config))}


def point_summaries(
    config: ReorientSweepConfig, rows: list[dict[str, Any]]
) -> list[dict[str, Any]]:
    """Per grid point: its values and reorient-suite's counts (success rate, Wilson 95 %)."""
    base = config.base_trials()[0]
    out = []
    for k, pt in enumerate(grid_points(config.params)):
        angle = config.point_config(base, pt).angle_deg
        mine = [r for r in rows if r["point"] == k]
        out.append({"point": k, **dict(config.cells(pt)), **mode_counts(mine, angle)})
    return out


def _errored(rows: list[dict[str, Any]]) -> int:
    return sum(str(r["failure_reason"]).startswith("internal error") for r in rows)


_PARAM_HELP = (
    "a swept setting and its values, NAME=V1,V2,... (repeat for a grid): a field of the trial "
    "config (angle_deg, fingertip_sensor, ...), a nested one by dotted name "
    f"(controller.orientation_weight), {ROTATION_SPEED} (deg/s), object=random|NAME, "
    "axis=random|x|y|z|X:Y:Z, feedback=touch|none; vectors as X:Y:Z. Not swept: a random "
    f"object and axis per trial, angle_deg {SWEEP_ANGLE_DEG:g}, touch feedback"
)


class ReorientSweepExperiment(Experiment[ReorientSweepConfig]):
    """s1 trials over a grid of settings; success rate per point and per value."""

    name = "reorient-sweep"
    summary = "s1 over a grid of settings (--param NAME=V1,V2), N trials per point, success rates"
    metric_descriptions: ClassVar[Mapping[str, str]] = MappingProxyType(
        {
            "grid_points": "product of the parameters' value counts",
            "trials_per_point": "the same seeds at every point",
            "runs": "trials run (grid points x trials per point when complete)",
            "success_rate": "over every run, all points pooled",
            "errored_trials": "runs that ended in an internal error",
        }
    )

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument(
            "--param", action="append", metavar="NAME=V1,V2,...", default=None, help=_PARAM_HELP
        )
        p.add_argument("--trials", type=int, default=10, help="trials per grid point")
        add_parallel_arguments(p)

    def config_from_args(self, args: argparse.Namespace) -> ReorientSweepConfig:
        return ReorientSweepConfig(
            params=tuple(parse_param(t) for t in args.param or ()),
            trials=args.trials,
            seed=args.seed,
            parallel=parallel_from_args(args),
        )

    def default_config(self) -> ReorientSweepConfig:
        return ReorientSweepConfig(
            params=(parse_param(f"{ROTATION_SPEED}=2,5,10"),),
            parallel=ParallelConfig(workers=default_workers()),
        )

    def fast_config(self) -> ReorientSweepConfig:
        params = (parse_param(f"{ROTATION_SPEED}=5,10"), parse_param("angle_deg=2"))
        return ReorientSweepConfig(params=params, trials=1)

    def run(self, config: ReorientSweepConfig, ctx: RunContext) -> Outcome:
        rows: list[dict[str, Any]] = []
        outcome = Outcome(data=rows)
        ctx.keep(outcome)
        jobs = sweep_jobs(config)
        files = RowFiles(ctx.out_dir, "sweep")
        update = ctx.progress(len(jobs), "trial")
        every = max(1, len(jobs) // 200)  # the summary in the partial results, refreshed
        t0 = time.perf_counter()

        def keep(_: int, row: dict[str, Any]) -> None:  # rows arrive in job order
            rows.append(row)
            files.append(row)
            outcome.artifacts = files.names()
            if len(rows) % every == 0:
                outcome.metrics = self._metrics(config, rows, time.perf_counter() - t0)

        map_trials(sweep_row, jobs, config.parallel, on_result=keep, on_done=lambda: update(1))
        outcome.metrics = self._metrics(config, rows, time.perf_counter() - t0)
        files.write_parquet(rows)
        write_csv(ctx.out_dir / "sweep_points.csv", outcome.metrics["points"])
        outcome.artifacts = [*files.names(), "sweep_points.csv"]
        outcome.tables.append(("", *_points_table(config, outcome.metrics["points"])))
        return outcome

    @staticmethod
    def _metrics(
        config: ReorientSweepConfig, rows: list[dict[str, Any]], wall_s: float
    ) -> dict[str, Any]:
        return {
            "grid_points": len(grid_points(config.params)),
            "trials_per_point": config.trials,
            "runs": len(rows),
            "success_rate": success_rate(rows)["success_rate"],
            "errored_trials": _errored(rows),
            "wall_time_s": wall_s,
            "workers": config.parallel.workers,
            "backend": config.parallel.backend,
            "points": point_summaries(config, rows),
            "marginals": marginal_rates(rows, config.params),
        }

    def criteria(self, config: ReorientSweepConfig, outcome: Outcome) -> list[Criterion]:
        return [
            at_most(
                "errored_trials",
                outcome.metrics.get("errored_trials"),
                0,
                "every trial ran to its end (a missed goal is a result, an internal error not)",
            )
        ]

    def plots(self, config: ReorientSweepConfig, outcome: Outcome, out_dir: Path) -> list[str]:
        if not outcome.data:
            return []
        from inhand.experiments.sweep.figure import sweep_figure  # matplotlib only when plotting
        from inhand.viz.sweep import plot_sweep

        plot_sweep(
            sweep_figure(self.title(config), outcome.data, config.params), out_dir / "sweep.png"
        )
        return ["sweep.png"]

    @staticmethod
    def title(config: ReorientSweepConfig) -> str:
        """The figure's title: the sweep, its parameters, trials per point and seed."""
        names = " x ".join(p.name for p in config.params)
        pooled = ", each panel pooling the other parameters" if len(config.params) > 1 else ""
        return (
            f"reorient sweep over {names}\nsuccess rate, {config.trials} trials per point "
            f"(seed {config.seed}){pooled}"
        )

    def headline(self, config: ReorientSweepConfig) -> str:
        axes = " x ".join(f"{p.name} ({len(p.values)})" for p in config.params)
        points = len(grid_points(config.params))
        return (
            f"reorient-sweep: {axes} = {points} points x {config.trials} trials, seed {config.seed}"
        )


def _points_table(
    config: ReorientSweepConfig, points: list[dict[str, Any]]
) -> tuple[list[str], list[list[object]]]:
    names = [p.name for p in config.params]
    header = ["point", *names, "successes", "rate", "wilson 95 %", "not grasped", "dropped"]
    body = [
        [
            s["point"],
            *(s[n] for n in names),
            f"{s['successes']}/{s['trials']}",
            s["success_rate"],
            f"[{s['wilson95_low']:.2f}, {s['wilson95_high']:.2f}]",
            s["not_grasped"],
            s["dropped"],
        ]
        for s in points
    ]
    return header, body
