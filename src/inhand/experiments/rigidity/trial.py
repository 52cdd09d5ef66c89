"""What one s3 run produced: its rows (truth and telemetry) and its outcome."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.loop.phase import TickRecord
from inhand.sim.recorder import Recorder

from .world import RigidityWorld

__all__ = ["Mode", "Trial", "finish", "truth_row"]

FloatArray = NDArray[np.float64]
Mode = Literal["method", "baseline"]


@dataclass
class Trial:
    """What one run produced (ground truth included, for metrics and plots only).

    Attributes:
        mode: ``"method"`` or ``"baseline"``.
        rows: per tick after the hand-over was let go: truth and the controller's telemetry.
        path_B: the tag's target path in the hand's base frame, (n, 3), m (set when the path
            starts).
        path_start_B: the tag's estimated pose when the path started: the path's frame, 4x4.
        failure: why the run ended early ("" if it did not).
        crushed / dropped: what happened to the object.
        peak_force_n: the largest one-contact normal force over the whole run, N (truth).
        crush_force_n: the object's crush force, N (None: unbreakable).
        k_m_per_n: the controller's k per finger, m/N.
        tick_wall_s: the controller tick's wall time, s, every tick.
        world: the trial's world (for benchmarks: its model and state at the end).
    """

    mode: Mode
    rows: Recorder = field(default_factory=Recorder)
    path_B: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    path_start_B: FloatArray = field(default_factory=lambda: np.eye(4))
    failure: str = ""
    crushed: bool = False
    dropped: bool = False
    peak_force_n: float = 0.0
    crush_force_n: float | None = None
    k_m_per_n: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    tick_wall_s: list[float] = field(default_factory=list)
    world: RigidityWorld | None = None


def truth_row(
    world: RigidityWorld, tick: TickRecord, t0: float, tag_B: ArrayLike
) -> dict[str, object]:
    """One tick's row: the time since ``t0`` (s), the tracked point ``tag_B`` (m, in B), the
    contact forces and crush state (truth), the tick's wall time and the controller's telemetry
    (as ``ctl_<key>``)."""
    truth = world.hand_world.plant.truth()
    row: dict[str, object] = {
        "t": truth.t - t0,
        "tag_B": tag_B,
        "contact_force_n": np.array(
            [
                np.linalg.norm(truth.finger_force_P.get(f.name, np.zeros(3)))
                for f in world.hand_world.hand.fingers
            ]
        ),
        "peak_contact_force_n": truth.peak_contact_force_n,
        "broken": float(truth.object_broken),
        "tick_wall_s": tick.tick_wall_s,
    }
    for key, value in tick.status.telemetry.items():
        row[f"ctl_{key}"] = value
    return row


def finish(trial: Trial, world: RigidityWorld) -> Trial:
    """The trial with the run's peak contact force and crush state (truth) at its end."""
    truth = world.hand_world.plant.truth()
    trial.peak_force_n = truth.peak_contact_force_n
    trial.crushed = trial.crushed or truth.object_broken
    return trial
