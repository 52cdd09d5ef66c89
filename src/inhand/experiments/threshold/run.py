"""One s4 trial: touch and grip (hardness from the first touch), let go of the hand-over, lift
along y, then move forward along z (hard objects) or twist about z (soft ones); rows per tick."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from inhand.control.interface import Status
from inhand.control.plant import Plant
from inhand.control.threshold import HardnessEstimate, ThresholdController
from inhand.control.threshold_config import ManipulateTask, ThresholdConfig, TouchTask
from inhand.loop.phase import TickRecord, run_phase
from inhand.loop.safety import SafetyConfig, SafetyFilter
from inhand.sim.recorder import Recorder
from inhand.sim.truth import Truth

from .world import DOME_KEYS, S4World

__all__ = ["ThresholdTrial", "TrialSettings", "run_threshold_trial"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class TrialSettings:
    """The trial's motions.

    Attributes:
        lift_m: lift along +y_B, m.
        forward_m: then forward along z_B, m (hard objects; 0 skips).
        twist_deg: then the fingers twist the object about z_B, deg (soft objects; 0 skips).
        grasp_timeout_s: the touch and grip must reach HOLDING within this, s.
        hold_s: hold at the end, s.
    """

    lift_m: float = 0.02
    forward_m: float = 0.03
    twist_deg: float = 20.0
    grasp_timeout_s: float = 10.0
    hold_s: float = 0.5


@dataclass
class ThresholdTrial:
    """What one trial produced (truth for metrics and plots only)."""

    rows: Recorder = field(default_factory=Recorder)
    failure: str = ""
    crushed: bool = False
    dropped: bool = False
    peak_force_n: float = 0.0
    hardness: HardnessEstimate | None = None
    completed: bool = False
    object_rotation_deg: float = 0.0
    object_lift_m: float = 0.0
    tick_wall_s: list[float] = field(default_factory=list)


class _Run:
    def __init__(
        self,
        world: S4World,
        plant: Plant,
        config: ThresholdConfig,
        settings: TrialSettings,
        release: Callable[[], None],
        truth: Callable[[], Truth],
        progress: Callable[[float], None] | None,
    ) -> None:
        self.world, self.plant, self.settings = world, plant, settings
        self.release = release
        self.truth = truth
        self.ctl = ThresholdController(config, world.kinematics, dome_sensors=dict(DOME_KEYS))
        kin = world.kinematics
        self.safety = SafetyFilter(
            SafetyConfig(q_lower=kin.lower, q_upper=kin.upper, max_step_rad=0.05),
            plant.read().q_command,
        )
        self.trial = ThresholdTrial()
        self.progress = progress
        self.dt = config.servo_dt
        self._next_row = -np.inf

    def _phase(self, duration_s: float, until: Callable[[Status], bool] | None = None) -> Status:
        r = run_phase(
            self.plant,
            self.ctl,
            self.safety,
            control_dt=self.dt,
            duration_s=duration_s,
            on_tick=self._record,
            progress=self.progress,
            until=(lambda s: until(s.code) or self._broken()) if until else self._stop_early,
        )
        self.trial.tick_wall_s.extend(r.tick_wall_s)
        code = r.status.code
        if code.is_terminal and code is not Status.DONE:
            self.trial.failure = self.trial.failure or f"{code.value}: {r.status.reason}"
        return code

    def _stop_early(self, status: object) -> bool:
        return self._broken() or self._dropped()

    def run(self) -> ThresholdTrial:
        s, trial = self.settings, self.trial
        self.ctl.reset(self.plant.read(), TouchTask())
        code = self._phase(s.grasp_timeout_s, until=lambda c: c is Status.HOLDING or c.is_terminal)
        trial.hardness = self.ctl.hardness
        if self._broken():
            return self._finish()
        if code is not Status.HOLDING:
            trial.failure = trial.failure or f"no grip within {s.grasp_timeout_s} s ({code.value})"
            return self._finish()
        self.release()
        hard = trial.hardness is not None and trial.hardness.hardness == "hard"
        path = [(0.0, s.lift_m, 0.0)]
        if hard and s.forward_m:
            path.append((0.0, 0.0, s.forward_m))
        twist = 0.0 if hard else math.radians(s.twist_deg)
        task = ManipulateTask(hand_path_B=tuple(path), twist_rad=twist, hold_s=s.hold_s)
        self.ctl.reset(self.plant.read(), task)
        length = sum(float(np.linalg.norm(p)) for p in path)
        duration = (
            length / self.ctl.config.hand_speed_m_s + twist / self.ctl.config.twist_rate_rad_s
        )
        code = self._phase(duration + s.hold_s + 2.0, until=lambda c: c.is_terminal)
        trial.completed = code is Status.DONE and not self._dropped() and not self._broken()
        return self._finish()

    def _broken(self) -> bool:
        return bool(self.truth().object_broken)

    def _dropped(self) -> bool:
        truth = self.truth()
        return sum(bool(v) for v in truth.finger_in_contact.values()) < 2 and self._released()

    def _released(self) -> bool:
        return bool(isinstance(self.ctl.task, ManipulateTask))

    def _record(self, tick: TickRecord) -> None:
        """Peak force every servo tick; a row every controller sample (25 ms)."""
        truth = self.truth()
        forces = [
            float(np.linalg.norm(truth.finger_force_P.get(f, np.zeros(3))))
            for f in self.world.kinematics.fingers
        ]
        self.trial.peak_force_n = max(self.trial.peak_force_n, *forces)
        if truth.t < self._next_row - 1e-9:
            return
        self._next_row = truth.t + self.ctl.config.dt
        row: dict[str, object] = {
            "t": truth.t,
            "object_p_B": truth.X_PO[:3, 3].copy(),
            "object_R_B": truth.X_PO[:3, :3].reshape(9).copy(),
            "contact_force_n": np.array(forces),
            "broken": float(truth.object_broken),
            "tick_wall_s": tick.tick_wall_s,
        }
        for key, value in tick.status.telemetry.items():
            row[f"ctl_{key}"] = value
        self.trial.rows.record(row)

    def _finish(self) -> ThresholdTrial:
        truth = self.truth()
        trial = self.trial
        trial.crushed = bool(truth.object_broken)
        if trial.crushed:
            trial.failure = trial.failure or (
                f"crushed: a contact reached {trial.peak_force_n:.2f} N "
                f"(crush force {self.world.obj.spec.crush_force} N)"
            )
        trial.dropped = self._dropped()
        if trial.dropped:
            trial.failure = trial.failure or "dropped: fewer than two fingertips touch it"
        rows = trial.rows
        if len(rows):
            R0 = np.asarray(rows.column("object_R_B")[0]).reshape(3, 3)
            R1 = np.asarray(rows.column("object_R_B")[-1]).reshape(3, 3)
            c = (np.trace(R0.T @ R1) - 1) / 2
            trial.object_rotation_deg = math.degrees(math.acos(max(-1.0, min(1.0, c))))
            p = np.asarray(rows.column("object_p_B"))
            trial.object_lift_m = float(p[-1, 1] - p[0, 1])
        return trial


def run_threshold_trial(
    world: S4World,
    config: ThresholdConfig,
    settings: TrialSettings,
    *,
    plant: Plant | None = None,
    release: Callable[[], None] | None = None,
    truth: Callable[[], Truth] | None = None,
    progress: Callable[[float], None] | None = None,
) -> ThresholdTrial:
    """One trial on ``world``: its SimPlant, or ``plant`` (with its ``release`` of the hand-over
    and its ``truth`` for the metrics) where the world runs behind a transport."""
    p = plant if plant is not None else world.plant
    rel = release if release is not None else world.plant.release_object
    tru = truth if truth is not None else world.plant.truth
    return _Run(world, p, config, settings, rel, tru, progress).run()
