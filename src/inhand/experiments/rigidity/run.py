"""One s3 trial: close, identify k, hold, let go of the hand-over, follow the path; rows per tick.

The method and the baseline run the same world (same object, seed and path) one after the
other: :func:`run_pair`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from inhand.control.interface import Status
from inhand.control.rigidity import RigidityController
from inhand.control.rigidity_config import FragileGraspTask, TrackPathTask
from inhand.errors import ConfigError
from inhand.loop.phase import TickRecord, run_phase
from inhand.loop.safety import SafetyConfig, SafetyFilter
from inhand.spatial.polyline import PathReference

from .config import RigidityRunConfig
from .trajectories import cup_path_mm, ral_path_mm, square_path_mm
from .trial import Mode, Trial, finish, truth_row
from .world import CAMERA_KEY, EFFORT_KEY, RigidityWorld, build_rigidity_world
from .yarn import run_yarn

__all__ = ["Mode", "Trial", "path_for", "run_pair", "run_trial"]

FloatArray = NDArray[np.float64]


def path_for(config: RigidityRunConfig) -> FloatArray:
    """The tag's path in its own starting frame, (n, 3), m: RAL, the cup's waypoints, a square."""
    if config.task == "egg":
        mm = ral_path_mm(config.letter_height_mm)
    elif config.task == "cup":
        mm = cup_path_mm(config.waypoints, config.cup_step_mm)
    else:
        mm = square_path_mm(config.square_mm, centred=True)
    return np.column_stack([mm * 1e-3, np.zeros(len(mm))])


def _tag_B(world: RigidityWorld) -> FloatArray:
    return np.asarray(world.hand_world.plant.truth().X_PO @ world.tag_offset_O, dtype=float)


class _Run:
    """One mode's run on a fresh world."""

    def __init__(
        self, config: RigidityRunConfig, mode: Mode, progress: Callable[[float], None] | None
    ) -> None:
        self.config = config
        obj = config.object()
        self.world = build_rigidity_world(config, obj, np.random.default_rng(config.seed))
        hw = self.world.hand_world
        self.ctl = RigidityController(
            config.controller_for(mode),
            hw.hand,
            X_BC=self.world.X_BC,
            camera_sensor=CAMERA_KEY,
            effort_sensor=EFFORT_KEY,
        )
        self.safety = SafetyFilter(
            SafetyConfig(q_lower=hw.hand.lower, q_upper=hw.hand.upper, max_step_rad=0.05),
            hw.plant.read().q_command,
        )
        self.trial = Trial(mode=mode, crush_force_n=obj.crush_force, world=self.world)
        self.progress = progress
        self.dt = self.ctl.config.dt
        self._t0 = 0.0

    def _phase(
        self,
        duration_s: float,
        until: Callable[[Status], bool] | None = None,
        on_tick: Callable[[TickRecord], None] | None = None,
    ) -> Status:
        r = run_phase(
            self.world.hand_world.plant,
            self.ctl,
            self.safety,
            control_dt=self.dt,
            duration_s=duration_s,
            on_tick=on_tick,
            progress=self.progress,
            until=None if until is None else (lambda s: until(s.code)),
        )
        self.trial.tick_wall_s.extend(r.tick_wall_s)
        if r.status.code is Status.FAULT:
            self.trial.failure = self.trial.failure or r.status.reason
        return r.status.code

    def grasp(self) -> Status:
        """Close on the object held out, identify k and settle (the controller's
        :class:`FragileGraspTask`); the phase's last status code (HOLDING when it worked)."""
        cfg, hw = self.config, self.world.hand_world
        task = FragileGraspTask(
            center_B=hw.center_B,
            mass_kg=hw.obj.mass,
            mu=hw.obj.friction,
            max_force_n=cfg.max_force_n(),
            squeeze_n=cfg.squeeze(),
            g_B=self.world.g_B,
            approach_B=hw.grasp_task().approach_W,
        )
        self.ctl.reset(hw.plant.read(), task)
        code = self._phase(cfg.grasp_timeout_s, until=lambda c: c is Status.HOLDING)
        self.trial.k_m_per_n = self.ctl.stiffness_m_per_n
        return code

    def run(self) -> Trial:
        cfg, hw, trial = self.config, self.world.hand_world, self.trial
        plant = hw.plant
        code = self.grasp()
        if code is not Status.HOLDING:
            trial.failure = (
                trial.failure or f"no grasp within {cfg.grasp_timeout_s} s ({code.value})"
            )
            return self._finish()
        plant.release_object()
        self._t0 = plant.truth().t
        self._phase(cfg.release_s, on_tick=self._record)
        if self._check_object():
            return self._finish()
        path_T = path_for(cfg)
        track = TrackPathTask(path_T=path_T, speed_m_s=cfg.speed_mm_s * 1e-3, dwell_s=cfg.dwell_s)
        self.ctl.reset(plant.read(), track)
        X = self.ctl.path_start_B
        trial.path_B = path_T @ X[:3, :3].T + X[:3, 3]
        trial.path_start_B = X
        duration = PathReference(path_T, track.speed_m_s, track.dwell_s).duration_s
        self._phase(
            duration + cfg.tail_s, on_tick=self._record, until=lambda c: self._check_object()
        )
        return self._finish()

    def _record(self, tick: TickRecord) -> None:
        tag = _tag_B(self.world)
        row = truth_row(self.world, tick, self._t0, tag[:3, 3])
        row["tag_R_B"] = tag[:3, :3].reshape(9)
        self.trial.rows.record(row)

    def _check_object(self) -> bool:
        """Crushed or dropped: the run ends (True)."""
        truth = self.world.hand_world.plant.truth()
        if truth.object_broken:
            self.trial.crushed = True
            self.trial.failure = self.trial.failure or (
                f"crushed: a contact reached {truth.peak_contact_force_n:.2f} N "
                f"(crush force {self.trial.crush_force_n} N)"
            )
            return True
        n_touch = sum(bool(v) for v in truth.finger_in_contact.values())
        if n_touch < 2:
            self.trial.dropped = True
            self.trial.failure = self.trial.failure or f"dropped: {n_touch} fingertip(s) touch it"
            return True
        return False

    def _finish(self) -> Trial:
        return finish(self.trial, self.world)


def run_trial(
    config: RigidityRunConfig,
    mode: Mode = "method",
    *,
    progress: Callable[[float], None] | None = None,
) -> Trial:
    """One run of ``mode`` on a fresh world (module docstring); the yarn's square in free
    space (:func:`~inhand.experiments.rigidity.yarn.run_yarn`, which has no baseline)."""
    if config.task == "yarn":
        if mode != "method":
            raise ConfigError("the yarn holds nothing, so it has no baseline run")
        return run_yarn(config, progress)
    return _Run(config, mode, progress).run()


def run_pair(
    config: RigidityRunConfig, *, progress: Callable[[float], None] | None = None
) -> tuple[Trial, Trial | None]:
    """The method, then (with ``config.baseline``) the baseline on the same object and seed."""
    method = run_trial(config, "method", progress=progress)
    baseline = run_trial(config, "baseline", progress=progress) if config.has_baseline else None
    return method, baseline
