"""Graph-rigidity force planning and penetration-based execution for fragile objects (paper s3).

A LEAP-like hand with position servos moves an object whose shape it does not know along a
path, with no touch sensing: it sees the camera's tag pose, its joint encoders and its servos'
torques (a real LEAP hand's present current). Each tick:

1. **Object pose.** The camera's tag poses are averaged relative to the grasp frame G fitted
   (Kabsch) to the measured fingertip centres, so the window does not lag the grasp's own
   motion (:class:`~inhand.estimation.grasped_pose.GraspedPoseFilter`).
2. **Rigid motion** (Sec. II.B, Eq. 3). The object twist (u, w) is the path reference's
   velocity plus PI on the tag's position error and P on its orientation error; the
   fingertips' anchors (their contact points' centres) move with it, v_i = u + w x (p_i - p_o),
   so R(x) v_c = 0 holds by construction: the distances of the contact graph stay as grasped.
3. **Force plan** (Sec. II.C). f_c = f_ope + f_int,R + f_int,mu for the quasi-static wrench
   M (a - g) (Eq. 2, measured mass M, the hand's gravity direction), the edges' squeeze and the
   friction cones (:func:`~inhand.control.rigidity_forces.plan_contact_forces`). The contact
   normals are estimated as pointing from each anchor to the anchors' centroid (the shape is
   unknown).
4. **Penetration** (Sec. II.C). Each fingertip's virtual target is its anchor pushed in by
   D_i = diag(k) f_ci (by default its normal part only, ``penetration``), plus an outer
   loop's offset that closes on the servo-torque force estimate along the normal
   (displacement is not force: FACTS s3); a fingertip whose push vanishes closes in again.
   SLSQP with analytic gradients finds the joints
   (:func:`~inhand.kinematics.penetration_ik.solve_penetration_ik`), and the hand's gravity
   holding torques over kp are added to the command.

Before the task: each finger closes until it stalls on the object (encoders only), then a
press test (three slewed steps into the object, the hand-over still holding it) identifies k
per finger (:func:`~inhand.estimation.tip_stiffness.fit_tip_stiffness`), or the paper's k is
used.

``mode="baseline"`` is the paper's comparison: the same motion with a fixed squeeze (a fixed
depth k f along each normal), no force planning and no force loop.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from inhand.control.interface import (
    Command,
    ControlStatus,
    Observation,
    Status,
    Task,
    fault_hold,
)
from inhand.control.rigidity_config import FragileGraspTask, RigidityConfig, TrackPathTask
from inhand.control.rigidity_forces import (
    ContactForcePlan,
    plan_contact_forces,
    quasi_static_wrench,
)
from inhand.errors import ConfigError
from inhand.estimation.grasped_pose import GraspedPoseConfig, GraspedPoseFilter
from inhand.estimation.tip_stiffness import fit_tip_stiffness
from inhand.kinematics.chain import point_jacobian
from inhand.kinematics.hand import FingerKinematics, HandKinematics
from inhand.kinematics.penetration_ik import solve_penetration_ik
from inhand.sensors.readings import JointEffort, PoseMeasurement
from inhand.spatial.polyline import PathReference
from inhand.spatial.rigidity import (
    ContactGraph,
    complete_graph,
    edge_lengths,
    total_relative_deviation_pct,
)
from inhand.spatial.rotations import so3_log

__all__ = ["RigidityController"]

FloatArray = NDArray[np.float64]


def _unit_rows(v: FloatArray) -> FloatArray:
    return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-12)


def _clip(v: FloatArray, limit: float) -> FloatArray:
    n = float(np.linalg.norm(v))
    return v if n <= limit else v * (limit / n)


class RigidityController:
    """s3's dual-layer controller (module docstring).

    Args:
        config: gains, rates, the planner's and the IK's settings.
        hand: the hand's kinematics (robot knowledge).
        X_BC: the camera's pose in the hand's base frame B (extrinsic calibration).
        camera_sensor: the camera's reading name.
        effort_sensor: the servo torques' reading name.
        graph: the contact graph (default: complete on the fingers, s3 Fig. 3).
    """

    def __init__(
        self,
        config: RigidityConfig,
        hand: HandKinematics,
        *,
        X_BC: ArrayLike,
        camera_sensor: str,
        effort_sensor: str,
        graph: ContactGraph | None = None,
    ) -> None:
        self.config = config
        self.hand = hand
        self._fingers = tuple(hand.fingers)
        self._m = len(self._fingers)
        self._graph = complete_graph(self._m) if graph is None else graph
        self._camera, self._effort = camera_sensor, effort_sensor
        self._pose = GraspedPoseFilter(
            GraspedPoseConfig(window=config.pose_window, reference="tips"), X_BC
        )
        self._radius = np.array([f.tip_radius for f in self._fingers])
        self._q_cmd = np.zeros(hand.n_joints)
        self._task: Task | None = None
        self._grasp: FragileGraspTask | None = None
        self._forces = config.forces
        self._phase = "idle"
        self._reset_grasp_state()

    # -- state ---------------------------------------------------------------------------------

    def _reset_grasp_state(self) -> None:
        m = self._m
        self._t_phase = 0.0
        self._tau_samples: list[FloatArray] = []
        self._tau0: FloatArray | None = None
        self._anchor = np.zeros((m, 3))
        self._touched = np.zeros(m, dtype=bool)
        self._close_history: list[tuple[float, FloatArray, FloatArray]] = []
        self._press_step = 0
        self._press_samples: list[tuple[FloatArray, FloatArray]] = []
        self._press_depth = np.zeros(m)
        self._press_cmd = np.zeros(m)
        self._ramp_from: FloatArray | None = None
        self._press_window: list[FloatArray] = []
        self._k = np.zeros((m, 3))
        self._offset = np.zeros((m, 3))
        self._lost_since = np.full(m, np.inf)
        self._push = np.zeros((m, 3))
        self._push_fresh = False
        self._tips_ref: FloatArray | None = None
        self._d0: FloatArray | None = None
        self._path: PathReference | None = None
        self._X_BT0 = np.eye(4)
        self._t_track = 0.0
        self._integral = np.zeros(3)

    @property
    def phase(self) -> str:
        """What the controller is doing: idle, bias, close, press, hold, track."""
        return self._phase

    @property
    def path_start_B(self) -> FloatArray:
        """The tag's estimated pose in B when the path started (the path's frame), 4x4."""
        return self._X_BT0.copy()

    @property
    def stiffness_m_per_n(self) -> FloatArray:
        """The k in use per finger, m/N, (m, 3) (zeros before it is known)."""
        return self._k.copy()

    # -- task ----------------------------------------------------------------------------------

    def reset(self, observation: Observation, task: Task) -> None:
        """Start ``task``: a :class:`FragileGraspTask` (close, identify k, hold) or, on a held
        object, a :class:`TrackPathTask`."""
        if isinstance(task, FragileGraspTask):
            self._grasp = task
            self._task = task
            self._q_cmd = np.asarray(observation.q_command, dtype=float).copy()
            self._reset_grasp_state()
            self._phase = "bias"
            self._t_phase = observation.t
            self._anchor = self._tip_centres(self._q_cmd)
            self._forces = dataclasses.replace(
                self.config.forces, mu=task.mu, f_max_n=task.max_force_n, squeeze_n=task.squeeze_n
            )
            return
        if isinstance(task, TrackPathTask):
            if self._phase not in ("hold", "track"):
                raise ConfigError(
                    f"a path needs a held object: the controller is in phase {self._phase!r}"
                )
            p = self._tip_centres(np.asarray(observation.joints.q, dtype=float))
            estimate = self._pose.estimate(observation.t, [self._grasp_frame(p)])
            if not estimate.valid:
                raise ConfigError("no camera pose of the object yet: cannot start a path")
            self._task = task
            self._X_BT0 = estimate.X_BO.copy()
            self._path = PathReference(task.path_T, task.speed_m_s, task.dwell_s)
            self._t_track = observation.t
            self._integral = np.zeros(3)
            self._phase = "track"
            self._d0 = edge_lengths(p, self._graph)
            return
        raise ConfigError(
            f"RigidityController takes a FragileGraspTask or a TrackPathTask, got {type(task)}"
        )

    # -- perception ----------------------------------------------------------------------------

    def _tip_centres(self, q: FloatArray) -> FloatArray:
        return self.hand.tip_centres(q)

    def _grasp_frame(self, p: FloatArray) -> FloatArray:
        """G: the rigid motion of the measured tip centres ``p`` since the grasp (Kabsch),
        4x4."""
        if self._tips_ref is None:
            self._tips_ref = p
        c_now, c_ref = p.mean(axis=0), self._tips_ref.mean(axis=0)
        R = Rotation.align_vectors(p - c_now, self._tips_ref - c_ref)[0].as_matrix()
        X = np.eye(4)
        X[:3, :3], X[:3, 3] = R, c_now - R @ c_ref
        return X

    def _holding(self, q: FloatArray) -> FloatArray:
        """Joint torques that hold the fingers against gravity at q (the hand's mass model;
        zeros without one), N m."""
        if self._grasp is None:
            return np.zeros(self.hand.n_joints)
        return self.hand.holding_torques(q, self._grasp.g_B)

    def _normal_push(self, q: FloatArray, tau: FloatArray) -> FloatArray:
        """Each finger's push along its contact normal from its contact torques ``tau`` (servo
        less gravity less bias), (m, 3) N: the least-squares f_n of J^T n f_n = tau.

        One unknown per finger, not the 3-D pinv(J^T) tau: with 2.6 mN m of current noise the
        full estimate's weakest direction (a LEAP finger's Jacobian has sigma_min ~ 1 cm)
        carries several newtons of noise, and near a singular posture thousands.
        """
        n = self._normals()
        out = np.zeros((self._m, 3))
        for i, f in enumerate(self._fingers):
            idx = list(f.joint_indices)
            J = point_jacobian(f.chain, q[idx], np.asarray(f.tip_center_L, dtype=float))
            a = J.T @ n[i]
            out[i] = n[i] * float(a @ tau[idx]) / max(float(a @ a), 1e-12)
        return out

    def _perceive(self, observation: Observation, p: FloatArray) -> FloatArray:
        """Record the grasp frame of the measured tip centres ``p``, add a fresh camera
        sample, update the servo force estimate; returns G."""
        X_BG = self._grasp_frame(p)
        self._pose.record_tips(observation.joints.t, [X_BG])
        vision = observation.readings.get(self._camera)
        if isinstance(vision, PoseMeasurement):
            self._pose.add(vision)
        effort = observation.readings.get(self._effort)
        self._push_fresh = False
        if isinstance(effort, JointEffort) and effort.valid:
            tau_g = self._holding(np.asarray(observation.joints.q, dtype=float))
            if self._phase == "bias":
                self._tau_samples.append(np.asarray(effort.tau, dtype=float) - tau_g)
            elif self._tau0 is not None:
                tau = np.asarray(effort.tau, dtype=float) - tau_g - self._tau0
                self._push = self._normal_push(np.asarray(observation.joints.q, dtype=float), tau)
                self._push_fresh = True
        return X_BG

    # -- tick ----------------------------------------------------------------------------------

    def step(self, observation: Observation) -> tuple[Command, ControlStatus]:
        """One tick of the current phase (module docstring)."""
        q = np.asarray(observation.joints.q, dtype=float)
        if q.shape != self._q_cmd.shape or not np.all(np.isfinite(q)):
            return fault_hold(observation, f"joint reading of shape {q.shape} is not usable")
        if self._grasp is None:
            return fault_hold(observation, "step before reset with a FragileGraspTask")
        p = self._tip_centres(q)  # measured tip centres: once per tick
        X_BG = self._perceive(observation, p)
        t = observation.t
        if self._phase == "bias":
            return self._bias(t)
        if self._phase == "close":
            return self._close(t, p)
        if self._phase == "press":
            return self._press(t)
        return self._hold_or_track(t, p, X_BG)

    def _bias(self, t: float) -> tuple[Command, ControlStatus]:
        """Average the servo torques less the gravity model's in free air: the bias left (the
        servos' offsets, unmodelled mass); the estimate subtracts both."""
        if t - self._t_phase >= self.config.tau_bias_s and self._tau_samples:
            self._tau0 = np.mean(self._tau_samples, axis=0)
            self._phase = "close"
        return self._command(None, ControlStatus(code=Status.OK, reason="measuring servo bias"))

    def _close(self, t: float, measured: FloatArray) -> tuple[Command, ControlStatus]:
        """Each fingertip closes towards the grasp centre until it stalls on the object.

        Touch is read from the encoders, not from the servo torques: a fingertip that advanced
        less than ``stall_fraction`` of its commanded advance over the last ``stall_window_s``
        has met something (the torque estimate's noise and the fingers' changing gravity load
        are as large as a light touch on a kp-3 servo: FACTS s3).
        """
        assert self._grasp is not None
        cfg = self.config
        to_centre = self._grasp.center_B - self._anchor
        direction = np.array(
            [
                self._grasp.approach_B.get(f.name, v)
                for f, v in zip(self._fingers, to_centre, strict=True)
            ]
        )
        direction = _unit_rows(direction)
        self._close_history.append((t, self._anchor.copy(), measured))
        while self._close_history and self._close_history[0][0] < t - cfg.stall_window_s:
            self._close_history.pop(0)
        t0, anchor0, measured0 = self._close_history[0]
        if t - t0 >= 0.9 * cfg.stall_window_s:
            commanded = np.einsum("ij,ij->i", self._anchor - anchor0, direction)
            advanced = np.einsum("ij,ij->i", measured - measured0, direction)
            stalled = (commanded > 0.5 * cfg.close_speed_m_s * cfg.stall_window_s) & (
                advanced < cfg.stall_fraction * commanded
            )
            for i in np.flatnonzero(stalled & ~self._touched):
                self._touched[i] = True
                self._anchor[i] = measured[i]
        if np.any(~self._touched & (np.linalg.norm(to_centre, axis=1) < 0.005)):
            missing = [
                f.name for f, hit in zip(self._fingers, self._touched, strict=True) if not hit
            ]
            return self._command(
                None, ControlStatus(code=Status.FAULT, reason=f"no touch on {missing}")
            )
        step = cfg.close_speed_m_s * cfg.dt * direction
        self._anchor = self._anchor + step * (~self._touched)[:, None]
        if np.all(self._touched):
            self._phase = "press"
            self._t_phase = -math.inf
            self._press_step = -1
        n_touch = int(self._touched.sum())
        status = ControlStatus(
            code=Status.OK,
            reason=f"closing ({n_touch}/{self._m} touch)",
            telemetry={"touching": float(n_touch)},
        )
        return self._command(self._anchor, status)

    def _normals(self) -> FloatArray:
        """Inward contact normals: from each anchor towards the anchors' centroid."""
        return _unit_rows(self._anchor.mean(axis=0) - self._anchor)

    def _press(self, t: float) -> tuple[Command, ControlStatus]:
        """Press test: step into the object, record the pushes, then fit k per finger."""
        cfg = self.config
        n = self._normals()
        if self._push_fresh:
            self._press_window.append(self._push.copy())
        if self._press_step < 0 or t - self._t_phase >= cfg.press_settle_s:
            if self._press_step >= 0 and self._press_window:
                settled = np.mean(self._press_window[len(self._press_window) // 2 :], axis=0)
                f_n = np.einsum("ij,ij->i", settled, n)  # the push along each normal
                self._press_samples.append((self._press_depth[:, None] * n, f_n[:, None] * n))
            self._press_step += 1
            self._press_window = []
            self._t_phase = t
            if self._press_step >= len(cfg.press_steps_m):
                return self._finish_press()
        assert self._grasp is not None
        if self._press_samples:  # a finger pushing half the admissible force presses no deeper
            f_n = np.einsum("ij,ij->i", self._press_samples[-1][1], n)
            self._press_depth = np.where(
                f_n > 0.5 * self._grasp.max_force_n,
                self._press_depth,
                cfg.press_steps_m[self._press_step],
            )
        else:
            self._press_depth = np.full(self._m, cfg.press_steps_m[self._press_step])
        status = ControlStatus(
            code=Status.OK, reason=f"press test {cfg.press_steps_m[self._press_step] * 1e3:.1f} mm"
        )
        # slew to the new depth: a millimetre step of a servo overshoots onto the object (a
        # 0.86 N press peaked at 1.91 N on the water cup)
        slew = cfg.press_speed_m_s * cfg.dt
        self._press_cmd += np.clip(self._press_depth - self._press_cmd, -slew, slew)
        return self._command(self._anchor + self._press_cmd[:, None] * n, status)

    def _finish_press(self) -> tuple[Command, ControlStatus]:
        """k per finger from the press samples (isotropic: one pressing direction each)."""
        cfg = self.config
        for i in range(self._m):
            # differences from the first step: the touch point's error drops out (an intercept)
            d = np.array([s[0][i] for s in self._press_samples])
            f = np.array([s[1][i] for s in self._press_samples])
            keep = np.concatenate([[True], np.linalg.norm(np.diff(d, axis=0), axis=1) > 0])
            d, f = d[keep], f[keep]
            dd, df = (d[1:] - d[0], f[1:] - f[0]) if len(d) > 1 else (d, f)
            k = math.nan
            if np.all(df @ self._normals()[i] > 0):
                try:
                    k = float(fit_tip_stiffness(dd, df, isotropic=True).k_m_per_n[0])
                except ConfigError:  # pushes too small to fit: the finger is not pressing
                    k = math.nan
            self._k[i] = k if cfg.k_mode == "identified" else cfg.k_paper_m_per_n
        if cfg.k_mode == "identified" and not np.all(np.isfinite(self._k) & (self._k > 0)):
            return self._command(
                self._anchor,
                ControlStatus(code=Status.FAULT, reason=_k_fault(self._fingers, self._k[:, 0])),
            )
        self._phase = "hold"
        self._t_phase = math.inf  # set at the first hold tick
        # the hold's targets are blended in from the last press step's (no jump: a kp servo
        # stepped by millimetres overshoots onto the object)
        self._ramp_from = self._anchor + self._press_cmd[:, None] * self._normals()
        return self._command(self._ramp_from, ControlStatus(code=Status.OK, reason="k identified"))

    # -- hold and track ------------------------------------------------------------------------

    def _object_twist(
        self, t: float, X_BT: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(u, w, e_p): commanded object velocity (m/s, rad/s, about the tag) and the tag's
        position error, m, in B."""
        cfg = self.config
        if self._path is None:
            return np.zeros(3), np.zeros(3), np.zeros(3)
        r_T, v_T = self._path.at(t - self._t_track)
        R0, p0 = self._X_BT0[:3, :3], self._X_BT0[:3, 3]
        e_p = (R0 @ r_T + p0) - X_BT[:3, 3]
        self._integral = np.clip(self._integral + e_p * cfg.dt, -0.002, 0.002)
        u = R0 @ v_T + cfg.kp_position * e_p + cfg.ki_position * self._integral
        w = cfg.kp_rotation * so3_log(R0 @ X_BT[:3, :3].T)
        return (
            _clip(u, cfg.max_speed_m_s),
            _clip(w, math.radians(cfg.max_rotation_deg_s)),
            e_p,
        )

    def _hold_or_track(
        self, t: float, p: FloatArray, X_BG: FloatArray
    ) -> tuple[Command, ControlStatus]:
        assert self._grasp is not None
        cfg, dt, task = self.config, self.config.dt, self._grasp
        if not math.isfinite(self._t_phase):
            self._t_phase = t
        estimate = self._pose.estimate(t, [X_BG])
        u, w, e_p = np.zeros(3), np.zeros(3), np.zeros(3)
        if self._phase == "track" and estimate.valid:
            u, w, e_p = self._object_twist(t, estimate.X_BO)
            p_o = estimate.X_BO[:3, 3]
            self._anchor = self._anchor + (u + np.cross(w, self._anchor - p_o)) * dt
        n = self._normals()
        p_c = self._anchor + self._radius[:, None] * n
        if cfg.mode == "baseline":
            targets = self._anchor + self._k * (cfg.baseline_squeeze_n * n)
            plan = None
        else:
            plan = plan_contact_forces(
                p_c,
                p_c.mean(axis=0),
                n,
                quasi_static_wrench(task.mass_kg, task.g_B),
                self._forces,
                graph=self._graph,
            )
            if self._push_fresh and cfg.force_gain_per_s > 0:
                # along the normals only: the estimate's weak directions are noise (FACTS s3)
                err = np.einsum("ij,ij->i", plan.f_c_B - self._push, n)[:, None] * n
                self._offset += cfg.force_gain_per_s * dt * self._k * err
                norms = np.linalg.norm(self._offset, axis=1, keepdims=True)
                self._offset *= np.minimum(1.0, cfg.max_force_offset_m / np.maximum(norms, 1e-12))
            f_c = plan.f_c_B
            if cfg.penetration == "normal":
                f_c = np.einsum("ij,ij->i", f_c, n)[:, None] * n
            self._reclose(t, n, plan.normal_forces_n)
            targets = self._anchor + self._k * f_c + self._offset
        if self._ramp_from is not None:
            a = min(1.0, (t - self._t_phase) / cfg.hold_ramp_s)
            targets = (1.0 - a) * self._ramp_from + a * targets
            if a >= 1.0:
                self._ramp_from = None
        status = self._status(t, p, plan, e_p)
        return self._command(targets, status)

    def _reclose(self, t: float, n: FloatArray, f_plan_n: FloatArray) -> None:
        """A fingertip whose estimated push fell below ``reclose_fraction`` of its plan has
        left the object (no touch sensing tells): its anchor closes in again along its normal
        at the closing speed until the push returns."""
        cfg = self.config
        if self._push_fresh:
            f_est = np.einsum("ij,ij->i", self._push, n)
            lost = f_est < cfg.reclose_fraction * f_plan_n
            self._lost_since = np.where(lost, np.minimum(self._lost_since, t), np.inf)
        moving = t - self._lost_since >= cfg.reclose_after_s
        self._anchor = self._anchor + (cfg.close_speed_m_s * cfg.dt) * moving[:, None] * n

    def _status(
        self,
        t: float,
        p: FloatArray,
        plan: ContactForcePlan | None,
        e_p: FloatArray,
    ) -> ControlStatus:
        tel: dict[str, float | FloatArray] = {
            "tracking_error_m": float(np.linalg.norm(e_p)),
            "push_n": np.einsum("ij,ij->i", self._push, self._normals()),
            "trd_pct": self._trd(p),
        }
        if plan is not None:
            tel.update(
                f_c_n=np.linalg.norm(plan.f_c_B, axis=1),
                f_ope_n=np.linalg.norm(plan.f_ope_B, axis=1),
                f_int_r_n=np.linalg.norm(plan.f_int_R_B, axis=1),
                f_int_mu_n=np.linalg.norm(plan.f_int_mu_B, axis=1),
                plan_feasible=float(plan.feasible),
            )
        if self._phase == "hold":
            settled = self._ramp_from is None and t - self._t_phase >= self.config.hold_s
            code = Status.HOLDING if settled else Status.OK
            return ControlStatus(code=code, reason="holding", telemetry=tel)
        done = self._path is not None and t - self._t_track >= self._path.duration_s
        return ControlStatus(
            code=Status.DONE if done else Status.OK,
            reason="path done" if done else "tracking",
            telemetry=tel,
        )

    def _trd(self, p: FloatArray) -> float:
        """TRD of the measured tip centres ``p`` against their distances when the path
        started, % (s3 Sec. III.B.1); 0 before."""
        if self._d0 is None:
            return 0.0
        return float(total_relative_deviation_pct(edge_lengths(p, self._graph), self._d0))

    # -- command -------------------------------------------------------------------------------

    def _command(
        self, targets: FloatArray | None, status: ControlStatus
    ) -> tuple[Command, ControlStatus]:
        """The joints that put each fingertip centre on its target (SLSQP); None: hold."""
        if targets is not None:
            goal: Mapping[str, Sequence[float]] = {
                f.name: targets[i] for i, f in enumerate(self._fingers)
            }
            result = solve_penetration_ik(self.hand, goal, self._q_cmd, self.config.ik)
            if np.all(np.isfinite(result.q)):
                self._q_cmd = np.asarray(result.q, dtype=float)
        tel = dict(status.telemetry)
        tel["phase_index"] = float(_PHASES.index(self._phase))
        status = dataclasses.replace(status, telemetry=tel)
        q_target = self._q_cmd.copy()
        if self.config.gravity_feedforward:
            # a kp servo sags by tau_g / kp: command that much more (robot's mass model)
            q_target += self._holding(self._q_cmd) / self.hand.servo_stiffness_nm_per_rad
        return Command(q_target=q_target), status


_PHASES = ("idle", "bias", "close", "press", "hold", "track")


def _k_fault(fingers: tuple[FingerKinematics, ...], k_m_per_n: FloatArray) -> str:
    """Why the press test gave no usable k: each finger's value, in mm/N, the bad ones named."""
    found = {f.name: k for f, k in zip(fingers, k_m_per_n.tolist(), strict=True)}
    bad = [name for name, k in found.items() if not (math.isfinite(k) and k > 0)]
    parts = [f"{n} none" if n in bad else f"{n} {k * 1e3:.2f}" for n, k in found.items()]
    return (
        f"the press test found no stiffness for {', '.join(bad)} (their push did not rise "
        f"with depth); k per finger, mm/N: {', '.join(parts)}"
    )
