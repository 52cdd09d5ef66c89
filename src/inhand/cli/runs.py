"""``inhand runs [DIR]``: the past runs under a folder, read from their results.json files."""

from __future__ import annotations

import json
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from inhand.experiments.table import format_cell, format_table

__all__ = ["RunRow", "find_runs", "print_runs"]


@dataclass(frozen=True, kw_only=True)
class RunRow:
    """One past run as listed.

    Attributes:
        folder: the run's folder.
        experiment: the experiment's name.
        status: the run's status (``running`` for one still going or killed).
        started_at: the start time (ISO 8601 UTC; "" when the file predates the manifest).
        headline: the headline figure: the first missed criterion's name and value (a failed
            run that missed none: its reason), else the first criterion's, else the first
            numeric metric.
    """

    folder: Path
    experiment: str
    status: str
    started_at: str
    headline: str


_REASON_CHARS = 60


def _headline(doc: Mapping[str, Any]) -> str:
    """What the run's line says: the first criterion it missed, else (a failed run that missed
    none: the object left the hands, a fault) its reason, else its first criterion, else its
    first numeric metric."""
    criteria = [c for c in doc.get("criteria") or [] if isinstance(c, Mapping)]
    missed = [c for c in criteria if not c.get("passed")]
    reason = str(doc.get("failure_reason") or "")
    if not missed and doc.get("status") == "failed" and reason:
        cut = reason if len(reason) <= _REASON_CHARS else reason[: _REASON_CHARS - 3] + "..."
        return cut
    if criteria:
        c = (missed or criteria)[0]
        mark = "met" if c.get("passed") else "missed"
        return f"{c.get('name')} {format_cell(c.get('value'))} ({mark})"
    for name, value in (doc.get("metrics") or {}).items():
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return f"{name} {format_cell(value)}"
    return "-"


def _row(path: Path) -> RunRow | None:
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(doc, dict) or "experiment" not in doc or "status" not in doc:
        return None
    manifest = doc.get("manifest")
    if not isinstance(manifest, dict):
        manifest = {}
    return RunRow(
        folder=path.parent,
        experiment=str(doc["experiment"]),
        status=str(doc["status"]),
        started_at=str(manifest.get("started_at") or ""),
        headline=_headline(doc),
    )


def find_runs(root: Path) -> list[RunRow]:
    """Every run under ``root`` (its results.json files, any depth), oldest first."""
    rows = [r for p in root.rglob("results.json") if (r := _row(p)) is not None]
    return sorted(rows, key=lambda r: (r.started_at, str(r.folder)))


def print_runs(root: Path) -> int:
    """Print the runs under ``root`` as a table; 0, or 2 when ``root`` is not a folder."""
    if not root.is_dir():
        print(
            f"inhand: error: no runs folder {str(root)!r} (runs are written under out/)",
            file=sys.stderr,
        )
        return 2
    rows = find_runs(root)
    if not rows:
        print(f"no runs under {root}")
        return 0
    table = [
        [str(r.folder), r.experiment, r.status, r.started_at.replace("T", " ")[:19], r.headline]
        for r in rows
    ]
    print(format_table(["folder", "experiment", "status", "started (UTC)", "headline"], table))
    return 0
