"""What a sweep's figure draws, from its rows: the success rate at each value of each parameter,
the others pooled (:func:`~inhand.experiments.sweep.grid.marginal_rates`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from inhand.experiments.sweep.grid import SweepParam, marginal_rates
from inhand.viz.sweep import SweepFigure, SweepPanel

__all__ = ["sweep_figure"]


def _numeric(values: Sequence[Any]) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def sweep_figure(
    title: str, rows: Sequence[Mapping[str, Any]], params: Sequence[SweepParam]
) -> SweepFigure:
    """One panel per parameter: its values on a numeric axis when they are all numbers (else as
    categories), the success rate and Wilson 95 % interval of the rows at each."""
    rates = marginal_rates(rows, params)
    panels = []
    for p in params:
        cells = rates[p.name]
        panels.append(
            SweepPanel(
                parameter=p.name,
                labels=p.labels,
                x=tuple(float(v) for v in p.values) if _numeric(p.values) else None,
                rates=tuple(c["success_rate"] for c in cells),
                low=tuple(c["wilson95_low"] for c in cells),
                high=tuple(c["wilson95_high"] for c in cells),
                trials=tuple(c["trials"] for c in cells),
            )
        )
    return SweepFigure(title=title, panels=tuple(panels))
