"""The multi-rate loop: the plant at its base period, sensors at their rates, control at its rate.

One control tick: ``Plant.read() -> controller.step -> safety -> Plant.write``, then the plant
advances ``control_dt / plant.dt`` base steps (checked to be an integer when configuring). The
loop takes any :class:`~inhand.control.plant.Plant`: simulated, remote or hardware.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

from inhand.control.interface import Command, Controller, ControlStatus, Observation, Status
from inhand.control.plant import Plant
from inhand.errors import ConfigError, PlantFailure
from inhand.loop.safety import SafetyFilter

__all__ = ["PhaseResult", "TickRecord", "run_phase", "substeps_per_tick"]


def substeps_per_tick(physics_dt: float, control_dt: float) -> int:
    """Plant steps per control tick; ConfigError unless control_dt is a multiple of the plant's
    base period ``physics_dt``."""
    if not (physics_dt > 0 and control_dt > 0):
        raise ConfigError(f"time steps must be > 0, got physics {physics_dt}, control {control_dt}")
    n = round(control_dt / physics_dt)
    if n < 1 or abs(n * physics_dt - control_dt) > 1e-9 * max(1.0, control_dt):
        raise ConfigError(
            f"control_dt {control_dt} s must be an integer multiple of physics_dt {physics_dt} s"
        )
    return n


@dataclass(frozen=True)
class TickRecord:
    """What one tick saw and did, handed to the experiment's recorder callback."""

    observation: Observation
    command: Command
    status: ControlStatus
    safety_fault: str
    tick_wall_s: float


@dataclass
class PhaseResult:
    """How a phase ended.

    Attributes:
        status: the last controller status.
        ticks: control ticks run.
        failure: why the plant could not go on ("" if it could).
        timed_out: True when the phase ran to its duration without a terminal status.
        tick_wall_s: controller wall time per tick (controller + safety), s.
        tick_cpu_s: the same ticks' CPU time of this thread, s: the controller's own cost,
            without the time the operating system gave other processes (on a shared machine
            the wall time's tail is mostly that).
    """

    status: ControlStatus
    ticks: int
    failure: str = ""
    timed_out: bool = False
    tick_wall_s: list[float] = field(default_factory=list)
    tick_cpu_s: list[float] = field(default_factory=list)


def run_phase(
    plant: Plant,
    controller: Controller,
    safety: SafetyFilter,
    *,
    control_dt: float,
    duration_s: float,
    on_tick: Callable[[TickRecord], None] | None = None,
    until: Callable[[ControlStatus], bool] | None = None,
    progress: Callable[[float], None] | None = None,
) -> PhaseResult:
    """Run ``controller`` on ``plant`` until a terminal status, ``until(status)``, or the duration.

    Args:
        plant: the plant (already reset; the controller already reset on it).
        controller: the controller.
        safety: the safety layer in front of the plant.
        control_dt: control period, s (a multiple of the physics step).
        duration_s: the phase's time limit, s.
        on_tick: called after each tick with what it saw and did.
        until: an extra stop condition on the status (e.g. HOLDING for a grasp phase).
        progress: called with the simulated seconds each tick advanced.
    """
    n_sub = substeps_per_tick(plant.dt, control_dt)
    n_ticks = max(1, round(duration_s / control_dt))
    status = ControlStatus(code=Status.OK)
    walls: list[float] = []
    cpus: list[float] = []
    for tick in range(n_ticks):
        obs = plant.read()
        c0, t0 = time.thread_time(), time.perf_counter()
        command, status = controller.step(obs)
        verdict = safety.filter(command, obs)
        wall = time.perf_counter() - t0
        cpus.append(time.thread_time() - c0)
        walls.append(wall)
        if verdict.fault:
            status = ControlStatus(code=Status.FAULT, reason=f"safety: {verdict.fault}")
        plant.write(verdict.command)
        if on_tick is not None:
            on_tick(TickRecord(obs, verdict.command, status, verdict.fault, wall))
        if status.code.is_terminal or (until is not None and until(status)):
            return PhaseResult(status, tick + 1, tick_wall_s=walls, tick_cpu_s=cpus)
        try:
            plant.step(n_sub)
        except PlantFailure as exc:
            return PhaseResult(
                status, tick + 1, failure=str(exc), tick_wall_s=walls, tick_cpu_s=cpus
            )
        if progress is not None:
            progress(control_dt)
    return PhaseResult(status, n_ticks, timed_out=True, tick_wall_s=walls, tick_cpu_s=cpus)
