"""Pass/fail criteria of a run: a value, the bar it must meet, and the verdict, all in results.json.

Every experiment states what "done" means for it as a list of :class:`Criterion`; the skeleton
writes them beside the metrics and a run whose criteria are not all met has status "failed".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

__all__ = ["Comparison", "Criterion", "at_least", "at_most", "is_true", "within"]

Comparison = Literal["<=", ">=", "==", "in"]
"""How a value is held against its bar: ``in`` takes a (low, high) bar, both ends included."""


@dataclass(frozen=True, kw_only=True)
class Criterion:
    """One judgement: ``value <comparison> bar``.

    Attributes:
        name: what is judged, usually a metric name with its unit.
        value: the measured value; None (not measured) or NaN never passes.
        bar: the threshold, or (low, high) for ``in``, in the value's unit.
        comparison: how value and bar compare.
        description: where the bar comes from (paper, issue), one line.
    """

    name: str
    value: float | bool | None
    bar: float | bool | tuple[float, float]
    comparison: Comparison
    description: str = ""

    @property
    def passed(self) -> bool:
        """Whether the value meets the bar."""
        v = self.value
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return False
        if self.comparison == "==":
            return bool(v == self.bar)
        if self.comparison == "in":
            lo, hi = self.bar  # type: ignore[misc]
            return bool(lo <= float(v) <= hi)
        bar = float(self.bar)  # type: ignore[arg-type]
        return bool(float(v) <= bar) if self.comparison == "<=" else bool(float(v) >= bar)

    def explain(self) -> str:
        """``name value <op> bar`` for a failure reason."""
        op = {"<=": "<=", ">=": ">=", "==": "==", "in": "in"}[self.comparison]
        return f"{self.name} {_fmt(self.value)} (needs {op} {_fmt(self.bar)})"

    def to_dict(self) -> dict[str, object]:
        """The JSON form (results.schema.json: criteria items)."""
        bar = list(self.bar) if isinstance(self.bar, tuple) else self.bar
        value = self.value
        if isinstance(value, float) and not math.isfinite(value):
            value = None
        return {
            "name": self.name,
            "value": value,
            "bar": bar,
            "comparison": self.comparison,
            "passed": self.passed,
            "description": self.description,
        }


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, tuple):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return str(value)


def at_most(name: str, value: float | None, bar: float, description: str = "") -> Criterion:
    """``value <= bar``."""
    return Criterion(
        name=name, value=_num(value), bar=bar, comparison="<=", description=description
    )


def at_least(name: str, value: float | None, bar: float, description: str = "") -> Criterion:
    """``value >= bar``."""
    return Criterion(
        name=name, value=_num(value), bar=bar, comparison=">=", description=description
    )


def within(
    name: str, value: float | None, low: float, high: float, description: str = ""
) -> Criterion:
    """``low <= value <= high``."""
    return Criterion(
        name=name, value=_num(value), bar=(low, high), comparison="in", description=description
    )


def is_true(name: str, value: bool | None, description: str = "") -> Criterion:
    """``value == True`` (a flag that must hold, e.g. ``not dropped``)."""
    v = None if value is None else bool(value)
    return Criterion(name=name, value=v, bar=True, comparison="==", description=description)


def _num(value: float | None) -> float | None:
    return None if value is None else float(value)
