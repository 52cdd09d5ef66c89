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
from inhand.control.visuotactile import VisuotactileController
from inhand.control.visuotactile_config import MoveObjectTask, VisionGraspTask
from inhand.kinematics.chain_pose_ik import ChainPoseIk, ChainPoseIkConfig
from inhand.loop.phase import TickRecord, run_phase
from inhand.loop.safety import SafetyConfig, SafetyFilter
from inhand.models.arms import kuka_pair as kp
from inhand.sim.plant import SimPlant
from inhand.sim.recorder import Recorder
from inhand.spatial.rotations import axis_angle_to_matrix, so3_log

from .config import VisuotactileRunConfig
from .world import (
    VisuotactileWorld,
    build_controller,
    build_world,
    pad_frames,
    truth_tag_pose,
)

__all__ = [
    "PUSH_HOLD",
    "Target",
    "Trial",
    "TrialParts",
    "kuka_parts",
    "run_trial",
    "targets_for",
]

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
    rows: Recorder = field(default_factory=Recorder)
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
    planned: int = 0
    """Targets the trial was to run."""
    dropped_at_s: float | None = None
    """When the drop was seen, s."""


@dataclass
class TrialParts:
    """What the runner drives and scores: any robot's plant, the s2 controller and the truth.

    Attributes:
        plant: the simulated plant (contacts named in its Truth by ``contacts``).
        ctl: the controller.
        safety: the safety filter in front of the plant.
        tag_pose: the true marker frame in the controller's base frame, now (truth).
        contacts: the contacts' names in the plant's Truth, in the controller's order.
        pad_frames: the flat contacts' true frames (z out of the face) in the plant's palm
            frame, now (truth): their z gives the normal force the plan is compared with, and
            the object's drift in them the pads' slip; None: round tips (the whole contact
            force; no net slip, the tips roll).
        world: what a benchmark may time afterwards (the KUKA world), or None.
    """

    plant: SimPlant
    ctl: VisuotactileController
    safety: SafetyFilter
    tag_pose: Callable[[], FloatArray]
    contacts: tuple[str, ...]
    pad_frames: Callable[[], list[FloatArray]] | None = None
    world: VisuotactileWorld | None = None


class _Runner:
    """The loop around one trial: the plant, the controller, the safety filter, the recorder."""

    def __init__(
        self,
        config: VisuotactileRunConfig,
        parts: TrialParts,
        progress: Callable[[float], None] | None,
    ) -> None:
        self.config, self.parts, self.progress = config, parts, progress
        self.plant, self.ctl = parts.plant, parts.ctl
        self.trial = Trial(config, world=parts.world)
        self.goal: FloatArray | None = None
        self.each_tick: Callable[[], None] | None = None

    def record(self, r: TickRecord) -> None:
        """One tick's row: truth beside what the controller saw and planned."""
        truth = self.plant.truth()
        X = self.parts.tag_pose()
        g = self.goal if self.goal is not None else X
        e_p, e_R = g[:3, 3] - X[:3, 3], so3_log(g[:3, :3] @ X[:3, :3].T)
        X_est = self.ctl.object_pose(r.observation)
        est_p, est_R = X_est[:3, 3] - X[:3, 3], so3_log(X_est[:3, :3] @ X[:3, :3].T)
        tel = r.status.telemetry
        n = len(self.parts.contacts)
        f_plan = np.zeros(n) + np.asarray(tel.get("force_target_n", 0.0), dtype=float)
        row = {
            "t": r.observation.t,
            "ex_mm": 1e3 * e_p[0], "ey_mm": 1e3 * e_p[1], "ez_mm": 1e3 * e_p[2],
            "e_mm": 1e3 * float(np.linalg.norm(e_p)),
            "erot_deg": math.degrees(float(np.linalg.norm(e_R))),
            "est_err_mm": 1e3 * float(np.linalg.norm(est_p)),
            "est_err_deg": math.degrees(float(np.linalg.norm(est_R))),
            "vision_fresh": float(tel.get("vision_fresh", 1.0)),
        }  # fmt: skip
        frames = self.parts.pad_frames() if self.parts.pad_frames is not None else None
        X_BO = truth.X_PO
        for i, name in enumerate(self.parts.contacts, start=1):
            f_i = truth.finger_force_P.get(name, np.zeros(3))
            row[f"f{i}_plan_n"] = float(f_plan[i - 1])
            row[f"slip{i}_mm_s"] = 1e3 * truth.finger_slip_speed.get(name, 0.0)
            if frames is None:
                row[f"f{i}_true_n"] = float(np.linalg.norm(f_i))
                continue
            F = frames[i - 1]
            row[f"f{i}_true_n"] = abs(float(f_i @ F[:3, 2]))
            p_F = F[:3, :3].T @ (X_BO[:3, 3] - F[:3, 3])  # the object's origin in the pad frame
            row[f"pad{i}_x_mm"], row[f"pad{i}_y_mm"] = 1e3 * p_F[0], 1e3 * p_F[1]
        self.trial.rows.record(row)
        self.trial.tick_wall_s.append(r.tick_wall_s)
        if self.each_tick is not None:
            self.each_tick()

    def phase(self, duration: float, until: Callable[[ControlStatus], bool] | None = None) -> bool:
        """Run the controller ``duration`` s (or until ``until``); False once the trial ended."""
        res = run_phase(
            self.plant,
            self.ctl,
            self.parts.safety,
            control_dt=self.config.controller.dt,
            duration_s=duration,
            on_tick=self.record,
            until=until,
            progress=self.progress,
        )
        trial = self.trial
        trial.failure = trial.failure or res.failure
        code = res.status.code
        if code == Status.LOST_CONTACT or self._fell():
            reason = res.status.reason or "the object left the grasp"
            trial.dropped, trial.failure = True, trial.failure or f"dropped ({reason})"
            trial.dropped_at_s = self.plant.time
        elif code.is_terminal and code != Status.DONE:
            trial.failure = trial.failure or f"controller {code.value}: {res.status.reason}"
        if until is not None and res.timed_out:
            trial.failure = trial.failure or f"no stable grasp within {duration} s"
        return not (trial.dropped or trial.failure)

    def _fell(self) -> bool:
        """Truth: the object left the grasp (off every contact, or 3 cm below its goal)."""
        if self.goal is None:
            return False
        if not any(self.plant.truth().finger_in_contact.values()):
            return True
        return bool(self.parts.tag_pose()[2, 3] < self.goal[2, 3] - 0.03)

    def move_to(self, goal: FloatArray) -> None:
        """Give the controller a new object goal."""
        self.goal = goal
        self.ctl.reset(self.plant.read(), MoveObjectTask(X_BO_goal=goal))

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
                samples.append(self.ctl.object_pose(self.plant.read()))
        p = np.array([X[:3, 3] for X in samples])
        r = np.array([so3_log(X[:3, :3] @ samples[0][:3, :3].T) for X in samples])
        self.trial.noise_position_m = float(np.linalg.norm(p.std(axis=0)))
        self.trial.noise_rotation_rad = float(np.linalg.norm(r.std(axis=0)))
        return True

    def run(self, targets: list[Target], on_target: Callable[[Target, float], None]) -> Trial:
        """The grasp (Sec. IV a), a hold that measures the noise, then each target in turn."""
        trial, plant = self.trial, self.plant
        trial.planned = len(targets)
        self.ctl.reset(plant.read(), VisionGraspTask())
        if not self.phase(self.config.grasp_timeout_s, until=lambda s: s.code == Status.HOLDING):
            return trial
        trial.grasped_at_s = plant.time
        X0 = self.ctl.object_pose(plant.read())
        self.move_to(X0)
        if not self.noise_window(self.config.hold_s):
            return trial
        for target in targets:
            t0 = plant.time
            trial.target_starts.append((t0, target.name))
            on_target(target, t0)
            self.move_to(target.goal(X0))
            if not self.phase(self.config.target_s):
                return trial
        return trial


def _solver() -> ChainPoseIk:
    return ChainPoseIk(
        kp.arm_chains(),
        n_joints=len(kp.JOINT_NAMES),
        nominal_q=np.array(kp.OPEN_POSE),
        config=ChainPoseIkConfig(),
    )


def kuka_parts(config: VisuotactileRunConfig) -> TrialParts:
    """The KUKA pair's world (:mod:`.world`), the controller on the numpy pose IK, safety."""
    world = build_world(config, np.random.default_rng(config.seed))
    lower, upper = np.array(kp.DESCRIPTION.lower), np.array(kp.DESCRIPTION.upper)
    safety = SafetyFilter(
        SafetyConfig(q_lower=lower, q_upper=upper, max_step_rad=0.05, stale_after_s=0.1),
        np.array(kp.OPEN_POSE),
    )
    return TrialParts(
        plant=world.plant,
        ctl=build_controller(world, config, _solver()),
        safety=safety,
        tag_pose=lambda: truth_tag_pose(world),
        contacts=kp.ARM_NAMES,
        pad_frames=lambda: pad_frames(world),
        world=world,
    )


def run_trial(
    config: VisuotactileRunConfig,
    *,
    progress: Callable[[float], None] | None = None,
    parts: TrialParts | None = None,
    each_tick: Callable[[], None] | None = None,
) -> Trial:
    """Run the grasp and the targets; a drop or a plant failure ends the trial (no exception).

    Args:
        config: the trial.
        progress: called with the simulated seconds each tick advanced.
        parts: the robot's world and controller (default: the KUKA pair's).
        each_tick: called after every control tick (e.g. a video frame).
    """
    parts = parts or kuka_parts(config)
    runner = _Runner(config, parts, progress)
    runner.each_tick = each_tick
    world = parts.world

    def on_target(target: Target, t0: float) -> None:
        if world is not None:
            _schedule_disturbances(world, runner.trial, config, target, t0)

    return runner.run(targets_for(config), on_target)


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
