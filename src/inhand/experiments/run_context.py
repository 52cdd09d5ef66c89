"""What the skeleton hands a run and takes back: :class:`RunContext` (the output folder,
progress bars, a place for partial results), :class:`Progress` and :class:`Outcome`.
Re-exported by :mod:`inhand.experiments.skeleton`."""

from __future__ import annotations

import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

__all__ = ["Outcome", "Progress", "RunContext"]


@dataclass
class Outcome:
    """What an experiment's run hands back to the skeleton.

    Attributes:
        metrics: named figures, units in the names (written under ``metrics``).
        failure_reason: why the procedure itself failed ("" when it completed); a missed
            criterion need not be repeated here, the skeleton names it.
        object: ground truth of the object, for the record (never shown to a controller).
        data: the experiment's own payload for its criteria and plots.
        tables: extra tables printed in the summary: (title, header, rows).
        artifacts: files the run itself wrote into the output folder (relative names).
    """

    metrics: Mapping[str, Any] = field(default_factory=dict)
    failure_reason: str = ""
    object: Mapping[str, Any] = field(default_factory=dict)
    data: Any = None
    tables: list[tuple[str, Sequence[str], Sequence[Sequence[Any]]]] = field(default_factory=list)
    artifacts: list[str] = field(default_factory=list)


class Progress:
    """One progress bar: ``progress(n)`` adds ``n`` done; :meth:`set_total` corrects the total
    when the run learns what it will take."""

    def __init__(self, bar: tqdm) -> None:
        self._bar = bar

    def __call__(self, n: float = 1) -> None:
        bar = self._bar
        if bar.total is not None and bar.n + n > bar.total:  # past the estimate: grow, not overflow
            bar.total = bar.n + n
        bar.update(n)

    @property
    def total(self) -> float:
        """The bar's total, in its unit."""
        return float(self._bar.total or 0.0)

    def set_total(self, total: float) -> None:
        """The expected total from now on (not below what is already done)."""
        self._bar.total = max(total, self._bar.n)
        self._bar.refresh()


class RunContext:
    """What the skeleton gives a run: where to write, progress bars, a place for partials.

    Attributes:
        out_dir: the output folder (exists and is writable).
        show_progress: whether progress bars are drawn (stderr is a terminal).
    """

    def __init__(self, out_dir: Path, show_progress: bool) -> None:
        self.out_dir = out_dir
        self.show_progress = show_progress
        self.kept: Outcome | None = None
        self._bars: list[tqdm] = []

    def progress(
        self, total: float, unit: str, desc: str = "", *, estimate: float | None = None
    ) -> Progress:
        """A progress bar on stderr; call the returned :class:`Progress` with each step done.

        Args:
            total: the most the run can take (e.g. its time limit), in ``unit``.
            unit: what is counted ("sim s", "trial").
            desc: a label before the bar.
            estimate: what the run is expected to take, when the experiment knows it: the
                bar's total, so its remaining time is right (grown if the run goes past it).
        """
        fmt = "{l_bar}{bar}| {n:.1f}/{total:.1f} " + unit + " [{elapsed}<{remaining}]"
        shown = total if estimate is None else min(estimate, total)
        bar = tqdm(
            total=shown,
            unit=unit,
            desc=desc or None,
            disable=not self.show_progress,
            leave=False,
            file=sys.stderr,
            bar_format=fmt if isinstance(shown, float) else None,
        )
        self._bars.append(bar)
        return Progress(bar)

    def keep(self, outcome: Outcome) -> None:
        """Hand over what the run has so far: written as partial results if the run dies."""
        self.kept = outcome

    def close(self) -> None:
        """Close every progress bar."""
        for bar in self._bars:
            bar.close()
        self._bars.clear()
