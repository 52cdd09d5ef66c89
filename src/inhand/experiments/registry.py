"""The experiment registry: name -> how to configure it from the command line and run it."""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from inhand.errors import ConfigError
from inhand.experiments.results import ExperimentResult

__all__ = [
    "BENCHMARKS",
    "REGISTRY",
    "ExperimentEntry",
    "get_benchmark",
    "get_experiment",
    "register",
]


@dataclass(frozen=True)
class ExperimentEntry:
    """One registered experiment.

    Attributes:
        name: the name users type (``inhand run NAME``).
        summary: one line for ``inhand list``.
        add_arguments: adds the experiment's options to an argparse parser.
        from_args: builds the validated config from parsed options (raises ConfigError).
        run: runs a config into an output folder, showing progress when asked; returns the
            result that was written.
        default_config: the config used when no option is given.
    """

    name: str
    summary: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    from_args: Callable[[argparse.Namespace], Any]
    run: Callable[[Any, Path, bool], ExperimentResult]
    default_config: Callable[[], Any]


REGISTRY: dict[str, ExperimentEntry] = {}


def register(entry: ExperimentEntry) -> ExperimentEntry:
    """Add an experiment to the registry (names are unique)."""
    if entry.name in REGISTRY:
        raise ConfigError(f"experiment {entry.name!r} is registered twice")
    REGISTRY[entry.name] = entry
    return entry


def get_experiment(name: str) -> ExperimentEntry:
    """The experiment called ``name``; ConfigError listing the ones that exist."""
    _load_builtin()
    if name not in REGISTRY:
        raise ConfigError(f"unknown experiment {name!r}; available: {', '.join(sorted(REGISTRY))}")
    return REGISTRY[name]


BUILTIN_MODULES: tuple[str, ...] = (
    "inhand.experiments.reorient.cli",
    "inhand.experiments.sensing.pose_filter",
    "inhand.experiments.sensing.dome_probe",
    "inhand.experiments.sensing.tactile_probe",
    "inhand.experiments.haptic.cli",
    "inhand.experiments.haptic.ft_calibration",
)
"""Modules that register the built-in experiments when imported (one line per experiment family)."""


def _load_builtin() -> None:
    """Import the built-in experiments (each registers itself on import)."""
    for module in BUILTIN_MODULES:
        importlib.import_module(module)


BENCHMARKS: dict[str, str] = {
    "reorient": "inhand.experiments.bench:bench_reorient",
    "haptic": "inhand.experiments.haptic.bench:bench_haptic",
    "sensors": "inhand.experiments.sensing.bench:bench_sensors",
}
"""Benchmark name -> ``module:function`` returning its figures; imported only when run."""


def get_benchmark(name: str) -> Callable[[], dict[str, float]]:
    """The benchmark function called ``name``; ConfigError listing those that exist."""
    if name not in BENCHMARKS:
        raise ConfigError(f"unknown benchmark {name!r}; available: {', '.join(sorted(BENCHMARKS))}")
    module_name, func_name = BENCHMARKS[name].split(":")
    func: Callable[[], dict[str, float]] = getattr(importlib.import_module(module_name), func_name)
    return func
