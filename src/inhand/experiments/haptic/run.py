"""One haptic trial: script the pair of hands, track the object from what the robot senses, record.

The tracker (:mod:`inhand.estimation.haptic_tracker`) runs in the loop on what a real robot
has: the wrist F/T readings, the encoders through the arms' forward kinematics (Eq. 8) and, for
``dual``, the motion capture's pose of the object in the still grasp before t0 (s5 Sec. 5's
start, :class:`~.config.MocapConfig`). Each tick the callback only reads the observation,
updates the tracker and records its estimate beside the Truth row the metrics compare it with;
the ``--slip-at`` shove is the world's (:class:`~inhand.sim.disturbance.ShovedPlant`).

- rolling (s5 Sec. 2.2): the object's orientation from hand 1's wrench alone, Eqs. 4-6.
- dual (s5 Sec. 4-5): per hand Algorithm 1 from t0 with its covariance, fused by Eq. 14.

The trial ends early, as a failure, when the object leaves the hands (:mod:`.hold`, judged on
Truth): what was recorded up to then is scored as usual.

**Time alignment.** MuJoCo computes positions of bodies (``xpos``), sensors and contact forces
in the physics step's forward pass, before it integrates: after a step, everything read from them
describes the state one physics step *before* ``data.time``, while ``qpos`` (what the encoders
read) is at ``data.time``. So a Truth row at tick t describes t - dt (recorded as ``truth_t``),
and an F/T reading stamped t_s describes t_s - dt: the tracker's ``state_lag_s``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from inhand.control.dual_arm_rolling import DualArmRolling, DualArmRollingConfig, pair_targets
from inhand.errors import ConfigError
from inhand.estimation.haptic_tracker import (
    HapticReadings,
    HapticTrackerConfig,
    HapticTrackerState,
    initial_haptic_tracker,
    update_haptic_tracker,
)
from inhand.kinematics.planar_arm import planar_arm_ik
from inhand.loop.phase import TickRecord, run_phase
from inhand.loop.safety import SafetyConfig, SafetyFilter
from inhand.sim.plant import SimPlant
from inhand.sim.recorder import Recorder

from .config import HapticConfig
from .hold import HoldCheck, HoldWatch
from .rows import estimate_row, truth_row
from .scoring import compute_metrics
from .task import build_task
from .world import (
    HAND_KEYS,
    MOCAP_KEY,
    HapticWorld,
    build_world,
    hand_poses,
    planar_covariance,
    truth_object_pose,
)

__all__ = ["HapticOutcome", "hold_check", "run_trial", "tracker_config"]


@dataclass
class HapticOutcome:
    """A finished (or stopped) trial: its figures, recorded rows and world.

    Attributes:
        metrics: the trial's metrics (:func:`~.scoring.compute_metrics`), wall and sim time.
        failure_reason: why the procedure failed ("" when it ran to the end, or stopped on
            ``error``), e.g. the object left the hands (:mod:`.hold`); the criteria are judged
            apart (:func:`~.scoring.trial_criteria`).
        object: the object's ground truth, for the record.
        recorder: the recorded rows (estimates beside Truth).
        world: the trial's world.
        config: the trial's config.
        tracker_wall_s: wall time of each tracker update that gave a fused estimate, s.
        error: an unexpected exception (or Ctrl-C) that stopped the loop, for the caller to
            re-raise once the partial rows are kept.
    """

    metrics: dict[str, object]
    failure_reason: str
    object: dict[str, object]
    recorder: Recorder
    world: HapticWorld
    config: HapticConfig
    tracker_wall_s: list[float] = field(default_factory=list)
    error: BaseException | None = None


def tracker_config(config: HapticConfig, world: HapticWorld) -> HapticTrackerConfig:
    """The tracker as this trial runs it: the robot's and sensors' numbers, no Truth.

    Raises:
        ConfigError: a control period shorter than the F/T delay plus one physics step (a
            wrench could not be paired with the hand pose at its state time).
    """
    lag = world.plant.physics_dt  # a MuJoCo reading's state lags its stamp by one step
    reach_s = max(c.delay_s for c in world.ft_configs) + lag
    if config.control_dt + 1e-12 < reach_s:
        raise ConfigError(
            f"control_dt {config.control_dt} s is shorter than the F/T delay plus one physics "
            f"step ({reach_s} s): the tracker could not align a wrench with its hand pose"
        )
    s1, s2 = (planar_covariance(c) for c in world.ft_configs)
    est = config.estimator
    return HapticTrackerConfig(
        arms=world.arms,
        r0_m=config.scene.robot.hand_radius_m,
        sigma_W=(s1, s2),
        t0_s=config.t0_s if config.mode == "dual" else None,
        init_window_s=est.init_window_s,
        state_lag_s=lag,
        min_force_n=est.contact_force_n,
        slip_std_m=est.slip_std_m,
        normal_std_m=est.normal_std_m,
        floor_angle_std_deg=est.floor_angle_std_deg,
        joint_fusion=est.joint_fusion,
        start=world.mocap if config.mode == "dual" else None,
    )


def hold_check(config: HapticConfig, world: HapticWorld) -> HoldCheck:
    """When this trial's object counts as having left the hands: from t0 to the script's
    release, beyond a hand's reach (its radius plus the object's bounding radius)."""
    return HoldCheck(
        start_s=config.t0_s,
        end_s=config.motion.release_s(config.mode),
        reach_m=config.scene.robot.hand_radius_m + world.obj.bounding_radius,
    )


class _TickRecorder:
    """Per tick: observation -> tracker update -> its estimate row, with the Truth row beside;
    and whether the hands still hold the object (``watch``, on Truth)."""

    def __init__(self, plant: SimPlant, tracker: HapticTrackerState, watch: HoldWatch) -> None:
        self.plant = plant
        self.state = tracker
        self.watch = watch
        self.recorder = Recorder()
        self.walls: list[float] = []

    def __call__(self, tick: TickRecord) -> None:
        obs = tick.observation
        readings = HapticReadings(
            joints=obs.joints,
            wrenches=(
                obs.readings.get(f"{HAND_KEYS[0]}_ft"),
                obs.readings.get(f"{HAND_KEYS[1]}_ft"),
            ),
            start_pose=obs.readings.get(MOCAP_KEY),
        )
        t_wall = time.perf_counter()
        self.state = update_haptic_tracker(self.state, readings)
        wall = time.perf_counter() - t_wall
        if self.state.estimate is not None and self.state.estimate.fused is not None:
            self.walls.append(wall)
        row = estimate_row(self.state, readings)
        truth = self.plant.truth()
        row.update(truth_row(truth, self.state.config.state_lag_s))
        row["status"] = tick.status.code.value
        sep = tick.status.telemetry.get("separation_measured_m", np.nan)
        row["separation_m"] = float(np.asarray(sep))
        self.recorder.record(row)
        self.watch.update(
            obs.t,
            truth_object_pose(truth),
            hand_poses(self.state.config.arms, np.asarray(obs.joints.q, dtype=float)),
            (
                bool(truth.finger_in_contact[HAND_KEYS[0]]),
                bool(truth.finger_in_contact[HAND_KEYS[1]]),
            ),
        )


def _start(config: HapticConfig, world: HapticWorld) -> tuple[DualArmRolling, SafetyFilter]:
    """Put the hands at the script's start; the controller (reset on the task) and safety."""
    plant = world.plant
    task = build_task(config)
    first = task.at(0.0)
    p1, p2, _ = pair_targets(first, first.separation_m)
    plant.set_joint_positions(
        np.concatenate([planar_arm_ik(world.arms[i], p).q for i, p in enumerate((p1, p2))])
    )
    controller = DualArmRolling(
        DualArmRollingConfig(kp_nm_per_rad=config.scene.robot.kp_nm_per_rad), world.arms
    )
    n = len(world.arms) * 2
    safety = SafetyFilter(
        SafetyConfig(q_lower=np.full(n, -2 * math.pi), q_upper=np.full(n, 2 * math.pi)),
        plant.read().q_command,
    )
    controller.reset(plant.read(), task)
    return controller, safety


def _loop(
    config: HapticConfig,
    world: HapticWorld,
    ticks: _TickRecorder,
    progress: Callable[[float], None] | None,
) -> str:
    """Run the script with the recorder on every tick; the failure ("" if none)."""
    controller, safety = _start(config, world)
    r = run_phase(
        world.plant,
        controller,
        safety,
        control_dt=config.control_dt,
        duration_s=config.duration_s + 2 * config.control_dt,
        on_tick=ticks,
        until=lambda _: bool(ticks.watch.reason),
        progress=progress,
    )
    if ticks.watch.reason:
        return ticks.watch.reason
    if r.failure:
        return f"simulation failed: {r.failure}"
    if r.status.code.value not in ("done", "ok"):
        return f"controller: {r.status.code.value}: {r.status.reason}"
    if ticks.state.failure:
        return f"tracking could not start at t0: {ticks.state.failure}"
    return ""


def run_trial(
    config: HapticConfig, *, progress: Callable[[float], None] | None = None
) -> HapticOutcome:
    """Run one trial; an expected failure becomes ``failure_reason``, never an exception (an
    unexpected one, or Ctrl-C, is kept in ``HapticOutcome.error`` with the rows recorded so
    far, for the caller to re-raise)."""
    wall0 = time.perf_counter()
    world = build_world(config, np.random.default_rng(np.random.SeedSequence(config.seed)))
    ticks = _TickRecorder(
        world.plant,
        initial_haptic_tracker(tracker_config(config, world)),
        HoldWatch(hold_check(config, world)),
    )
    error: BaseException | None = None
    failure = ""
    try:
        failure = _loop(config, world, ticks, progress)
    except (Exception, KeyboardInterrupt) as exc:  # keep the rows; the caller re-raises
        error = exc
    metrics = compute_metrics(config, ticks.recorder)
    metrics["wall_time_s"] = time.perf_counter() - wall0
    metrics["sim_time_s"] = world.plant.time
    obj = {**world.obj.describe(), "initial_pose_W": list(config.scene.object_pose_W)}
    return HapticOutcome(metrics, failure, obj, ticks.recorder, world, config, ticks.walls, error)
