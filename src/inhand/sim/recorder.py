"""The recorder: one row per control tick, stacked into arrays for metrics, plots and files."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

__all__ = ["Recorder"]


class Recorder:
    """Collects rows of named scalars / small arrays; keys may appear or vanish between rows."""

    def __init__(self) -> None:
        self._rows: list[dict[str, object]] = []

    def __len__(self) -> int:
        return len(self._rows)

    def __contains__(self, key: object) -> bool:
        return any(key in r for r in self._rows)

    def record(self, row: Mapping[str, object]) -> None:
        """Append one row (values are copied)."""
        self._rows.append(
            {k: np.array(v, copy=True) if isinstance(v, np.ndarray) else v for k, v in row.items()}
        )

    def column(self, key: str) -> NDArray[np.float64]:
        """One key over every row, stacked; rows without the key give NaN of the right shape."""
        present = [r[key] for r in self._rows if key in r]
        if not present:
            raise KeyError(f"no row recorded {key!r}; recorded keys: {sorted(self.keys())}")
        shape = np.asarray(present[0], dtype=float).shape
        fill = np.full(shape, np.nan)
        return np.array([np.asarray(r.get(key, fill), dtype=float) for r in self._rows])

    def strings(self, key: str) -> list[str]:
        """A string-valued key over every row ("" where absent)."""
        return [str(r.get(key, "")) for r in self._rows]

    def keys(self) -> set[str]:
        """Every key that appears in some row."""
        out: set[str] = set()
        for r in self._rows:
            out.update(r)
        return out

    def save_npz(self, path: Path) -> None:
        """Write every numeric column to a compressed .npz file."""
        arrays = {}
        for k in sorted(self.keys()):
            try:
                arrays[k] = self.column(k)
            except (TypeError, ValueError):
                arrays[k] = np.array(self.strings(k))
        np.savez_compressed(path, **arrays)  # type: ignore[arg-type]
