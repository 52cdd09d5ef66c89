"""The experiment and benchmark registries: name -> a skeleton :class:`Experiment`.

Built-in experiments register themselves when their module is imported; the modules are listed in
:data:`BUILTIN_MODULES` and imported on first look-up, so ``import inhand`` stays light. A user's
own experiment is one :func:`register` call. A sweep (``inhand sweep NAME``) is an experiment
registered under the name of what it sweeps (:func:`register_sweep`).
"""

from __future__ import annotations

import importlib
from typing import Any

from inhand.errors import ConfigError
from inhand.experiments.skeleton import Experiment

__all__ = [
    "BENCHMARKS",
    "BUILTIN_MODULES",
    "EXPERIMENTS",
    "SWEEPS",
    "get_benchmark",
    "get_experiment",
    "get_sweep",
    "load_builtin",
    "register",
    "register_sweep",
    "unregister",
]

EXPERIMENTS: dict[str, Experiment[Any]] = {}
"""Registered experiments (``inhand run NAME``)."""
BENCHMARKS: dict[str, Experiment[Any]] = {}
"""Registered benchmarks (``inhand bench NAME``); their ``kind`` is "benchmark"."""
SWEEPS: dict[str, Experiment[Any]] = {}
"""Registered sweeps (``inhand sweep NAME``), by the name of what they sweep (``reorient``)."""

BUILTIN_MODULES: tuple[str, ...] = (
    "inhand.experiments.reorient.cli",
    "inhand.experiments.grasp.cli",
    "inhand.experiments.sensing.pose_filter",
    "inhand.experiments.sensing.dome_probe",
    "inhand.experiments.sensing.tactile_probe",
    "inhand.experiments.haptic.experiment",
    "inhand.experiments.haptic.ft_calibration",
    "inhand.experiments.visuotactile.experiment",
    "inhand.experiments.visuotactile.bench",
    "inhand.experiments.rigidity.experiment",
    "inhand.experiments.rigidity.bench",
    "inhand.experiments.threshold.experiment",
    "inhand.experiments.threshold.bench",
    "inhand.experiments.runtime_bench",
    "inhand.experiments.bench",
    "inhand.experiments.bench_all",
)
"""Modules that register the built-in experiments and benchmarks when imported."""


def _table(experiment: Experiment[Any]) -> dict[str, Experiment[Any]]:
    if experiment.kind not in ("experiment", "benchmark"):
        raise ConfigError(
            f"{experiment.name}: kind {experiment.kind!r} is not experiment/benchmark"
        )
    return BENCHMARKS if experiment.kind == "benchmark" else EXPERIMENTS


def register(experiment: Experiment[Any]) -> Experiment[Any]:
    """Add an experiment (or benchmark, by its ``kind``); a name may be registered once."""
    table = _table(experiment)
    if experiment.name in table:
        raise ConfigError(f"{experiment.kind} {experiment.name!r} is registered twice")
    table[experiment.name] = experiment
    return experiment


def register_sweep(target: str, experiment: Experiment[Any]) -> Experiment[Any]:
    """Add the sweep of ``target`` (``inhand sweep TARGET``); a target may be registered once."""
    if target in SWEEPS:
        raise ConfigError(f"sweep {target!r} is registered twice")
    SWEEPS[target] = experiment
    return experiment


def unregister(name: str, kind: str = "experiment") -> None:
    """Remove a registered entry (tests and notebooks that register their own)."""
    (BENCHMARKS if kind == "benchmark" else EXPERIMENTS).pop(name, None)


def load_builtin() -> None:
    """Import the built-in experiments (each registers itself on import)."""
    for module in BUILTIN_MODULES:
        importlib.import_module(module)


def _get(table: dict[str, Experiment[Any]], name: str, what: str) -> Experiment[Any]:
    load_builtin()
    if name not in table:
        raise ConfigError(f"unknown {what} {name!r}; available: {', '.join(sorted(table))}")
    return table[name]


def get_experiment(name: str) -> Experiment[Any]:
    """The experiment called ``name``; ConfigError listing the ones that exist."""
    return _get(EXPERIMENTS, name, "experiment")


def get_sweep(name: str) -> Experiment[Any]:
    """The sweep of ``name``; ConfigError listing the ones that exist."""
    return _get(SWEEPS, name, "sweep")


def get_benchmark(name: str) -> Experiment[Any]:
    """The benchmark called ``name``; ConfigError listing the ones that exist."""
    return _get(BENCHMARKS, name, "benchmark")
