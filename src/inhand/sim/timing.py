"""Timing of bare physics, for benchmarks (this package is the only one that steps MuJoCo)."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import mujoco
import numpy as np

from inhand.errors import ConfigError

__all__ = [
    "StateTape",
    "bare_step_times_us",
    "replayed_step_us",
    "step_with_times_us",
    "tick_beside_physics",
]

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION
"""Everything mj_step reads: time, qpos, qvel, act, warm start, controls, applied forces."""


def bare_step_times_us(
    model: mujoco.MjModel, data: mujoco.MjData, *, n_steps: int = 2000, chunk: int = 100
) -> np.ndarray:
    """Wall time per physics step (us) of ``mj_step`` alone, in chunks of ``chunk`` steps.

    Steps a private copy of ``data`` with its controls held: the same world with no sensors,
    estimation, controller or safety layer.
    """

    def steps(d: mujoco.MjData) -> None:
        for _ in range(chunk):
            mujoco.mj_step(model, d)

    return _chunk_times_us(model, data, steps, n_steps=n_steps, chunk=chunk)


def tick_beside_physics(
    tick_wall_s: Sequence[float], model: mujoco.MjModel, data: mujoco.MjData, control_dt: float
) -> dict[str, float]:
    """A controller's tick times (s, one per tick of a trial) beside the bare physics of the
    same world (``data``: its state at the trial's end), us: p50 / p99 of the tick, the bare
    step, the bare physics of one tick, their ratio, the ticks and the control period."""
    us = np.asarray(tick_wall_s, dtype=float) * 1e6
    bare = float(np.median(bare_step_times_us(model, data, n_steps=2000)))
    per_tick = round(control_dt / float(model.opt.timestep))
    return {
        "controller_tick_p50_us": float(np.median(us)),
        "controller_tick_p99_us": float(np.percentile(us, 99)),
        "bare_step_us": bare,
        "bare_physics_per_tick_us": bare * per_tick,
        "tick_over_physics_ratio": float(np.median(us) / (bare * per_tick)),
        "ticks": float(us.size),
        "control_dt_s": float(control_dt),
    }


def step_with_times_us(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    after_step: Callable[[mujoco.MjData], object],
    *,
    n_steps: int = 2000,
    chunk: int = 100,
) -> np.ndarray:
    """Wall time per physics step (us) of ``mj_step`` followed by ``after_step(data)``.

    Steps a private copy of ``data`` like :func:`bare_step_times_us`, so the two figures are of
    the same world from the same state; the difference is the cost of ``after_step`` (e.g. a
    sensor's ``read``).
    """

    def steps(d: mujoco.MjData) -> None:
        for _ in range(chunk):
            mujoco.mj_step(model, d)
            after_step(d)

    return _chunk_times_us(model, data, steps, n_steps=n_steps, chunk=chunk)


def _chunk_times_us(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    steps: Callable[[mujoco.MjData], None],
    *,
    n_steps: int,
    chunk: int,
) -> np.ndarray:
    """Per-step wall time (us) of each call ``steps(d)`` (``chunk`` steps) on a copy d of data."""
    d = mujoco.MjData(model)
    mujoco.mj_copyData(d, model, data)
    out = []
    for _ in range(max(1, n_steps // chunk)):
        t0 = time.perf_counter()
        steps(d)
        out.append((time.perf_counter() - t0) / chunk * 1e6)
    return np.asarray(out)


class StateTape:
    """The integration states a closed loop passed through, one per control tick, to replay
    its physics bare (:func:`replayed_step_us`).

    Args:
        model: the compiled model of the loop's world.
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self._size = mujoco.mj_stateSize(model, _STATE)
        self.states: list[np.ndarray] = []

    def record(self, data: mujoco.MjData) -> None:
        """Keep ``data``'s state now (call after the tick's command is written, before the
        tick's physics steps)."""
        state = np.empty(self._size)
        mujoco.mj_getState(self.model, data, state, _STATE)
        self.states.append(state)


def replayed_step_us(tape: StateTape, substeps: int) -> float:
    """Mean wall time per physics step (us) of the tape's physics, replayed bare.

    From each recorded state (its controls included) ``substeps`` ``mj_step`` calls run on a
    private data and are timed, the state restore not: the very physics steps of the closed
    loop, with its contacts and its moving targets, but no sensors, estimation, controller or
    safety layer. (Holding one state's controls instead lets the grasp settle, and a settled
    contact solves in fewer iterations than a moving one.)

    Raises:
        ConfigError: an empty tape or ``substeps`` < 1.
    """
    if not tape.states or substeps < 1:
        raise ConfigError(f"need recorded states and substeps >= 1, got {len(tape.states)}, "
                         f"{substeps}")  # fmt: skip
    model, d = tape.model, mujoco.MjData(tape.model)
    total = 0.0
    for state in tape.states:
        mujoco.mj_setState(model, d, state, _STATE)
        t0 = time.perf_counter()
        for _ in range(substeps):
            mujoco.mj_step(model, d)
        total += time.perf_counter() - t0
    return total / (len(tape.states) * substeps) * 1e6
