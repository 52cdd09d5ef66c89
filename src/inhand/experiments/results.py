"""Results of an experiment: one JSON file per run with config echo, seed, metrics and versions."""

from __future__ import annotations

import dataclasses
import enum
import json
import math
import platform
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from inhand.errors import ConfigError

__all__ = ["ExperimentResult", "ensure_out_dir", "to_jsonable", "versions", "wilson_interval"]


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
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise ConfigError(f"output folder {str(out)!r} is not writable: {exc.strerror}") from None
    return out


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
    """What every experiment writes to ``results.json``.

    Attributes:
        experiment: registry name.
        status: "ok" when the trial met its goal, "failed" otherwise.
        failure_reason: why it failed ("" when ok).
        seed: the seed everything random was drawn from.
        config: echo of the configuration.
        object: ground-truth description of the object (never shown to the controller).
        metrics: named figures, units in the names.
        artifacts: files written beside results.json (relative names).
    """

    experiment: str
    status: str
    failure_reason: str
    seed: int
    config: Any
    object: Mapping[str, Any] = field(default_factory=dict)
    metrics: Mapping[str, Any] = field(default_factory=dict)
    artifacts: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """The JSON document."""
        return {
            "experiment": self.experiment,
            "status": self.status,
            "failure_reason": self.failure_reason,
            "seed": self.seed,
            "config": to_jsonable(self.config),
            "object": to_jsonable(self.object),
            "metrics": to_jsonable(self.metrics),
            "artifacts": list(self.artifacts),
            "versions": versions(),
        }

    def write(self, out_dir: Path) -> Path:
        """Write ``out_dir/results.json`` and return its path."""
        path = out_dir / "results.json"
        path.write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        return path
