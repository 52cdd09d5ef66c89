"""The local manipulation controller of paper s2 (Sec. III, Eqs. 2-3, Figs. 4-6; Secs. IV-V).

It sees the joint encoders, one tactile image per contact (a 16 x 16 pad) and the marker pose
from the camera, and nothing of the object's shape, mass or friction. Each tick (125 Hz):

1. **Object pose** O: the camera's marker pose, averaged over a 20-frame window relative to the
   tips (:class:`~inhand.estimation.grasped_pose.GraspedPoseFilter`).
2. **Contacts**: each pad's blob centroid (Eq. 1, smoothed over 20 frames) mapped through the
   arm's forward kinematics, p_i = X_BTi [c_i, 0].
3. **Eq. 2 on SE(3)**: the pose error e = [p_goal - p_O, log(R_goal R_O^T)] (a spatial
   rotation vector in B) drives a PI step delta = dt (k_p e + k_i integral e), bounded in speed;
   O' = (exp(delta_R) R_O, p_O + delta_p), i.e. the rigid displacement X_d = O' O^-1.
4. **Eq. 3**: contacts fixed in O for the cycle move to p_i' = O' p_i^o = X_d p_i. The pads
   are flat and cannot roll (FACTS s2), so each pad's whole frame moves with the object:
   X_Ti' = X_d X_Ti, which moves its contact point exactly to p_i' and turns the pad with O.
5. **Force plan** (Fig. 5): directions from each contact to the contacts' centroid p-bar;
   magnitudes closest to f_d with zero resultant (for two pads: both f_d).
6. **Composite control** (Sec. V): position at the higher priority through the PI of Eq. 2, force
   through a P term along the planned direction: the effective tip target moves by
   u_i = k_f dt (f_plan,i - f_i) d_i on top of step 4.
7. **Differential IK** of all tips at once (an injected :class:`TipMotionSolver`, e.g. mink's QP
   with joint limits) gives the joint velocities; their change is bounded (acceleration limit)
   and the command integrates them (it is incremental: q_cmd += qdot dt). The sent target leads
   by the servo's velocity lag (``servo_lag_s * qdot``: velocity feed-forward).

The vision-guided grasp (Sec. IV a) closes each pad along its own normal onto the grasp point z0
below the marker until its blob force exceeds ``f_contact_n``; with every pad touching, the grasp
force ramps to f_d under the composite controller holding the pose the grasp found.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from inhand.control.force_balance import balanced_forces
from inhand.control.interface import (
    Command,
    ControlStatus,
    Observation,
    Status,
    Task,
    fault_hold,
)
from inhand.control.visuotactile_config import MoveObjectTask, VisionGraspTask, VisuotactileConfig
from inhand.errors import ConfigError
from inhand.estimation.blob_window import BlobWindow, SmoothedContact
from inhand.estimation.grasped_pose import GraspedPoseEstimate, GraspedPoseFilter
from inhand.kinematics.tip_chain import KinematicChain
from inhand.sensors.readings import PoseMeasurement, TactileImage
from inhand.spatial.rotations import so3_exp, so3_log

__all__ = ["TipMotionSolver", "VisuotactileController"]

FloatArray = NDArray[np.float64]
_EXACT_BALANCE = 1e6  # the zero-resultant plan of Fig. 5 as the stiff limit of balanced_forces


class TipMotionSolver(Protocol):
    """Differential IK of all tips: joint velocities moving each tip frame toward its target."""

    def velocities(
        self, q: FloatArray, targets_X_BT: Sequence[FloatArray], dt: float
    ) -> FloatArray: ...


def _clip_norm(v: FloatArray, limit: float) -> FloatArray:
    n = float(np.linalg.norm(v))
    return v if n <= limit else v * (limit / n)


def pose_error(X_BO: FloatArray, X_BO_goal: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Eq. 2's O_goal - O on SE(3): position error (m) and spatial rotation vector (rad), in B."""
    e_p = X_BO_goal[:3, 3] - X_BO[:3, 3]
    e_R = so3_log(X_BO_goal[:3, :3] @ X_BO[:3, :3].T)
    return e_p, e_R


class VisuotactileController:
    """Composite position/force control of an unknown object between flat tactile pads.

    Args:
        config: gains, rates and filters.
        chains: one chain per contact (its tip frame T is the pad's frame, z out of the face).
        solver: the differential IK of all tips (same order as ``chains``).
        X_BC: the camera's reference frame in the robot base frame B (its calibration), 4x4.
        pad_sensors: per chain, the name of its tactile reading.
        camera_sensor: the name of the marker pose reading.
        lower, upper: the robot's joint limits, rad (the command stays inside).
    """

    def __init__(
        self,
        config: VisuotactileConfig,
        chains: Sequence[KinematicChain],
        solver: TipMotionSolver,
        *,
        X_BC: FloatArray,
        pad_sensors: Sequence[str],
        camera_sensor: str,
        lower: FloatArray,
        upper: FloatArray,
    ) -> None:
        if len(pad_sensors) != len(chains) or len(chains) < 2:
            raise ConfigError(
                f"need one pad sensor per chain and at least two contacts, got "
                f"{len(chains)} chains and pad sensors {list(pad_sensors)}"
            )
        self.config = config
        self._chains = tuple(chains)
        self._solver = solver
        self._pads = tuple(pad_sensors)
        self._camera = camera_sensor
        self._lower, self._upper = np.asarray(lower, float), np.asarray(upper, float)
        self._pose = GraspedPoseFilter(config.pose, X_BC)
        self._windows = tuple(BlobWindow(config.tactile) for _ in chains)
        self._held = False
        self._task: Task = VisionGraspTask()
        self._q_cmd = np.zeros(0)
        self._dq = np.zeros(0)
        self._reset_task_state()

    # -- task ----------------------------------------------------------------------------------

    def reset(self, observation: Observation, task: Task) -> None:
        """Start ``task``; the perception windows and the grasp carry over between tasks."""
        if not isinstance(task, VisionGraspTask | MoveObjectTask):
            raise ConfigError(f"the visuotactile controller takes a VisionGraspTask or a "
                              f"MoveObjectTask, got {type(task).__name__}")  # fmt: skip
        if isinstance(task, MoveObjectTask) and not self._held:
            raise ConfigError("a MoveObjectTask needs a held object: run a VisionGraspTask first")
        self._task = task
        self._q_cmd = np.array(observation.q_command, dtype=float)
        if self._dq.shape != self._q_cmd.shape:
            self._dq = np.zeros_like(self._q_cmd)
        self._reset_task_state()
        self._goal = task.X_BO_goal if isinstance(task, MoveObjectTask) else None
        self._R_approach = [c.fk(self._q_cmd[list(c.joint_indices)])[:3, :3] for c in self._chains]

    def _reset_task_state(self) -> None:
        self._integral = np.zeros(6)
        self._t0: float | None = None
        self._t_ramp: float | None = None
        self._no_contact_s = np.zeros(len(self._chains))
        self._goal: FloatArray | None = None

    # -- tick ----------------------------------------------------------------------------------

    def step(self, observation: Observation) -> tuple[Command, ControlStatus]:
        """One tick: perceive, plan the tip motions (Eqs. 2-3, Fig. 5), joint command (IK)."""
        q = np.asarray(observation.joints.q, dtype=float)
        if q.shape != self._q_cmd.shape or not np.all(np.isfinite(q)):
            return fault_hold(observation, f"joint reading of shape {q.shape} is not usable")
        t = observation.t
        if self._t0 is None:
            self._t0 = t
        X_BT = [c.fk(q[list(c.joint_indices)]) for c in self._chains]
        contacts = self._perceive(observation, X_BT)
        pose = self._pose.estimate(t, X_BT, held=self._held)
        if not pose.valid:
            return self._command(q, X_BT, ControlStatus(code=Status.OK, reason="no marker yet"))
        if not self._held:
            targets, status = self._approach(t, X_BT, contacts, pose)
        else:
            targets, status = self._manipulate(t, X_BT, contacts, pose)
        return self._command(q, targets, status)

    def _perceive(self, observation: Observation, X_BT: list[FloatArray]) -> list[SmoothedContact]:
        self._pose.record_tips(observation.joints.t, X_BT)
        vision = observation.readings.get(self._camera)
        if isinstance(vision, PoseMeasurement):
            self._pose.add(vision)
        out = []
        for window, name in zip(self._windows, self._pads, strict=True):
            image = observation.readings.get(name)
            if isinstance(image, TactileImage):
                window.add(image)
            out.append(window.contact())
        return out

    def _approach(
        self,
        t: float,
        X_BT: list[FloatArray],
        contacts: list[SmoothedContact],
        pose: GraspedPoseEstimate,
    ) -> tuple[list[FloatArray], ControlStatus]:
        """Sec. IV a): each pad closes along its normal onto the grasp point below the marker."""
        cfg, dt = self.config, self.config.dt
        g = pose.X_BO[:3, 3] - np.array([0.0, 0.0, cfg.grasp_offset_m])
        targets = []
        for X, c, R0 in zip(X_BT, contacts, self._R_approach, strict=True):
            n, p = X[:3, 2], X[:3, 3]
            lateral = (g - p) - n * float(n @ (g - p))
            step = _clip_norm(2.0 * lateral * dt, cfg.max_speed_m_s * dt)
            if not c.in_contact and float(np.linalg.norm(lateral)) < 0.005:
                step = step + cfg.approach_speed_m_s * dt * n
            target = np.eye(4)
            target[:3, :3], target[:3, 3] = R0, p + step
            targets.append(target)
        if all(c.in_contact for c in contacts):
            self._held = True
            self._pose.reset_window()
            self._goal = pose.X_BO.copy()
            self._t_ramp = t
            return X_BT, ControlStatus(code=Status.OK, reason="contact: ramping the grasp force")
        touching = sum(c.in_contact for c in contacts)
        return targets, ControlStatus(
            code=Status.OK,
            reason=f"approaching ({touching}/{len(contacts)} pads touch)",
            telemetry={"touching": float(touching)},
        )

    def _force_target(self, t: float) -> float:
        cfg = self.config
        if self._t_ramp is None:
            return cfg.f_desired_n
        a = min(1.0, max(0.0, (t - self._t_ramp) / cfg.ramp_s))
        return cfg.f_contact_n + a * (cfg.f_desired_n - cfg.f_contact_n)

    def _manipulate(
        self,
        t: float,
        X_BT: list[FloatArray],
        contacts: list[SmoothedContact],
        pose: GraspedPoseEstimate,
    ) -> tuple[list[FloatArray], ControlStatus]:
        """Eqs. 2-3, the Fig. 5 force plan and the composite P force term (module docstring)."""
        cfg, dt = self.config, self.config.dt
        for i, c in enumerate(contacts):
            self._no_contact_s[i] = 0.0 if c.in_contact else self._no_contact_s[i] + dt
        lost = [self._pads[i] for i in np.flatnonzero(self._no_contact_s > cfg.lost_contact_s)]
        if lost:
            return X_BT, ControlStatus(code=Status.LOST_CONTACT, reason=f"no contact on {lost}")
        goal = self._goal if self._goal is not None else pose.X_BO
        e_p, e_R = pose_error(pose.X_BO, goal)
        e = np.concatenate([e_p, e_R])
        gains_p = np.array([cfg.kp_position] * 3 + [cfg.kp_rotation] * 3)
        gains_i = np.array([cfg.ki_position] * 3 + [cfg.ki_rotation] * 3)
        limits = np.array([cfg.integral_limit_m] * 3 + [cfg.integral_limit_rad] * 3)
        inside = np.array(
            [float(np.linalg.norm(e_p)) < cfg.integral_zone_m] * 3
            + [float(np.linalg.norm(e_R)) < cfg.integral_zone_rad] * 3
        )
        self._integral = np.clip(self._integral + inside * e * dt, -limits, limits)
        u = gains_p * e + gains_i * self._integral
        d_p = _clip_norm(u[:3], cfg.max_speed_m_s) * dt
        d_R = _clip_norm(u[3:], cfg.max_rotation_rad_s) * dt
        X_d = np.eye(4)
        X_d[:3, :3] = so3_exp(d_R)
        X_d[:3, 3] = pose.X_BO[:3, 3] + d_p - X_d[:3, :3] @ pose.X_BO[:3, 3]  # X_d = O' O^-1
        p_c = np.array(
            [X[:3, :3] @ np.array([*c.centroid_P, 0.0]) + X[:3, 3] for X, c in zip(X_BT, contacts)]
        )
        towards = p_c.mean(axis=0) - p_c
        d = towards / np.maximum(np.linalg.norm(towards, axis=1, keepdims=True), 1e-9)
        f_d = self._force_target(t)
        f_plan = balanced_forces(d, f_d, 0.2 * f_d, 3.0 * f_d, weight=_EXACT_BALANCE)
        f_meas = np.array([c.force_n for c in contacts])
        targets = []
        for X, d_i, df in zip(X_BT, d, f_plan - f_meas, strict=True):
            target = X_d @ X
            target[:3, 3] += cfg.k_force_m_per_ns * dt * df * d_i
            targets.append(target)
        telemetry: dict[str, float | FloatArray] = {
            "position_error_m": float(np.linalg.norm(e_p)),
            "rotation_error_rad": float(np.linalg.norm(e_R)),
            "force_target_n": f_plan,
            "force_n": f_meas,
            "vision_fresh": float(pose.fresh),
        }
        ramping = self._t_ramp is not None and t - self._t_ramp < cfg.ramp_s
        settled = not ramping and bool(np.all(np.abs(f_plan - f_meas) < 0.2 * f_d))
        code = Status.HOLDING if settled and isinstance(self._task, VisionGraspTask) else Status.OK
        return targets, ControlStatus(code=code, telemetry=telemetry)

    def _command(
        self, q: FloatArray, targets: list[FloatArray], status: ControlStatus
    ) -> tuple[Command, ControlStatus]:
        """Joint velocities from the IK, acceleration-limited, integrated into the command."""
        cfg, dt = self.config, self.config.dt
        qdot = np.asarray(self._solver.velocities(q, targets, dt), dtype=float)
        if qdot.shape != q.shape or not np.all(np.isfinite(qdot)):
            return fault_hold_command(self._q_cmd, f"IK gave {qdot!r}")
        change = qdot * dt - self._dq
        worst = float(np.max(np.abs(change))) if change.size else 0.0
        a = cfg.max_joint_accel_rad_s2 * dt * dt
        self._dq = self._dq + change * (1.0 if worst <= a else a / worst)  # keeps the direction
        self._q_cmd = np.clip(self._q_cmd + self._dq, self._lower, self._upper)
        q_target = self._q_cmd + cfg.servo_lag_s * self._dq / dt
        return Command(q_target=np.clip(q_target, self._lower, self._upper)), status


def fault_hold_command(q_cmd: FloatArray, reason: str) -> tuple[Command, ControlStatus]:
    """Hold the controller's own last command with a FAULT status."""
    return Command(q_target=q_cmd.copy()), ControlStatus(code=Status.FAULT, reason=reason)
