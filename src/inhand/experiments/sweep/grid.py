"""A sweep's grid: parameters with their values, the cartesian product of them, and the success
rate with its Wilson interval per grid point and per value of each parameter.

A row is one trial's record (a mapping with a boolean ``success`` and one cell per swept
parameter, named after it); the grid itself knows nothing of what a trial is.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from inhand.errors import ConfigError
from inhand.experiments.results import wilson_interval

__all__ = [
    "MAX_GRID_POINTS",
    "SweepParam",
    "grid_points",
    "marginal_rates",
    "split_param_option",
    "success_rate",
]

MAX_GRID_POINTS = 1000
"""The most grid points one sweep may have (the product of the parameters' value counts)."""


@dataclass(frozen=True, kw_only=True)
class SweepParam:
    """One swept parameter.

    Attributes:
        name: its canonical name (a config field by dotted name, or a derived setting); it
            names its column in the rows.
        labels: its values as written on the command line, in order.
        values: the same values parsed to the setting's type.
    """

    name: str
    labels: tuple[str, ...]
    values: tuple[Any, ...]

    def __post_init__(self) -> None:
        if not self.labels:
            raise ConfigError(f"--param {self.name}: no values given")
        if len(self.labels) != len(self.values):
            raise ConfigError(
                f"--param {self.name}: {len(self.labels)} labels for {len(self.values)} values"
            )
        seen = [str(v) for v in self.values]
        twice = sorted({s for s in seen if seen.count(s) > 1})
        if twice:
            raise ConfigError(f"--param {self.name}: value {twice[0]!r} given twice")

    def cell(self, index: int) -> Any:
        """The row's cell for value ``index``: the value itself when it is a plain number,
        boolean or text, else its label (a tuple, an enum, None, 'random')."""
        value = self.values[index]
        if isinstance(value, (bool, int, float, str)):
            return value
        return self.labels[index]


def split_param_option(text: str) -> tuple[str, tuple[str, ...]]:
    """``NAME=V1,V2,...`` as (NAME, (V1, V2, ...)); ConfigError naming the text otherwise."""
    name, eq, values = text.partition("=")
    labels = tuple(v.strip() for v in values.split(","))
    if not eq or not name.strip() or not all(labels):
        raise ConfigError(
            f"--param {text!r} is not NAME=V1,V2,... (a name, '=', comma-separated values)"
        )
    return name.strip(), labels


def grid_points(params: Sequence[SweepParam]) -> list[tuple[int, ...]]:
    """Every grid point as the index of each parameter's value: the cartesian product, the
    first parameter varying slowest. ConfigError beyond :data:`MAX_GRID_POINTS`."""
    size = 1
    for p in params:
        size *= len(p.values)
    if size > MAX_GRID_POINTS:
        counts = " x ".join(str(len(p.values)) for p in params)
        raise ConfigError(
            f"the sweep has {size} grid points ({counts}); at most {MAX_GRID_POINTS} are allowed"
        )
    return list(itertools.product(*(range(len(p.values)) for p in params)))


def success_rate(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Trials, successes, the success rate and its Wilson 95 % interval over ``rows``."""
    k = sum(bool(r["success"]) for r in rows)
    lo, hi = wilson_interval(k, len(rows))
    return {
        "trials": len(rows),
        "successes": k,
        "success_rate": k / len(rows) if rows else 0.0,
        "wilson95_low": lo,
        "wilson95_high": hi,
    }


def marginal_rates(
    rows: Sequence[Mapping[str, Any]], params: Sequence[SweepParam]
) -> dict[str, list[dict[str, Any]]]:
    """Per parameter, per value (in the given order): the success rate over every row with that
    value, whatever the other parameters' values (the others marginalised out)."""
    out: dict[str, list[dict[str, Any]]] = {}
    for p in params:
        out[p.name] = [
            {"value": p.cell(i), **success_rate([r for r in rows if r[p.name] == p.cell(i)])}
            for i in range(len(p.values))
        ]
    return out
