"""Checked values from the command line and shared bits of a trial's recorded rows."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from inhand.errors import ConfigError
from inhand.sim.recorder import Recorder

__all__ = ["parse_triple", "phase_starts", "save_rows"]


def parse_triple(text: str | None, what: str) -> tuple[float, float, float] | None:
    """``X,Y,Z`` as three finite floats (None stays None); ConfigError naming ``what``."""
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise ConfigError(f"{what} {text!r} is not three finite numbers X,Y,Z")
    return (values[0], values[1], values[2])


def phase_starts(rec: Recorder) -> tuple[np.ndarray, list[tuple[str, float]]]:
    """The rows' times and (phase, start time) of each phase, in order."""
    t = rec.column("t")
    phase = rec.strings("phase")
    return t, [(p, float(t[i])) for i, p in enumerate(phase) if i == 0 or phase[i - 1] != p]


def save_rows(rec: Recorder, out_dir: Path) -> list[str]:
    """Write the recorded rows as ``trajectory.npz`` (nothing for no rows); the names written."""
    if not len(rec):
        return []
    rec.save_npz(out_dir / "trajectory.npz")
    return ["trajectory.npz"]
