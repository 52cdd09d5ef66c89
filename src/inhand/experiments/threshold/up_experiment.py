"""``inhand up threshold`` on the skeleton: the four nodes of :mod:`.up` run into a fresh folder
like every run (``out/up-threshold/<YYYYmmdd-HHMMSS>`` by default, or ``--out`` new, empty or an
earlier run's), which holds ``results.json`` (config, manifest, the plant's summary as metrics,
the s4 criteria) beside the plant's ``up_summary.json``, so ``inhand runs`` lists it; Ctrl-C
stops every node and marks the run interrupted.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, ClassVar

from inhand.experiments.criteria import Criterion, is_true
from inhand.experiments.skeleton import Experiment, Outcome, RunContext

from .config import ThresholdRunConfig
from .metrics import METRIC_MEANINGS
from .nodes import NODE_NAMES, UpTimings
from .up import BusKind, UpOptions, run_up

__all__ = ["UP_NAME", "ThresholdUp", "UpRunConfig"]

UP_NAME = "up-threshold"
"""The run's experiment name (and the folder under ``out/`` its runs go to)."""


@dataclass(frozen=True, kw_only=True)
class UpRunConfig:
    """One ``inhand up threshold`` run.

    Attributes:
        trial: the s4 trial (object, seed, thresholds, motion).
        bus: ``"zenoh"`` (one process per node, loopback) or ``"inproc"`` (threads).
        duration_s: the plant ends the run after this much simulated time, s.
        network: a network file (docs/runtime.md), or None (loopback, any sender).
        timings: the nodes' periods and limits.
        wall_limit_s: every node is stopped after this much wall time, s (None: 60 s + 4 x
            ``duration_s``).
    """

    trial: ThresholdRunConfig = field(default_factory=ThresholdRunConfig)
    bus: BusKind = "zenoh"
    duration_s: float = 30.0
    network: str | None = None
    timings: UpTimings = field(default_factory=UpTimings)
    wall_limit_s: float | None = None

    def __post_init__(self) -> None:
        self.options(Path("."))  # UpOptions checks the bus and the duration

    @property
    def seed(self) -> int:
        """The trial's seed."""
        return self.trial.seed

    def options(self, out: Path) -> UpOptions:
        """The nodes' options, writing into ``out``."""
        return UpOptions(
            bus=self.bus,
            duration_s=self.duration_s,
            out=out,
            network=Path(self.network) if self.network else None,
            timings=self.timings,
            wall_limit_s=self.wall_limit_s,
        )


def _summary(out: Path) -> dict[str, Any]:
    """The plant's ``up_summary.json`` in ``out`` ({} when it wrote none)."""
    try:
        doc = json.loads((out / "up_summary.json").read_text())
    except (OSError, ValueError):
        return {}
    return doc if isinstance(doc, dict) else {}


class ThresholdUp(Experiment[UpRunConfig]):
    """The plant, sensor, finger and arm controllers of s4 Fig. 7 as separate nodes."""

    name = UP_NAME
    summary = "s4's plant, sensor, finger and arm controllers as four nodes (inhand up threshold)"
    metric_descriptions: ClassVar[Mapping[str, str]] = MappingProxyType(
        {
            "ended": "why the plant ended the run",
            "t_s": "simulated time at the end",
            **{k: METRIC_MEANINGS[k] for k in ("completed", "peak_force_n", "crush_force_n")},
            **{k: METRIC_MEANINGS[k] for k in ("hardness", "hardness_true")},
        }
    )

    def config_from_args(self, args: argparse.Namespace) -> UpRunConfig:
        """From the ``inhand up threshold`` options."""
        return UpRunConfig(
            trial=ThresholdRunConfig(
                object_name=args.object, seed=args.seed, threshold_on=args.threshold_on
            ),
            bus=args.bus,
            duration_s=args.duration,
            network=args.network,
        )

    def default_config(self) -> UpRunConfig:
        return UpRunConfig()

    def fast_config(self) -> UpRunConfig:
        return UpRunConfig(bus="inproc", duration_s=1.0)

    def run(self, config: UpRunConfig, ctx: RunContext) -> Outcome:
        try:
            summary = run_up(config.trial, config.options(ctx.out_dir))
        except KeyboardInterrupt:  # every node stopped: keep what the plant wrote
            kept = self._outcome(ctx, _summary(ctx.out_dir))
            kept.failure_reason = ""  # the reason is the interruption
            ctx.keep(kept)
            raise
        return self._outcome(ctx, summary)

    def _outcome(self, ctx: RunContext, summary: Mapping[str, Any]) -> Outcome:
        metrics = {k: v for k, v in summary.items() if k != "object"}
        obj = summary.get("object")
        completed = bool(summary.get("completed"))
        return Outcome(
            metrics=metrics,
            failure_reason="" if completed else f"the run ended: {summary.get('ended')}",
            object=obj if isinstance(obj, dict) else {},
            artifacts=["up_summary.json"] if (ctx.out_dir / "up_summary.json").exists() else [],
        )

    def criteria(self, config: UpRunConfig, outcome: Outcome) -> list[Criterion]:
        m = outcome.metrics
        return [
            is_true("not crushed", not m.get("crushed", True), "the object is never crushed"),
            is_true("not dropped", not m.get("dropped", True), "the object is never dropped"),
            is_true("hardness correct", bool(m.get("hardness_correct")), "the first touch"),
            is_true("motion completed", bool(m.get("completed")), "grasped, lifted, moved"),
        ]

    def headline(self, config: UpRunConfig) -> str:
        t = config.trial
        how = "processes over zenoh" if config.bus == "zenoh" else "threads on an in-process bus"
        return (
            f"up threshold: {t.object_name}, {len(NODE_NAMES)} nodes as {how}, thresholds on "
            f"{t.threshold_on}, time limit {config.duration_s:g} s, seed {t.seed}"
        )
