"""One validation helper for frozen configs: named fields checked in ``__post_init__``.

Every message names the config, the field, what is allowed and what was given, e.g.
``GraspConfig.settle_time_s must be finite and > 0, got -1.0``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable

from inhand.errors import ConfigError

__all__ = ["check_fields", "check_int"]


def _number(value: object) -> float | None:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return None
    return float(value)


def check_fields(
    config: object,
    *,
    positive: Iterable[str] = (),
    non_negative: Iterable[str] = (),
    finite: Iterable[str] = (),
    owner: str | None = None,
) -> None:
    """ConfigError unless each named field of ``config`` is a finite number that is > 0
    (``positive``), >= 0 (``non_negative``) or anything (``finite``). A field whose value is
    None is skipped (optional settings)."""
    who = owner or type(config).__name__
    rules = (
        (positive, lambda v: v > 0, "finite and > 0"),
        (non_negative, lambda v: v >= 0, "finite and >= 0"),
        (finite, lambda v: True, "finite"),
    )
    for names, ok, what in rules:
        for name in names:
            value = getattr(config, name)
            if value is None:
                continue
            v = _number(value)
            if v is None or not math.isfinite(v) or not ok(v):
                raise ConfigError(f"{who}.{name} must be {what}, got {value!r}")


def check_int(config: object, name: str, *, minimum: int, owner: str | None = None) -> None:
    """ConfigError unless the field is an integer (not a bool) >= ``minimum``."""
    value = getattr(config, name)
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        who = owner or type(config).__name__
        raise ConfigError(f"{who}.{name} must be an integer >= {minimum}, got {value!r}")
