"""The experiment registry: name -> how to configure it from the command line and run it."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from inhand.errors import ConfigError
from inhand.experiments.results import ExperimentResult

__all__ = ["REGISTRY", "ExperimentEntry", "get_experiment", "register"]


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


def _load_builtin() -> None:
    """Import the built-in experiments (each registers itself on import)."""
    from inhand.experiments.reorient import cli as _reorient_cli  # noqa: F401
