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
7. **Differential IK** of all tips at once (an injected :class:`TipMotionSolver`) gives the joint
   velocities, integrated into the command (q_cmd += qdot dt); the sent target leads by the
   servo's velocity lag (``servo_lag_s * qdot``: velocity feed-forward, FACTS s2).

The tip targets are anchored: at grasp closure the commanded tip poses X_GTi are frozen in a
grasp frame G; every tick G <- X_d G and the targets are G X_GTi plus each pad's integrated
force offset, solved by the IK from the *command* q_cmd. The Eq. 2 step is bounded in
acceleration at the object level, not in joint space. Why each of these (measurements):
docs/visuotactile.md, "Beyond the paper".

The vision-guided grasp (Sec. IV a) closes each pad along its own normal onto the grasp point z0
below the marker until its blob shows contact (``tactile.contact_force_n``); with every pad
touching, the grasp force ramps to f_d under the composite controller holding the pose the
grasp found.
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
    ) -> FloatArray:
        """Joint velocities (rad/s, the robot's joint vector) that bring each tip from its pose
        at ``q`` toward its target (4x4 in B, one per chain) in ``dt`` s, bounded."""
        ...


def _on_face(c_P: FloatArray) -> FloatArray:
    """A blob centroid as a point in P: (x, y) on a flat pad's face, or already (x, y, z)."""
    c = np.asarray(c_P, dtype=float)
    return c if c.shape == (3,) else np.array([c[0], c[1], 0.0])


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
        self._step = np.zeros(6)
        self._G = np.eye(4)
        self._X_GT: list[FloatArray] = []
        self._offsets_G = np.zeros((len(chains), 3))
        self._goal: FloatArray | None = None
        self._f_closure = np.zeros(0)
        self._reset_task_state()

    # -- task ----------------------------------------------------------------------------------

    def reset(self, observation: Observation, task: Task) -> None:
        """Start ``task``; perception, the grasp and the command carry over between tasks."""
        if not isinstance(task, VisionGraspTask | MoveObjectTask):
            raise ConfigError(f"the visuotactile controller takes a VisionGraspTask or a "
                              f"MoveObjectTask, got {type(task).__name__}")  # fmt: skip
        if isinstance(task, MoveObjectTask) and not self._held:
            raise ConfigError("a MoveObjectTask needs a held object: run a VisionGraspTask first")
        self._task = task
        q_sent = np.array(observation.q_command, dtype=float)
        if self._q_cmd.shape != q_sent.shape:  # first task: start from what was sent
            self._q_cmd, self._dq = q_sent, np.zeros_like(q_sent)
        self._reset_task_state()
        if isinstance(task, MoveObjectTask):
            self._goal = task.X_BO_goal
        self._R_approach = [X[:3, :3] for X in self._tips(self._q_cmd)]

    def _reset_task_state(self) -> None:
        self._integral = np.zeros(6)
        self._t_ramp: float | None = None
        self._no_contact_s = np.zeros(len(self._chains))
        self._goal = None

    def _tips(self, q: FloatArray) -> list[FloatArray]:
        return [c.fk(q[list(c.joint_indices)]) for c in self._chains]

    def object_pose(self, observation: Observation) -> FloatArray:
        """The controller's current estimate of the object (marker) frame in B, 4x4 (what its
        targets are set against; identity before the first marker sample)."""
        X_BT = self._tips(np.asarray(observation.joints.q, dtype=float))
        return self._pose.estimate(observation.t, X_BT, held=self._held).X_BO

    # -- tick ----------------------------------------------------------------------------------

    def step(self, observation: Observation) -> tuple[Command, ControlStatus]:
        """One tick: perceive, plan the tip motions (Eqs. 2-3, Fig. 5), joint command (IK)."""
        q = np.asarray(observation.joints.q, dtype=float)
        if q.shape != self._q_cmd.shape or not np.all(np.isfinite(q)):
            return fault_hold(observation, f"joint reading of shape {q.shape} is not usable")
        t = observation.t
        X_BT = self._tips(q)
        contacts = self._perceive(observation, X_BT)
        pose = self._pose.estimate(t, X_BT, held=self._held)
        if not pose.valid:
            status = ControlStatus(code=Status.OK, reason="no marker yet")
            return self._command(None, status)
        if not self._held:
            targets, status = self._approach(t, X_BT, contacts, pose)
        else:
            targets, status = self._manipulate(t, X_BT, contacts, pose)
        return self._command(targets, status)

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
    ) -> tuple[list[FloatArray] | None, ControlStatus]:
        """Sec. IV a): each pad closes along its normal onto the grasp point below the marker."""
        cfg, dt = self.config, self.config.dt
        g = pose.X_BO[:3, 3] - np.array([0.0, 0.0, cfg.grasp_offset_m])
        targets = []
        X_cmd = self._tips(self._q_cmd)
        for X, Xc, c, R0 in zip(X_BT, X_cmd, contacts, self._R_approach, strict=True):
            n, p = X[:3, 2], X[:3, 3]
            lateral = (g - p) - n * float(n @ (g - p))
            step = _clip_norm(cfg.approach_gain * lateral * dt, cfg.max_speed_m_s * dt)
            if not c.in_contact and float(np.linalg.norm(lateral)) < cfg.approach_gate_m:
                step = step + cfg.approach_speed_m_s * dt * n
            target = np.eye(4)
            target[:3, :3], target[:3, 3] = R0, Xc[:3, 3] + step
            targets.append(target)
        if all(c.in_contact for c in contacts):
            self._close_grasp(t, pose, np.array([c.force_n for c in contacts]))
            return None, ControlStatus(code=Status.OK, reason="contact: ramping the grasp force")
        touching = sum(c.in_contact for c in contacts)
        return targets, ControlStatus(
            code=Status.OK,
            reason=f"approaching ({touching}/{len(contacts)} pads touch)",
            telemetry={"touching": float(touching)},
        )

    def _close_grasp(self, t: float, pose: GraspedPoseEstimate, f_now_n: FloatArray) -> None:
        """Every pad touches: anchor the grasp frame on the commanded tips, start the ramp from
        the forces the contacts have now (a grasp taken over from another controller keeps its
        squeeze, contact by contact, instead of jumping to the plan)."""
        self._held = True
        self._f_closure = np.maximum(f_now_n, self.config.f_contact_n)
        self._pose.reset_window()
        self._goal = pose.X_BO.copy()
        self._t_ramp = t
        self._G = np.eye(4)
        self._X_GT = self._tips(self._q_cmd)
        self._offsets_G = np.zeros((len(self._chains), 3))
        self._step = np.zeros(6)

    def _force_plan(self, t: float, dirs: FloatArray) -> FloatArray:
        """Fig. 5's magnitudes for f_d along ``dirs``, blended in from the closure's forces over
        the ramp (s2 Sec. IV a: exert the planned grasp force)."""
        cfg = self.config
        lo, hi = cfg.force_bounds
        f_d = cfg.f_desired_n
        plan = balanced_forces(dirs, f_d, lo * f_d, hi * f_d, weight=_EXACT_BALANCE)
        if self._t_ramp is None or self._f_closure.shape != plan.shape:
            return plan
        a = min(1.0, max(0.0, (t - self._t_ramp) / cfg.ramp_s))
        return np.asarray((1.0 - a) * self._f_closure + a * plan, dtype=float)

    def _object_step(self, e: FloatArray) -> FloatArray:
        """Eq. 2's step [dp (m), dR (rad)] for this tick: PI on the pose error, bounded in speed
        and in acceleration (conditional integration, see the config)."""
        cfg, dt = self.config, self.config.dt
        inside = np.array([float(np.linalg.norm(e[:3])) < cfg.integral_zone_m] * 3
                          + [float(np.linalg.norm(e[3:])) < cfg.integral_zone_rad] * 3)  # fmt: skip
        limits = np.array([cfg.integral_limit_m] * 3 + [cfg.integral_limit_rad] * 3)
        self._integral = np.clip(self._integral + inside * e * dt, -limits, limits)
        kp = np.array([cfg.kp_position] * 3 + [cfg.kp_rotation] * 3)
        ki = np.array([cfg.ki_position] * 3 + [cfg.ki_rotation] * 3)
        u = kp * e + ki * self._integral
        want = np.concatenate([_clip_norm(u[:3], cfg.max_speed_m_s),
                               _clip_norm(u[3:], cfg.max_rotation_rad_s)]) * dt  # fmt: skip
        change = want - self._step
        self._step = self._step + np.concatenate(
            [_clip_norm(change[:3], cfg.max_accel_m_s2 * dt * dt),
             _clip_norm(change[3:], cfg.max_angular_accel_rad_s2 * dt * dt)]
        )  # fmt: skip
        return self._step

    def _manipulate(
        self,
        t: float,
        X_BT: list[FloatArray],
        contacts: list[SmoothedContact],
        pose: GraspedPoseEstimate,
    ) -> tuple[list[FloatArray] | None, ControlStatus]:
        """Eqs. 2-3, the Fig. 5 force plan and the composite P force term (module docstring)."""
        cfg, dt = self.config, self.config.dt
        for i, c in enumerate(contacts):
            self._no_contact_s[i] = 0.0 if c.in_contact else self._no_contact_s[i] + dt
        lost = [self._pads[i] for i in np.flatnonzero(self._no_contact_s > cfg.lost_contact_s)]
        if lost:
            return None, ControlStatus(code=Status.LOST_CONTACT, reason=f"no contact on {lost}")
        goal = self._goal if self._goal is not None else pose.X_BO
        e_p, e_R = pose_error(pose.X_BO, goal)
        d = self._object_step(np.concatenate([e_p, e_R]))
        X_d = np.eye(4)
        X_d[:3, :3] = so3_exp(d[3:])
        X_d[:3, 3] = pose.X_BO[:3, 3] + d[:3] - X_d[:3, :3] @ pose.X_BO[:3, 3]  # X_d = O' O^-1
        self._G = X_d @ self._G
        p_c = np.array([X[:3, :3] @ _on_face(c.centroid_P) + X[:3, 3]
                        for X, c in zip(X_BT, contacts, strict=True)])  # fmt: skip
        towards = p_c.mean(axis=0) - p_c
        dirs = towards / np.maximum(np.linalg.norm(towards, axis=1, keepdims=True), 1e-9)
        f_plan = self._force_plan(t, dirs)
        f_d = cfg.f_desired_n
        f_meas = np.array([c.force_n for c in contacts])
        push = cfg.k_force_m_per_ns * dt * (f_plan - f_meas)[:, None] * dirs  # in B
        self._offsets_G += push @ self._G[:3, :3]  # the offsets live in G
        targets = []
        for X_GT, off in zip(self._X_GT, self._offsets_G, strict=True):
            target = self._G @ X_GT
            target[:3, 3] = self._G[:3, :3] @ (X_GT[:3, 3] + off) + self._G[:3, 3]
            targets.append(target)
        telemetry: dict[str, float | FloatArray] = {
            "position_error_m": float(np.linalg.norm(e_p)),
            "rotation_error_rad": float(np.linalg.norm(e_R)),
            "force_target_n": f_plan,
            "force_n": f_meas,
            "vision_fresh": float(pose.fresh),
        }
        ramping = self._t_ramp is not None and t - self._t_ramp < cfg.ramp_s
        band = cfg.settled_force_fraction * f_d
        settled = not ramping and bool(np.all(np.abs(f_plan - f_meas) < band))
        code = Status.HOLDING if settled and isinstance(self._task, VisionGraspTask) else Status.OK
        return targets, ControlStatus(code=code, telemetry=telemetry)

    def _command(
        self, targets: list[FloatArray] | None, status: ControlStatus
    ) -> tuple[Command, ControlStatus]:
        """Joint velocities from the IK at the command, integrated into it; velocity
        feed-forward. No targets: hold still."""
        cfg, dt = self.config, self.config.dt
        if targets is None:
            qdot = np.zeros_like(self._q_cmd)
        else:
            qdot = np.asarray(self._solver.velocities(self._q_cmd, targets, dt), dtype=float)
        if qdot.shape != self._q_cmd.shape or not np.all(np.isfinite(qdot)):
            return _hold_command(self._q_cmd, f"IK gave {qdot!r}")
        change = qdot * dt - self._dq
        worst = float(np.max(np.abs(change))) if change.size else 0.0
        a = cfg.max_joint_accel_rad_s2 * dt * dt  # a safety bound; the object step is smooth
        self._dq = self._dq + change * (1.0 if worst <= a else a / worst)
        q_next = np.clip(self._q_cmd + self._dq, self._lower, self._upper)
        self._dq = q_next - self._q_cmd  # a joint stopped at its limit leads no further
        self._q_cmd = q_next
        q_target = self._q_cmd + cfg.servo_lag_s * self._dq / dt
        return Command(q_target=np.clip(q_target, self._lower, self._upper)), status


def _hold_command(q_cmd: FloatArray, reason: str) -> tuple[Command, ControlStatus]:
    """Hold the controller's own last command with a FAULT status."""
    return Command(q_target=q_cmd.copy()), ControlStatus(code=Status.FAULT, reason=reason)
