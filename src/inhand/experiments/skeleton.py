"""One skeleton runs every experiment and benchmark.

An experiment supplies only what is its own: its options and config, its run (which returns an
:class:`Outcome` with metrics), its criteria and its plots. The skeleton owns the rest:

- the output folder, fresh for every run (:mod:`inhand.experiments.run_folder`: a timestamped
  folder by default, a named one new, empty or an earlier run's, cleared), and the seed;
- the header (headline, output folder), printed and flushed before the run starts;
- ``results.json``, written atomically: with status ``running`` before the run starts (config
  echo, manifest), then the final document (metrics, criteria with value / bar / pass, status,
  failure reason, versions, the manifest with end time and files) in the published schema
  (:mod:`inhand.experiments.schema`);
- progress bars on stderr (:meth:`RunContext.progress`), closed however the run ends;
- failure: an exception writes partial results (whatever the run handed to
  :meth:`RunContext.keep`), its plots when they can be drawn, and ``error.log`` with the
  traceback (status ``error``); Ctrl-C does the same with status ``interrupted``;
- the printed summary: metrics table (with units and meanings), criteria table, status, files
  written;
- the interactive viewer (``--viewer``): a :class:`~inhand.viz.viewer.LiveViewer` set as the
  run's :mod:`world watcher <inhand.sim.watch>`, so every world the run builds in this process is
  shown as it steps; without a display one line says so and the run goes on without it.

The CLI maps the status to the exit code (:func:`exit_code`).
"""

from __future__ import annotations

import abc
import argparse
import sys
import time
import traceback
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Generic, TypeVar

import numpy as np

from inhand.errors import ConfigError
from inhand.experiments.criteria import Criterion
from inhand.experiments.manifest import RunManifest
from inhand.experiments.results import ExperimentResult, write_atomic
from inhand.experiments.run_context import Outcome, Progress, RunContext
from inhand.experiments.run_folder import claim_out_dir
from inhand.experiments.table import format_cell, format_table, unit_of
from inhand.sim.watch import watching
from inhand.viz.viewer import LiveViewer

__all__ = [
    "Experiment",
    "Outcome",
    "Progress",
    "RunContext",
    "RunReport",
    "check_seed",
    "exit_code",
    "run_experiment",
]

ConfigT = TypeVar("ConfigT")

_EXIT_CODES = {"running": 1, "ok": 0, "failed": 0, "error": 1, "interrupted": 130}


def exit_code(status: str) -> int:
    """The CLI's exit status for a run's status: 0 completed (met or missed its goal), 1 internal
    error, 130 interrupted (Ctrl-C)."""
    return _EXIT_CODES[status]


def check_seed(seed: object) -> int:
    """The seed as an int >= 0; ConfigError naming the bad value otherwise."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"seed must be an integer >= 0, got {seed!r}")
    return seed


class Experiment(abc.ABC, Generic[ConfigT]):
    """An experiment (or benchmark) as the skeleton runs it.

    Subclasses set ``name`` and ``summary`` and implement :meth:`add_arguments`,
    :meth:`config_from_args`, :meth:`default_config` and :meth:`run`; :meth:`criteria`,
    :meth:`plots` and :meth:`headline` have defaults. The config must have a ``seed`` field.
    """

    name: ClassVar[str]
    summary: ClassVar[str]
    kind: ClassVar[str] = "experiment"
    metric_descriptions: ClassVar[Mapping[str, str]] = {}
    """What a metric means, one short line per name, shown beside it in the summary."""

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        """Add the experiment's own options (``--seed`` and ``--out`` are the skeleton's)."""

    @abc.abstractmethod
    def config_from_args(self, args: argparse.Namespace) -> ConfigT:
        """The validated config from parsed options (ConfigError naming a bad value)."""

    @abc.abstractmethod
    def default_config(self) -> ConfigT:
        """The config used when no option is given."""

    @abc.abstractmethod
    def run(self, config: ConfigT, ctx: RunContext) -> Outcome:
        """Run the experiment; expected failures go in ``Outcome.failure_reason``."""

    def criteria(self, config: ConfigT, outcome: Outcome) -> Sequence[Criterion]:
        """The pass/fail judgements of a completed run (none by default)."""
        return ()

    def plots(self, config: ConfigT, outcome: Outcome, out_dir: Path) -> list[str]:
        """Write the plots into ``out_dir``; return their file names."""
        return []

    def headline(self, config: ConfigT) -> str:
        """The summary's first line."""
        return f"{self.name}: seed {getattr(config, 'seed', 0)}"

    def fast_config(self) -> ConfigT:
        """A short setting of this experiment for smoke tests (default: the default config)."""
        return self.default_config()


@dataclass(frozen=True)
class RunReport:
    """A finished run: the result written and where."""

    result: ExperimentResult
    out_dir: Path
    outcome: Outcome | None

    @property
    def exit_code(self) -> int:
        """The CLI exit status for this run."""
        return exit_code(self.result.status)


def run_experiment(
    experiment: Experiment[Any],
    config: Any,
    out_dir: str | Path | None = None,
    *,
    show_progress: bool = False,
    echo: bool = True,
    command: Sequence[str] | None = None,
    out_root: str | Path = "out",
    viewer: LiveViewer | None = None,
) -> RunReport:
    """Run ``experiment`` with ``config`` into a fresh folder (see the module docstring).

    ``out_dir`` None gives ``out_root/<name>/<YYYYmmdd-HHMMSS>[-n]``; a named folder must be new,
    empty or an earlier run's (cleared, with a printed line). ``command`` is recorded in the
    manifest (default ``sys.argv``). ``viewer`` shows the run's worlds while it runs (see the
    module docstring). Raises ConfigError for a bad output folder or seed before
    anything runs; every later failure, Ctrl-C included, is reported in the result instead.
    """
    check_seed(getattr(config, "seed", 0))
    manifest = RunManifest.start(command)
    out, note = claim_out_dir(out_dir, experiment.name, out_root)
    try:
        _result(experiment, config, "running", "", None, [], manifest).write(out)
    except BaseException:  # never leave an empty folder behind
        if not any(out.iterdir()):
            out.rmdir()
        raise
    t0 = time.perf_counter()
    ctx = RunContext(out, show_progress)
    outcome: Outcome | None = None
    criteria: list[Criterion] = []
    artifacts: list[str] = []
    status, reason = "interrupted", "interrupted by the user (Ctrl-C) before the run"
    try:
        if echo:  # before the run: piped or logged output says at once what runs and where
            if note:
                print(note)
            print(experiment.headline(config))
            print(f"output: {out}", flush=True)
        outcome, status, reason = _run_viewed(experiment, config, ctx, viewer, echo)
        if outcome is not None:
            status, reason, criteria, artifacts = _judge(
                experiment, config, outcome, status, reason
            )
            artifacts = _plots(experiment, config, outcome, out, artifacts)
    except KeyboardInterrupt:  # before the run, or while judging or plotting: still written
        if status != "interrupted":
            status, reason = "interrupted", "interrupted by the user (Ctrl-C) after the run"
        outcome = outcome or ctx.kept
        criteria = []
    result = _result(experiment, config, status, reason, outcome, criteria, manifest)
    result.artifacts = artifacts
    result.wall_time_s = time.perf_counter() - t0
    manifest.finish(out)
    result.write(out)
    if echo:
        _print_summary(experiment, result, outcome, criteria, out)
    return RunReport(result=result, out_dir=out, outcome=outcome)


def _run_viewed(
    experiment: Experiment[Any],
    config: Any,
    ctx: RunContext,
    viewer: LiveViewer | None,
    echo: bool,
) -> tuple[Outcome | None, str, str]:
    """:func:`_run` with ``viewer`` watching the run's worlds; without a display (or without a
    viewer) the run alone, the reason said in one line."""
    why = viewer.unavailable() if viewer is not None else ""
    if viewer is None or why:
        if why and echo:
            print(f"viewer: {why}; the run goes on without it", flush=True)
        return _run(experiment, config, ctx)
    try:
        with watching(viewer):
            ran = _run(experiment, config, ctx)
    finally:
        viewer.close()
    if echo and viewer.worlds_shown == 0 and not viewer.failed:
        print("viewer: the run built no simulated world in this process; nothing was shown")
    return ran


def _run(
    experiment: Experiment[Any], config: Any, ctx: RunContext
) -> tuple[Outcome | None, str, str]:
    """The experiment's run: its outcome (or what it kept), status and reason."""
    out = ctx.out_dir
    try:
        return experiment.run(config, ctx), "ok", ""
    except KeyboardInterrupt:
        log = "interrupted (Ctrl-C) at:\n" + traceback.format_exc()
        write_atomic(out / "error.log", log)
        return ctx.kept, "interrupted", "interrupted by the user (Ctrl-C)"
    except Exception as exc:  # an internal error: keep what we know
        write_atomic(out / "error.log", traceback.format_exc())
        return ctx.kept, "error", f"internal error: {type(exc).__name__}: {exc}"
    finally:
        ctx.close()


def _judge(
    experiment: Experiment[Any], config: Any, outcome: Outcome, status: str, reason: str
) -> tuple[str, str, list[Criterion], list[str]]:
    """Criteria and the final status of a run that returned (or kept) an outcome."""
    artifacts = list(outcome.artifacts)
    criteria: list[Criterion] = []
    if status == "ok":
        try:
            criteria = list(experiment.criteria(config, outcome))
        except Exception as exc:
            return (
                "error",
                f"internal error in criteria: {type(exc).__name__}: {exc}",
                [],
                artifacts,
            )
        missed = [c.explain() for c in criteria if not c.passed]
        if outcome.failure_reason:
            status, reason = "failed", outcome.failure_reason
        elif missed:
            status, reason = "failed", "criteria missed: " + "; ".join(missed)
    elif outcome.failure_reason and outcome.failure_reason not in reason:
        reason = f"{reason} (before that: {outcome.failure_reason})"
    return status, reason, criteria, artifacts


def _plots(
    experiment: Experiment[Any], config: Any, outcome: Outcome, out: Path, artifacts: list[str]
) -> list[str]:
    """Draw the plots; a plot that fails is logged, never loses the results."""
    try:
        return artifacts + experiment.plots(config, outcome, out)
    except Exception:
        log = out / "error.log"
        before = log.read_text() if log.exists() else ""
        write_atomic(log, before + "while plotting:\n" + traceback.format_exc())
        return artifacts


def _result(
    experiment: Experiment[Any],
    config: Any,
    status: str,
    reason: str,
    outcome: Outcome | None,
    criteria: Sequence[Criterion],
    manifest: RunManifest,
) -> ExperimentResult:
    return ExperimentResult(
        experiment=experiment.name,
        kind=experiment.kind,
        status=status,
        failure_reason=reason,
        seed=int(getattr(config, "seed", 0)),
        config=config,
        object=dict(outcome.object) if outcome else {},
        metrics=dict(outcome.metrics) if outcome else {},
        criteria=[c.to_dict() for c in criteria],
        manifest=manifest,
    )


def _shown(value: Any) -> bool:
    """Whether a metric is short enough for the summary table (scalars, short number lists)."""
    if value is None or isinstance(value, (int, float, str, bool, np.generic)):
        return True
    if isinstance(value, (list, tuple, np.ndarray)) and 0 < len(value) <= 6:
        return all(isinstance(v, (int, float, np.number)) for v in value)
    return False


def _metric_rows(
    metrics: Mapping[str, Any], meanings: Mapping[str, str]
) -> tuple[list[str], list[list[object]]]:
    """The metrics table: name, value, unit (from the name's suffix) and, where the experiment
    describes any, meaning."""
    shown = [(k, v) for k, v in metrics.items() if _shown(v)]
    rows: list[list[object]] = [[k, v, unit_of(k)] for k, v in shown]
    header = ["metric", "value", "unit"]
    if any(k in meanings for k, _ in shown):
        header.append("meaning")
        for row, (k, _) in zip(rows, shown, strict=True):
            row.append(meanings.get(k, ""))
    return header, rows


def _print_summary(
    experiment: Experiment[Any],
    result: ExperimentResult,
    outcome: Outcome | None,
    criteria: Sequence[Criterion],
    out: Path,
) -> None:
    for title, header, rows in outcome.tables if outcome else []:
        if title:
            print(title)
        print(format_table(header, rows))
    header, rows = _metric_rows(result.metrics, experiment.metric_descriptions)
    if rows:
        print(format_table(header, rows))
    if criteria:
        crit = [
            [c.name, c.value, f"{c.comparison} {format_cell(c.bar)}", c.passed] for c in criteria
        ]
        print(format_table(["criterion", "value", "bar", "pass"], crit))
    print(
        f"status: {result.status}"
        + (f" ({result.failure_reason})" if result.failure_reason else "")
    )
    files = ", ".join(result.artifacts)
    print(f"wrote {out / 'results.json'}" + (f" and {files}" if files else ""), flush=True)
    if result.status == "error":
        print(f"inhand: internal error (traceback in {out / 'error.log'})", file=sys.stderr)
