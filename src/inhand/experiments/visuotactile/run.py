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

from inhand.control.interface import ControlStatus, Status
from inhand.control.visuotactile_config import MoveObjectTask, VisionGraspTask
from inhand.kinematics.chain_pose_ik import ChainPoseIk, ChainPoseIkConfig
from inhand.loop.phase import TickRecord, run_phase
from inhand.loop.safety import SafetyConfig, SafetyFilter
from inhand.models.arms import kuka_pair as kp
from inhand.spatial.rotations import axis_angle_to_matrix, so3_log

from .config import VisuotactileRunConfig
from .world import VisuotactileWorld, build_controller, build_world, truth_tag_pose

__all__ = ["PUSH_HOLD", "Target", "Trial", "run_trial", "targets_for"]

FloatArray = NDArray[np.float64]
PUSH_HOLD = "hold (push)"
"""The target during which the object is pushed: the first goal held again."""
_PUSH_AFTER_S = 1.0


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
            out: list[Target] = []
        case "translate":
            out = translate
        case "rotate-z":
            out = [lift, rot_z]
        case "rotate-x":
            out = [lift, rot_x]
        case _:
            back = Target("back", (0.0, 0.0, d))
            out = [*translate, back, rot_z, back, rot_x]
    if config.push_n is not None:  # a hold at the first goal, pushed 1 s in
        first = out[0] if out else lift  # pushed in the air, not on the pedestal
        out = [first, Target(PUSH_HOLD, first.dp_m, first.axis, first.angle_rad), *out[1:]]
    return out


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
    world: VisuotactileWorld | None = None
    """The simulated world at the trial's end (for benchmarks; not part of the results)."""


class _Runner:
    """The loop around one trial: the plant, the controller, the safety filter, the recorder."""

    def __init__(
        self, config: VisuotactileRunConfig, progress: Callable[[float], None] | None
    ) -> None:
        self.config, self.progress = config, progress
        self.world = build_world(config, np.random.default_rng(config.seed))
        self.ctl = build_controller(self.world, config, _solver())
        lower, upper = np.array(kp.DESCRIPTION.lower), np.array(kp.DESCRIPTION.upper)
        self.safety = SafetyFilter(
            SafetyConfig(q_lower=lower, q_upper=upper, max_step_rad=0.05, stale_after_s=0.1),
            np.array(kp.OPEN_POSE),
        )
        self.trial = Trial(config, world=self.world)
        self.goal: FloatArray | None = None

    def record(self, r: TickRecord) -> None:
        """One tick's row: truth beside what the controller saw and planned."""
        truth = self.world.plant.truth()
        X = truth_tag_pose(self.world)
        g = self.goal if self.goal is not None else X
        e_p, e_R = g[:3, 3] - X[:3, 3], so3_log(g[:3, :3] @ X[:3, :3].T)
        X_est = self.ctl.object_pose(r.observation)
        est_p, est_R = X_est[:3, 3] - X[:3, 3], so3_log(X_est[:3, :3] @ X[:3, :3].T)
        tel = r.status.telemetry
        f = np.zeros(2) + np.asarray(tel.get("force_n", 0.0), dtype=float)
        f_plan = np.zeros(2) + np.asarray(tel.get("force_target_n", 0.0), dtype=float)
        f_true = [float(np.linalg.norm(truth.finger_force_P.get(a, np.zeros(3))))
                  for a in kp.ARM_NAMES]  # fmt: skip
        slip = [1e3 * truth.finger_slip_speed.get(a, 0.0) for a in kp.ARM_NAMES]
        self.trial.rows.append({
            "t": r.observation.t,
            "ex_mm": 1e3 * e_p[0], "ey_mm": 1e3 * e_p[1], "ez_mm": 1e3 * e_p[2],
            "e_mm": 1e3 * float(np.linalg.norm(e_p)),
            "erot_deg": math.degrees(float(np.linalg.norm(e_R))),
            "est_err_mm": 1e3 * float(np.linalg.norm(est_p)),
            "est_err_deg": math.degrees(float(np.linalg.norm(est_R))),
            "f1_n": float(f[0]), "f2_n": float(f[1]),
            "f1_plan_n": float(f_plan[0]), "f2_plan_n": float(f_plan[1]),
            "f1_true_n": f_true[0], "f2_true_n": f_true[1],
            "slip1_mm_s": slip[0], "slip2_mm_s": slip[1],
            "vision_fresh": float(tel.get("vision_fresh", 1.0)),
        })  # fmt: skip
        self.trial.tick_wall_s.append(r.tick_wall_s)

    def phase(self, duration: float, until: Callable[[ControlStatus], bool] | None = None) -> bool:
        """Run the controller ``duration`` s (or until ``until``); False once the trial ended."""
        res = run_phase(
            self.world.plant,
            self.ctl,
            self.safety,
            control_dt=self.config.controller.dt,
            duration_s=duration,
            on_tick=self.record,
            until=until,
            progress=self.progress,
        )
        trial = self.trial
        trial.failure = trial.failure or res.failure
        if res.status.code == Status.LOST_CONTACT or _fell(self.world, self.goal):
            reason = res.status.reason or "the object left the grasp"
            trial.dropped, trial.failure = True, trial.failure or f"dropped ({reason})"
        if until is not None and res.timed_out:
            trial.failure = trial.failure or f"no stable grasp within {duration} s"
        return not (trial.dropped or trial.failure)

    def move_to(self, goal: FloatArray) -> None:
        """Give the controller a new object goal."""
        self.goal = goal
        self.ctl.reset(self.world.plant.read(), MoveObjectTask(X_BO_goal=goal))

    def noise_window(self, hold_s: float) -> bool:
        """Hold ``hold_s`` and measure the filtered pose's noise level (std over the hold's last
        half): the band settling is judged against."""
        dt = self.config.controller.dt
        samples: list[FloatArray] = []
        n = max(2, round(hold_s / dt))
        for k in range(n):
            if not self.phase(dt):
                return False
            if k >= n // 2:
                samples.append(self.ctl.object_pose(self.world.plant.read()))
        p = np.array([X[:3, 3] for X in samples])
        r = np.array([so3_log(X[:3, :3] @ samples[0][:3, :3].T) for X in samples])
        self.trial.noise_position_m = float(np.linalg.norm(p.std(axis=0)))
        self.trial.noise_rotation_rad = float(np.linalg.norm(r.std(axis=0)))
        return True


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
    run = _Runner(config, progress)
    plant, trial = run.world.plant, run.trial
    run.ctl.reset(plant.read(), VisionGraspTask())
    if not run.phase(config.grasp_timeout_s, until=lambda s: s.code == Status.HOLDING):
        return trial
    trial.grasped_at_s = plant.time
    X0 = run.ctl.object_pose(plant.read())
    run.move_to(X0)
    if not run.noise_window(config.hold_s):
        return trial
    for target in targets_for(config):
        t0 = plant.time
        trial.target_starts.append((t0, target.name))
        _schedule_disturbances(run.world, trial, config, target, t0)
        run.move_to(target.goal(X0))
        if not run.phase(config.target_s):
            return trial
    return trial


def _schedule_disturbances(
    world: VisuotactileWorld,
    trial: Trial,
    config: VisuotactileRunConfig,
    target: Target,
    t0: float,
) -> None:
    """The push (1 s into the push hold) and the camera blackout (0.5 s into the first turn)."""
    if config.push_n is not None and target.name == PUSH_HOLD:
        start = t0 + _PUSH_AFTER_S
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
