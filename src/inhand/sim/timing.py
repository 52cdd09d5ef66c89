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

    With ``replay_every`` > 0 the tape replays its states in batches while the loop runs: at
    every ``replay_every``-th state, the batch recorded since the last is stepped bare at once
    (a tight loop, as a replay after the run would). The replay is then sampled over the same
    seconds as the loop, so a machine whose speed drifts during the run (a shared VM's does,
    by 2x within seconds) slows both alike and their ratio holds; replayed only after the
    run, the two figures can come from different speeds. ``record`` returns the seconds it
    took, for the loop's own time to leave out.

    Args:
        model: the compiled model of the loop's world.
        substeps: physics steps per recorded state (the loop's steps per tick).
        replay_every: replay every this many states while recording (0: only at the end).
    """

    def __init__(self, model: mujoco.MjModel, *, substeps: int = 1, replay_every: int = 0) -> None:
        if substeps < 1 or replay_every < 0:
            raise ConfigError(
                f"need substeps >= 1 and replay_every >= 0, got {substeps}, {replay_every}"
            )
        self.model = model
        self.substeps = substeps
        self.replay_every = replay_every
        self._size = mujoco.mj_stateSize(model, _STATE)
        self._scratch = mujoco.MjData(model)
        self.states: list[np.ndarray] = []
        self.replayed = 0  # states replayed so far
        self.replay_s = 0.0  # their stepping's wall time, s (restores not counted)

    def record(self, data: mujoco.MjData) -> float:
        """Keep ``data``'s state now (call after the tick's command is written, before the
        tick's physics steps); replay the pending batch when one is due. Returns the wall
        seconds this call took (recording and any replay)."""
        t0 = time.perf_counter()
        state = np.empty(self._size)
        mujoco.mj_getState(self.model, data, state, _STATE)
        self.states.append(state)
        if self.replay_every and len(self.states) - self.replayed >= self.replay_every:
            self.replay_pending()
        return time.perf_counter() - t0

    def replay_pending(self) -> None:
        """Step every state not yet replayed ``substeps`` times bare, timing the steps.

        The batch is stepped twice and the second pass timed: the first brings the physics'
        memory back into the caches the loop's own work left cold, so the figure is the bare
        physics' (a tight loop's, as a replay after the run gives it), measured now.
        """
        model, d, n = self.model, self._scratch, self.substeps
        pending = self.states[self.replayed :]
        for timed in (False, True):
            for state in pending:
                mujoco.mj_setState(model, d, state, _STATE)
                t0 = time.perf_counter()
                for _ in range(n):
                    mujoco.mj_step(model, d)
                if timed:
                    self.replay_s += time.perf_counter() - t0
        self.replayed = len(self.states)


def replayed_again_step_us(tape: StateTape) -> float:
    """Mean wall time per physics step (us) of all the tape's states replayed once more now, in
    one tight loop (the tape's own figures are kept): the replay of earlier versions, run
    after the loop, whose caches hold nothing but the physics.

    Raises:
        ConfigError: an empty tape.
    """
    if not tape.states:
        raise ConfigError("need recorded states, got none")
    again = StateTape(tape.model, substeps=tape.substeps)
    again.states = tape.states
    again.replay_pending()
    return again.replay_s / (len(tape.states) * tape.substeps) * 1e6


def replayed_step_us(tape: StateTape, substeps: int | None = None) -> float:
    """Mean wall time per physics step (us) of the tape's physics, replayed bare.

    From each recorded state (its controls included) ``substeps`` (default: the tape's)
    ``mj_step`` calls run on a private data and are timed, the state restore not: the very
    physics steps of the closed loop, with its contacts and its moving targets, but no
    sensors, estimation, controller or safety layer. (Holding one state's controls instead
    lets the grasp settle, and a settled contact solves in fewer iterations than a moving
    one.) States the tape already replayed while recording keep their times; the rest are
    replayed now.

    Raises:
        ConfigError: an empty tape, ``substeps`` < 1, or ``substeps`` other than the tape's
            once it has replayed some.
    """
    n = tape.substeps if substeps is None else substeps
    if not tape.states or n < 1:
        raise ConfigError(f"need recorded states and substeps >= 1, got {len(tape.states)}, {n}")
    if n != tape.substeps:
        if tape.replayed:
            raise ConfigError(f"the tape replays {tape.substeps} substeps per state, not {n}")
        tape.substeps = n
    tape.replay_pending()
    return tape.replay_s / (len(tape.states) * n) * 1e6
