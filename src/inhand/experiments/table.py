"""Plain-text tables for the terminal: values as a person reads them, never Python reprs."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

__all__ = ["format_cell", "format_table", "unit_of"]

#: Name suffixes (the house writes units into metric names) and the unit they stand for;
#: the longest matching suffix wins.
_UNITS: dict[str, str] = {
    "_n_per_m": "N/m",
    "_mm_per_n": "mm/N",
    "_m_per_n": "m/N",
    "_mm_s": "mm/s",
    "_m_s": "m/s",
    "_deg_s": "deg/s",
    "_rad_s": "rad/s",
    "_mm": "mm",
    "_cm": "cm",
    "_m": "m",
    "_deg": "deg",
    "_rad": "rad",
    "_nm": "N m",
    "_n": "N",
    "_s": "s",
    "_ms": "ms",
    "_us": "us",
    "_hz": "Hz",
    "_pct": "%",
    "_percent": "%",
    "_g": "g",
    "_kg": "kg",
    "_px": "px",
}


def unit_of(name: str) -> str:
    """The unit a metric's name carries in its suffix ("" when none does)."""
    lower = name.lower()
    for suffix in sorted(_UNITS, key=len, reverse=True):
        if lower.endswith(suffix):
            return _UNITS[suffix]
    return ""


def _number(value: float) -> str:
    """4 significant digits; whole numbers (counts) without decimals."""
    if math.isnan(value):
        return "nan"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    size = abs(value)
    if size >= 1e4:
        return f"{value:.0f}"
    if size < 1e-3:
        return f"{value:.3e}"
    return f"{value:.4g}"


def format_cell(value: object) -> str:
    """A value as text: yes/no, "-" for none, numbers rounded, sequences as (a, b, c)."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    elif isinstance(value, np.generic):
        value = value.item()
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return _number(value)
    if isinstance(value, Mapping):
        return ", ".join(f"{k} {format_cell(v)}" for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return "(" + ", ".join(format_cell(v) for v in value) + ")"
    return str(value)


def format_table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """Columns aligned, a rule under the header."""
    cells = [[format_cell(v) for v in row] for row in rows]
    widths = [
        max(len(h), *(len(r[i]) for r in cells)) if cells else len(h) for i, h in enumerate(header)
    ]
    line = "  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))
    rule = "  ".join("-" * w for w in widths)
    body = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in cells]
    return "\n".join(row.rstrip() for row in [line, rule, *body])
