"""One visuotactile trial (s2 Sec. IV): vision-guided grasp, then a sequence of object targets.

Targets are poses of the marker frame O in B, set relative to the pose the controller itself
estimated at the end of the grasp hold (it knows nothing else of the object). Every control
tick the recorder keeps what the metrics and plots need, truth included; the controller never
sees it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from inhand.control.interface import Status
from inhand.control.visuotactile_config import MoveObjectTask, VisionGraspTask
from inhand.kinematics.chain_pose_ik import ChainPoseIk, ChainPoseIkConfig
from inhand.loop.phase import TickRecord, run_phase
from inhand.loop.safety import SafetyConfig, SafetyFilter
from inhand.models.arms import kuka_pair as kp
from inhand.spatial.rotations import axis_angle_to_matrix, so3_log

from .config import VisuotactileRunConfig
from .world import VisuotactileWorld, build_controller, build_world, truth_tag_pose

__all__ = ["Target", "Trial", "run_trial", "targets_for"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Target:
    """One object goal: a name and the goal relative to the start pose O0 (applied as
    O_goal = [R_rel R_O0, p_O0 + dp])."""

    name: str
    dp_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    angle_rad: float = 0.0

    def goal(self, X_BO0: FloatArray) -> FloatArray:
        """The goal pose in B."""
        X = X_BO0.copy()
        X[:3, :3] = axis_angle_to_matrix(np.array(self.axis), self.angle_rad) @ X_BO0[:3, :3]
        X[:3, 3] = X_BO0[:3, 3] + np.array(self.dp_m)
        return X


def targets_for(config: VisuotactileRunConfig) -> list[Target]:
    """The phase's targets (s2 Sec. IV b, c), in order."""
    d = config.move_m
    lift = Target("lift z", (0.0, 0.0, d))
    z, x = (0.0, 0.0, 1.0), (1.0, 0.0, 0.0)
    rot_z = Target("rotate z", (0.0, 0.0, d), z, config.rotate_z_rad)
    rot_x = Target("rotate x", (0.0, 0.0, d), x, config.rotate_x_rad)
    translate = [lift, Target("move x", (d, 0.0, d)), Target("move x, y", (d, d, d))]
    match config.phase:
        case "grasp":
            return []
        case "translate":
            return translate
        case "rotate-z":
            return [lift, rot_z]
        case "rotate-x":
            return [lift, rot_x]
    return [*translate, Target("back", (0.0, 0.0, d)), rot_z, Target("back", (0.0, 0.0, d)), rot_x]


@dataclass
class Trial:
    """What a trial recorded."""

    config: VisuotactileRunConfig
    rows: list[dict[str, float]] = field(default_factory=list)
    target_starts: list[tuple[float, str]] = field(default_factory=list)
    grasped_at_s: float | None = None
    dropped: bool = False
    failure: str = ""
    noise_position_m: float = 0.0
    noise_rotation_rad: float = 0.0
    push_window_s: tuple[float, float] | None = None
    loss_window_s: tuple[float, float] | None = None
    tick_wall_s: list[float] = field(default_factory=list)


def _recorder(world: VisuotactileWorld, trial: Trial, goal: list[FloatArray | None]):
    def on_tick(r: TickRecord) -> None:
        truth = world.plant.truth()
        X = truth_tag_pose(world)
        g = goal[0] if goal[0] is not None else X
        e_p, e_R = g[:3, 3] - X[:3, 3], so3_log(g[:3, :3] @ X[:3, :3].T)
        tel = r.status.telemetry
        f = np.asarray(tel.get("force_n", np.zeros(2)), dtype=float)
        f_plan = np.asarray(tel.get("force_target_n", np.zeros(2)), dtype=float)
        f_true = [float(np.linalg.norm(truth.finger_force_P.get(a, np.zeros(3)))) for a in kp.ARM_NAMES]
        row = {
            "t": r.observation.t,
            "ex_mm": 1e3 * e_p[0], "ey_mm": 1e3 * e_p[1], "ez_mm": 1e3 * e_p[2],
            "e_mm": 1e3 * float(np.linalg.norm(e_p)),
            "erot_deg": math.degrees(float(np.linalg.norm(e_R))),
            "est_e_mm": 1e3 * float(tel.get("position_error_m", math.nan)),
            "f1_n": f[0] if f.size > 0 else 0.0, "f2_n": f[1] if f.size > 1 else 0.0,
            "f1_plan_n": f_plan[0] if f_plan.size else 0.0,
            "f2_plan_n": f_plan[1] if f_plan.size > 1 else 0.0,
            "f1_true_n": f_true[0], "f2_true_n": f_true[1],
            "slip1_mm_s": 1e3 * truth.finger_slip_speed.get(kp.ARM_NAMES[0], 0.0),
            "slip2_mm_s": 1e3 * truth.finger_slip_speed.get(kp.ARM_NAMES[1], 0.0),
            "vision_fresh": float(tel.get("vision_fresh", 1.0)),
            "status": float(r.status.code == Status.LOST_CONTACT),
        }  # fmt: skip
        trial.rows.append(row)
        trial.tick_wall_s.append(r.tick_wall_s)

    return on_tick


def _solver() -> ChainPoseIk:
    return ChainPoseIk(
        kp.arm_chains(),
        n_joints=len(kp.JOINT_NAMES),
        nominal_q=np.array(kp.OPEN_POSE),
        config=ChainPoseIkConfig(),
    )


def run_trial(
    config: VisuotactileRunConfig, *, progress: Callable[[float], None] | None = None
) -> Trial:
    """Run the grasp and the targets; a drop or a plant failure ends the trial (no exception)."""
    rng = np.random.default_rng(config.seed)
    world = build_world(config, rng)
    plant = world.plant
    ctl = build_controller(world, config, _solver())
    lower, upper = np.array(kp.DESCRIPTION.lower), np.array(kp.DESCRIPTION.upper)
    safety = SafetyFilter(
        SafetyConfig(q_lower=lower, q_upper=upper, max_step_rad=0.05, stale_after_s=0.1),
        np.array(kp.OPEN_POSE),
    )
    trial, goal = Trial(config), [None]
    dt = config.controller.dt
    on_tick = _recorder(world, trial, goal)

    def phase(duration: float, until: Callable | None = None) -> bool:
        res = run_phase(plant, ctl, safety, control_dt=dt, duration_s=duration,
                        on_tick=on_tick, until=until, progress=progress)  # fmt: skip
        trial.failure = trial.failure or res.failure
        if res.status.code == Status.LOST_CONTACT or _fell(world, goal[0]):
            trial.dropped, trial.failure = True, trial.failure or res.status.reason or "dropped"
        if until is not None and res.timed_out:
            trial.failure = trial.failure or f"no stable grasp within {duration} s"
        return not (trial.dropped or trial.failure)

    ctl.reset(plant.read(), VisionGraspTask())
    if not phase(config.grasp_timeout_s, until=lambda s: s.code == Status.HOLDING):
        return trial
    trial.grasped_at_s = plant.time
    X0 = ctl.object_pose(plant.read())
    goal[0] = X0
    ctl.reset(plant.read(), MoveObjectTask(X_BO_goal=X0))
    hold = _noise_window(ctl, plant, phase, config.hold_s)
    if hold is None:
        return trial
    trial.noise_position_m, trial.noise_rotation_rad = hold
    for k, target in enumerate(targets_for(config)):
        goal[0] = target.goal(X0)
        t0 = plant.time
        trial.target_starts.append((t0, target.name))
        _schedule_disturbances(world, trial, config, k, target, t0)
        ctl.reset(plant.read(), MoveObjectTask(X_BO_goal=goal[0]))
        if not phase(config.target_s):
            return trial
    return trial


def _noise_window(ctl, plant, phase, hold_s: float) -> tuple[float, float] | None:
    """Hold the grasp ``hold_s`` and measure the filtered pose's noise level (std over the last
    half of the hold) — the band settling is judged against."""
    samples: list[FloatArray] = []
    n = max(2, round(hold_s / ctl.config.dt))
    for k in range(n):
        if not phase(ctl.config.dt):
            return None
        if k >= n // 2:
            samples.append(ctl.object_pose(plant.read()))
    p = np.array([X[:3, 3] for X in samples])
    r = np.array([so3_log(X[:3, :3] @ samples[0][:3, :3].T) for X in samples])
    return float(np.linalg.norm(p.std(axis=0))), float(np.linalg.norm(r.std(axis=0)))


def _schedule_disturbances(world, trial: Trial, config, k: int, target: Target, t0: float) -> None:
    if config.push_n is not None and k == 0:
        start = t0 + 0.5 * config.target_s
        world.push(start, config.push_s, config.push_n)
        trial.push_window_s = (start, start + config.push_s)
    if config.vision_loss_s is not None and target.angle_rad != 0 and trial.loss_window_s is None:
        start = t0 + 0.5
        world.blind(start, config.vision_loss_s)
        trial.loss_window_s = (start, start + config.vision_loss_s)


def _fell(world: VisuotactileWorld, goal: FloatArray | None) -> bool:
    """Truth: the object left the grasp (more than 3 cm below its goal, or off both pads)."""
    truth = world.plant.truth()
    if not any(truth.finger_in_contact.values()):
        return goal is not None
    return goal is not None and truth_tag_pose(world)[2, 3] < goal[2, 3] - 0.03
