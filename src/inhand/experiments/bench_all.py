"""``inhand bench all``: every method's benchmark in one run, each against its tick budget.

Runs the benchmarks of the methods that have landed one after another in this process (each
its default trial, or its short ``fast_config`` with ``--fast``), and judges each budget of
:mod:`inhand.experiments.budgets`. Writes ``bench_all.csv`` (one row per budget: the measured
figure, the budget, whether it holds, the bare physics step of the method's own world and the
tick's cost beside it) and ``bench_all.png``. A benchmark that fails is reported in its row and
the others still run.
"""

from __future__ import annotations

import argparse
import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from inhand.errors import ConfigError, InHandError
from inhand.experiments.budgets import BUDGETS, budget_criterion
from inhand.experiments.criteria import Criterion
from inhand.experiments.registry import get_benchmark, register
from inhand.experiments.skeleton import Experiment, Outcome, RunContext, check_seed
from inhand.viz.bench import BudgetBar, plot_bench_all

__all__ = ["BenchAll", "BenchAllConfig"]

METHOD_BENCHES = tuple(dict.fromkeys(b.bench for b in BUDGETS))
"""The benchmarks with a budget, in the papers' order."""

#: The figure of each benchmark that says what its controller costs beside the bare physics
#: of one control period of its world (s5's tracker: beside one physics step).
_OVER_PHYSICS = {
    "reorient": "tick_over_physics_ratio",
    "visuotactile": "tick_over_physics_ratio",
    "rigidity": "tick_over_physics_ratio",
    "threshold": "tick_over_physics_ratio",
    "haptic": "tracker_over_step_ratio",
}


@dataclass(frozen=True, kw_only=True)
class BenchAllConfig:
    """Which benchmarks run, and how long.

    Attributes:
        seed: the seed of every benchmark's trial.
        benches: the benchmarks, a subset of :data:`METHOD_BENCHES`.
        fast: each benchmark's short setting (a smoke run) instead of its default trial.
    """

    seed: int = 0
    benches: tuple[str, ...] = METHOD_BENCHES
    fast: bool = False

    def __post_init__(self) -> None:
        check_seed(self.seed)
        unknown = [b for b in self.benches if b not in METHOD_BENCHES]
        if unknown or not self.benches:
            raise ConfigError(
                f"benches must be some of {', '.join(METHOD_BENCHES)}, got {list(self.benches)}"
            )


def _bench_config(name: str, seed: int, fast: bool) -> Any:
    bench = get_benchmark(name)
    if fast:
        return bench.fast_config()
    return bench.config_from_args(argparse.Namespace(seed=seed))


class BenchAll(Experiment[BenchAllConfig]):
    """Every method's controller tick and cost in one run, each against its budget."""

    name = "all"
    summary = "every method's benchmark in one run: tick p50 / p99 against its budget, a table"
    kind = "benchmark"

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        parser.add_argument(
            "--only",
            default=",".join(METHOD_BENCHES),
            help="comma-separated benchmarks to run",
        )
        parser.add_argument(
            "--fast", action="store_true", help="each benchmark's short smoke setting"
        )

    def config_from_args(self, args: argparse.Namespace) -> BenchAllConfig:
        names = tuple(n.strip() for n in str(args.only).split(",") if n.strip())
        return BenchAllConfig(seed=args.seed, benches=names, fast=args.fast)

    def default_config(self) -> BenchAllConfig:
        return BenchAllConfig()

    def fast_config(self) -> BenchAllConfig:
        return BenchAllConfig(fast=True, benches=("threshold", "haptic"))

    def run(self, config: BenchAllConfig, ctx: RunContext) -> Outcome:
        metrics: dict[str, Any] = {}
        failures: list[str] = []
        for name in config.benches:
            bench = get_benchmark(name)
            print(f"bench {name} ...", flush=True)
            try:
                outcome = bench.run(_bench_config(name, config.seed, config.fast), ctx)
            except InHandError as exc:  # reported in its row; the others still run
                failures.append(f"{name}: {exc}")
                metrics[name] = {"failure": str(exc)}
            else:
                metrics[name] = dict(outcome.metrics)
            ctx.keep(Outcome(metrics=dict(metrics)))
        rows = _rows(metrics)
        _write_csv(rows, ctx.out_dir / "bench_all.csv")
        table = [
            [r["method"], r["metric"], _fmt(r["value_us"]), _fmt(r["budget_us"]),
             "yes" if r["holds"] else "no", _fmt(r["bare_step_us"]), _fmt(r["over_physics"])]
            for r in rows
        ]  # fmt: skip
        header = ["method", "figure", "us", "budget us", "holds", "bare step us", "over physics"]
        return Outcome(
            metrics=metrics,
            failure_reason="; ".join(failures),
            data=rows,
            tables=[("budgets", header, table)],
            artifacts=["bench_all.csv"],
        )

    def criteria(self, config: BenchAllConfig, outcome: Outcome) -> list[Criterion]:
        out = []
        for b in BUDGETS:
            if b.bench in config.benches:
                c = budget_criterion(b.bench, b.metric, outcome.metrics.get(b.bench, {}))
                out.append(Criterion(name=f"{b.bench}.{b.metric}", value=c.value, bar=c.bar,
                                     comparison=c.comparison, description=b.method))  # fmt: skip
        return out

    def plots(self, config: BenchAllConfig, outcome: Outcome, out_dir: Path) -> list[str]:
        rows = outcome.data if isinstance(outcome.data, list) else []
        bars = [
            BudgetBar(r["method"], r["value_us"], r["budget_us"], r["over_physics"])
            for r in rows
            if math.isfinite(r["value_us"])
        ]
        if not bars:
            return []
        what = "fast settings" if config.fast else "default trials"
        plot_bench_all(bars, out_dir / "bench_all.png", title=f"inhand bench all ({what})")
        return ["bench_all.png"]

    def headline(self, config: BenchAllConfig) -> str:
        what = "fast settings" if config.fast else "default trials"
        return f"bench all: {', '.join(config.benches)} ({what}), seed {config.seed}"


def _number(metrics: dict[str, Any], key: str) -> float:
    v = metrics.get(key)
    return float(v) if isinstance(v, (int, float)) else math.nan


def _rows(metrics: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per budget of a benchmark that ran."""
    rows = []
    for b in BUDGETS:
        m = metrics.get(b.bench)
        if m is None:
            continue
        value = _number(m, b.metric)
        rows.append(
            {
                "method": b.method,
                "bench": b.bench,
                "metric": b.metric,
                "value_us": value,
                "budget_us": b.budget_us,
                "period_ms": b.period_s * 1e3,
                "holds": bool(value <= b.budget_us),
                "bare_step_us": _number(m, "bare_step_us"),
                "over_physics": _number(m, _OVER_PHYSICS[b.bench]),
                "closed_loop_over_bare": _number(m, "overhead_ratio"),
                "failure": m.get("failure", ""),
            }
        )
    return rows


def _write_csv(rows: list[dict[str, Any]], path: Path) -> None:
    fields = ["method", "bench", "metric", "value_us", "budget_us", "period_ms", "holds",
              "bare_step_us", "over_physics", "closed_loop_over_bare", "failure"]  # fmt: skip
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)


def _fmt(v: float) -> str:
    return "-" if not math.isfinite(v) else (f"{v:.0f}" if abs(v) >= 100 else f"{v:.3g}")


register(BenchAll())
