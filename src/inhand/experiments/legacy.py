"""Bridges for experiments and benchmarks not yet written on the skeleton (removed once ported).

An :class:`ExperimentEntry` is the former registration record (options, config, a run that writes
its own results); :func:`register` wraps it as a skeleton :class:`Experiment`, so it runs, writes
and prints like the ported ones. :func:`register_benchmark_function` does the same for a
benchmark function returning its figures.
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from inhand.experiments import registry
from inhand.experiments.results import ExperimentResult
from inhand.experiments.skeleton import Experiment, Outcome, RunContext

__all__ = ["ExperimentEntry", "register", "register_benchmark_function"]


@dataclass(frozen=True)
class ExperimentEntry:
    """The former registration record of an experiment."""

    name: str
    summary: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    from_args: Callable[[argparse.Namespace], Any]
    run: Callable[[Any, Path, bool], ExperimentResult]
    default_config: Callable[[], Any]


class _Wrapped(Experiment[Any]):
    def __init__(self, entry: ExperimentEntry) -> None:
        self.entry = entry
        self.name = entry.name  # type: ignore[misc]
        self.summary = entry.summary  # type: ignore[misc]

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        # former entries add their own --seed and --out: theirs replace the skeleton's
        for container in (parser, parser._optionals):
            container.conflict_handler = "resolve"
        self.entry.add_arguments(parser)

    def config_from_args(self, args: argparse.Namespace) -> Any:
        return self.entry.from_args(args)

    def default_config(self) -> Any:
        return self.entry.default_config()

    def run(self, config: Any, ctx: RunContext) -> Outcome:
        r = self.entry.run(config, ctx.out_dir, ctx.show_progress)
        return Outcome(
            metrics=r.metrics,
            failure_reason=r.failure_reason,
            object=r.object,
            artifacts=list(r.artifacts),
        )


def register(entry: ExperimentEntry) -> ExperimentEntry:
    """Register a former entry on the skeleton."""
    registry.register(_Wrapped(entry))
    return entry


@dataclass(frozen=True, kw_only=True)
class _BenchConfig:
    seed: int = 0


class _Bench(Experiment[_BenchConfig]):
    kind = "benchmark"

    def __init__(self, name: str, summary: str, target: str) -> None:
        self.name = name  # type: ignore[misc]
        self.summary = summary  # type: ignore[misc]
        self.target = target

    def config_from_args(self, args: argparse.Namespace) -> _BenchConfig:
        return _BenchConfig(seed=args.seed)

    def default_config(self) -> _BenchConfig:
        return _BenchConfig()

    def run(self, config: _BenchConfig, ctx: RunContext) -> Outcome:
        module, func = self.target.split(":")
        return Outcome(metrics=getattr(importlib.import_module(module), func)())


def register_benchmark_function(name: str, summary: str, target: str) -> None:
    """Register ``module:function`` (returning its figures) as a benchmark."""
    registry.register(_Bench(name, summary, target))
