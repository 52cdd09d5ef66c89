"""Results of an experiment: one JSON file per run with config echo, seed, metrics, criteria and
versions, in the published schema (``docs/results.schema.json``, :mod:`inhand.experiments.schema`).
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
import os
import platform
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from inhand.errors import ConfigError
from inhand.experiments.manifest import RunManifest

__all__ = [
    "SCHEMA_VERSION",
    "STATUSES",
    "ExperimentResult",
    "ensure_out_dir",
    "to_jsonable",
    "versions",
    "wilson_interval",
    "write_atomic",
]

SCHEMA_VERSION = 2
"""The version of the results.json layout (2 added ``manifest``)."""

STATUSES: tuple[str, ...] = ("running", "ok", "failed", "error", "interrupted")
"""A run's status: ``running`` (written at the start), ``ok`` (completed, every criterion met),
``failed`` (completed, a criterion missed or the procedure failed with a reason), ``error`` (an
internal error; partial results and error.log written), ``interrupted`` (Ctrl-C)."""


def versions() -> dict[str, str]:
    """Versions of inhand, its main dependencies and Python."""
    out = {"python": platform.python_version()}
    for pkg in ("inhand", "mujoco", "numpy", "scipy", "mink"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def to_jsonable(value: Any) -> Any:
    """Dataclasses, enums, numpy arrays and scalars as plain JSON values (NaN/inf -> None)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return [to_jsonable(v) for v in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, (np.floating, float)):
        f = float(value)
        return f if math.isfinite(f) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, Path):
        return str(value)
    return value


def ensure_out_dir(path: str | Path) -> Path:
    """Create the output folder (and parents); ConfigError naming it when it is not writable."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"output folder {str(out)!r} is not writable: it is a file")
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise ConfigError(f"output folder {str(out)!r} is not writable: {exc.strerror}") from None
    return out


def write_atomic(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file in the same folder and ``os.replace``:
    a reader (or a crash) never sees half a file, and two writers never share a temporary."""
    fd, tmp = tempfile.mkstemp(prefix=".inhand-", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def wilson_interval(successes: int, trials: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score interval (default 95 %) of a binomial success rate."""
    if trials <= 0:
        return (0.0, 1.0)
    p = successes / trials
    denom = 1.0 + z**2 / trials
    centre = (p + z**2 / (2 * trials)) / denom
    half = z * math.sqrt(p * (1 - p) / trials + z**2 / (4 * trials**2)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


@dataclass
class ExperimentResult:
    """What every experiment writes to ``results.json`` (see :data:`STATUSES`).

    Attributes:
        experiment: registry name.
        status: one of :data:`STATUSES`.
        failure_reason: why it failed ("" when ok).
        seed: the seed everything random was drawn from.
        config: echo of the configuration.
        object: ground-truth description of the object (never shown to the controller).
        metrics: named figures, units in the names.
        criteria: the pass/fail judgements (:meth:`Criterion.to_dict` form).
        artifacts: files written beside results.json (relative names).
        kind: "experiment" or "benchmark".
        wall_time_s: wall-clock time of the run, s.
        manifest: the run's provenance (:class:`RunManifest`: versions, commit, command line,
            start and end times).
    """

    experiment: str
    status: str
    failure_reason: str
    seed: int
    config: Any
    object: Mapping[str, Any] = field(default_factory=dict)
    metrics: Mapping[str, Any] = field(default_factory=dict)
    criteria: list[dict[str, Any]] = field(default_factory=list)
    artifacts: list[str] = field(default_factory=list)
    kind: str = "experiment"
    wall_time_s: float = 0.0
    manifest: RunManifest = field(default_factory=RunManifest.start)

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ConfigError(f"status {self.status!r} unknown; use one of {', '.join(STATUSES)}")

    def to_dict(self) -> dict[str, Any]:
        """The JSON document."""
        return {
            "schema_version": SCHEMA_VERSION,
            "experiment": self.experiment,
            "kind": self.kind,
            "status": self.status,
            "failure_reason": self.failure_reason,
            "seed": self.seed,
            "config": to_jsonable(self.config),
            "object": to_jsonable(self.object),
            "metrics": to_jsonable(self.metrics),
            "criteria": to_jsonable(self.criteria),
            "artifacts": list(self.artifacts),
            "wall_time_s": float(self.wall_time_s),
            "versions": versions(),
            "manifest": self.manifest.to_dict(),
        }

    def write(self, out_dir: Path) -> Path:
        """Write ``out_dir/results.json`` (atomically: a crash never leaves half a file)."""
        text = json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n"
        return write_atomic(out_dir / "results.json", text)
