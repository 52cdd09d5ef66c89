"""A sweep's table on disk: CSV and JSON lines streamed one row at a time, Parquet at the end when
pyarrow is installed (it is not a dependency of inhand).

Every row is appended as soon as it arrives, so a sweep cut short keeps every row it finished;
the column set is the first row's (every row of a sweep has the same keys).
"""

from __future__ import annotations

import csv
import importlib
import importlib.util
import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from inhand.errors import ConfigError
from inhand.experiments.results import to_jsonable, write_atomic

__all__ = ["RowFiles", "parquet_available", "write_csv"]


def parquet_available() -> bool:
    """Whether pyarrow can be imported (then the table is also written as Parquet)."""
    return importlib.util.find_spec("pyarrow") is not None


def _csv_cell(value: Any) -> Any:
    return "" if value is None else value


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> Path:
    """Write ``rows`` (the first row's keys as the header) to ``path``, atomically."""
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(rows[0]) if rows else [])
    writer.writeheader()
    writer.writerows({k: _csv_cell(v) for k, v in r.items()} for r in rows)
    return write_atomic(path, text.getvalue())


class RowFiles:
    """``<stem>.csv`` and ``<stem>.jsonl`` in a run folder, one row appended at a time."""

    def __init__(self, out_dir: Path, stem: str) -> None:
        self.csv_path = out_dir / f"{stem}.csv"
        self.jsonl_path = out_dir / f"{stem}.jsonl"
        self._parquet_path = out_dir / f"{stem}.parquet"
        self._columns: list[str] | None = None

    def append(self, row: Mapping[str, Any]) -> None:
        """Add ``row`` to both files (the first row also writes the CSV header)."""
        first = self._columns is None
        if self._columns is None:
            self._columns = list(row)
        elif list(row) != self._columns:
            raise ConfigError(f"row columns {list(row)} differ from the table's {self._columns}")
        with self.csv_path.open("a", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=self._columns)
            if first:
                writer.writeheader()
            writer.writerow({k: _csv_cell(v) for k, v in row.items()})
        with self.jsonl_path.open("a") as fh:
            fh.write(json.dumps(to_jsonable(dict(row)), allow_nan=False) + "\n")

    def names(self) -> list[str]:
        """The files written so far (file names)."""
        paths = (self.csv_path, self.jsonl_path, self._parquet_path)
        return [p.name for p in paths if p.exists()]

    def write_parquet(self, rows: Sequence[Mapping[str, Any]]) -> bool:
        """Write every row as ``<stem>.parquet`` when pyarrow is installed; whether it was."""
        if not rows or not parquet_available():
            return False
        pa = importlib.import_module("pyarrow")  # optional: not a dependency, not typed here
        pq = importlib.import_module("pyarrow.parquet")
        table = pa.Table.from_pylist([to_jsonable(dict(r)) for r in rows])
        pq.write_table(table, self._parquet_path)
        return True
