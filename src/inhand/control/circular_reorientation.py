"""Reorientation of an unknown object about any axis by circular fingertip paths (paper s1).

Algorithm 1 of s1 per tick and finger: the force error e = f - f_d moves the commanded fingertip
point p_f along the sensor normal (Sec. II.B, delta = +-lambda |e|); the fingertip frame is
carried into the rotation-axis frame, T_rf = T_wr^-1 T_wf, rotated, T_rf' = T(z_r, theta) T_rf,
and brought back, T_wf' = T_wr T_rf' (Sec. II.C); closed-form IK gives the finger's joints and the
hand moves only if every finger can reach (Sec. II.D).

``FeedbackMode.NONE`` is the paper's orientation loop: open loop in the object's orientation, it
stops when the commanded angle reaches gamma. ``FeedbackMode.TOUCH`` (the default, beyond the
paper) closes the loop on touch odometry: it keeps stepping until the estimated rotation reaches
the goal, steers each step's axis to cancel the estimated off-axis swing, and stops with
``REACH_LIMIT`` when the fingers can go no further or ``SLIPPING`` when the odometry residual says
the fingers slide instead of roll. Where taxel domes sense the surface normals, the estimate it
steers by is odometry's twist about u fused with the normals' turn
(:mod:`inhand.estimation.surface_normal_cue`; ``StoppingConfig.odometry_weight``), and it flags
the estimate while the two disagree or the cue is lost.

The force adjustment is the shared grasp keeping (:mod:`inhand.control.grasp_keeping`) in both
modes: the force law along a push axis (:class:`PushDirection`; by default the contact normal at
the start carried by the commanded rotation rather than the force direction, which friction
tilts), targets balanced over the push axes, and the fingertips' centroid held on its commanded
circle (the reference is the measured centroid at ``reset``, turned with every step taken).

The parameters are in :mod:`inhand.control.reorient_config`, re-exported here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inhand.control.fingertips import (
    FingertipState,
    finger_q,
    read_fingertips,
    set_finger_q,
    surface_normals_W,
)
from inhand.control.grasp_keeping import keep_grasp, tip_centroid
from inhand.control.interface import Command, ControlStatus, Observation, Status, Task, fault_hold
from inhand.control.reorient_config import (
    FeedbackMode,
    PushDirection,
    ReorientConfig,
    RotationSpeedConfig,
    StoppingConfig,
)
from inhand.control.tasks import ReorientTask
from inhand.errors import ConfigError
from inhand.estimation.surface_normal_cue import SurfaceNormalCue
from inhand.estimation.touch_odometry import (
    TouchOdometryState,
    initial_touch_odometry,
    update_touch_odometry_floats,
)
from inhand.kinematics.chain import forward_kinematics, link_pose_floats, point_jacobian_floats
from inhand.kinematics.finger_ik import IkResult, prepare_finger_ik, solve_finger_ik
from inhand.kinematics.hand import FingerKind, HandKinematics
from inhand.spatial.float_rotations import (
    matmul_floats,
    mul_transpose_floats,
    so3_exp_floats,
    so3_log_floats,
)
from inhand.spatial.rotations import swing_twist
from inhand.spatial.transforms import apply, make, rotation_about_line

__all__ = [
    "CircularReorientation",
    "FeedbackMode",
    "PushDirection",
    "ReorientConfig",
    "RotationSpeedConfig",
    "StoppingConfig",
]

FloatArray = NDArray[np.float64]

_IK_TOL_M = 1e-4  # a fingertip within 0.1 mm of its target has reached it
_RAMP_DOWN_SHARE = 2.0 / 3.0  # the ramp-down slows at most this share of the task's angle
#: The distal link's turn per radian of a step is learnt only from steps of at least this share
#: of the full step: in a smaller one (the start ramp, a step cut by the joint-step limit) the
#: tip's turn is mostly the force adjustment's, not the rotation's (docs/reorient.md, item 5).
_TIP_TURN_MIN_STEP_SHARE = 0.25
#: Bound on that turn, rad per rad, so rolling compensation never asks for many times the step.
_TIP_TURN_MAX = 2.0


@dataclass
class _FingerPlan:
    """Per-finger state carried between ticks."""

    X_WL: FloatArray
    """Commanded distal-link pose in {W}, 4x4 (T_wf = X_WL X_LF: the commanded {F})."""
    X_LF: FloatArray
    """The fingertip frame {F} in the distal link frame L (fixed on the sensor), 4x4."""
    normal0_W: FloatArray
    """The contact normal at the start, {W}."""
    tip_turn_W: FloatArray
    """Rotation vector of the distal link per radian of the last step, {W} (rolling model)."""


@dataclass
class _Progress:
    commanded_rad: float = 0.0
    unreachable_ticks: int = 0
    lost_ticks: int = 0
    odometry: TouchOdometryState = field(default_factory=initial_touch_odometry)
    q_prev: FloatArray | None = None
    centroid_ref_W: FloatArray = field(default_factory=lambda: np.zeros(3))
    residual_lp_m_s: float = 0.0
    ticks: int = 0
    R_cmd_W: FloatArray = field(default_factory=lambda: np.eye(3))
    """The rotation commanded so far (product of the steps actually taken)."""


class CircularReorientation:
    """The s1 controller (a :class:`Controller`); see the module docstring."""

    def __init__(self, config: ReorientConfig, hand: HandKinematics) -> None:
        self.config = config
        self.hand = hand
        self._plans: dict[str, _FingerPlan] = {}
        self._q_cmd = np.zeros(hand.n_joints)
        self._task: ReorientTask | None = None
        self._c_W = np.zeros(3)
        self._progress = _Progress()
        self._last_step: tuple[float, FloatArray] = (math.nan, np.eye(4))
        self._telemetry_keys = {  # per finger: its force and its force target, made once
            f.name: (f"{f.name}_force_n", f"{f.name}_target_n") for f in hand.fingers
        }
        self._tip_centres = {  # per finger: its dome centre in L as floats, for the IK
            f.name: tuple(f.tip_center_L.tolist()) for f in hand.fingers
        }
        self._normal_cue = SurfaceNormalCue((0.0, 0.0, 1.0))
        self._cue_seen = False  # the cue was valid at some tick of this rotation
        self._tolerance = math.radians(config.stopping.estimate_tolerance_deg)

    @property
    def rotation_point_W(self) -> FloatArray:
        """The point c the rotation axis passes through, in {W}, m."""
        return self._c_W.copy()

    def reset(self, observation: Observation, task: Task) -> None:
        """Set up {R} and each finger's {F} from the current grasp (s1 Sec. II.A)."""
        if not isinstance(task, ReorientTask):
            raise ConfigError(
                f"CircularReorientation needs a ReorientTask, got {type(task).__name__}"
            )
        self._task = task
        for f in self.hand.fingers:  # the IK's tables now, not in the first tick
            prepare_finger_ik(f)
        self._q_cmd = np.asarray(observation.q_command, dtype=float).copy()
        tips = read_fingertips(self.hand, observation, min_force_n=self.config.min_contact_force_n)
        touching = [t for t in tips.values() if t.contact.valid]
        if task.point_W is not None:
            self._c_W = np.asarray(task.point_W, dtype=float)
        else:
            self._c_W = np.mean([t.p_W for t in (touching or tips.values())], axis=0)
        self._plans = {}
        for f in self.hand.fingers:
            tip = tips[f.name]
            if tip.contact.valid:
                p_L, z_L = tip.contact.p_L, tip.contact.normal_L
            else:  # no contact: take the dome's pole as the fingertip point
                z_L = np.array([0.0, 0.0, 1.0])
                p_L = f.tip_center_L + f.tip_radius * z_L
            X_LF = make(_fingertip_rotation(z_L), p_L)
            self._plans[f.name] = _FingerPlan(
                X_WL=forward_kinematics(f.chain, finger_q(f, self._q_cmd)),
                X_LF=X_LF,
                normal0_W=tip.X_WL[:3, :3] @ z_L,
                tip_turn_W=self._initial_tip_turn(f.kind, task.axis_W),
            )
        self._progress = _Progress(
            q_prev=np.asarray(observation.joints.q, dtype=float).copy(),
            centroid_ref_W=tip_centroid(self.hand, tips),
        )
        self._normal_cue = SurfaceNormalCue(task.axis_W)  # the second cue (taxel domes only)
        self._normal_cue.start(surface_normals_W(tips))
        self._cue_seen = False

    def step(self, observation: Observation) -> tuple[Command, ControlStatus]:
        """One iteration of s1 Algorithm 1 (plus the touch outer loop in TOUCH mode)."""
        if self._task is None:
            return fault_hold(observation, "step before reset")
        cfg, task, prog = self.config, self._task, self._progress
        stop = cfg.stopping
        tips = read_fingertips(self.hand, observation, min_force_n=cfg.min_contact_force_n)
        keys = self._telemetry_keys
        telemetry: dict[str, float] = {keys[n][0]: t.contact.force_n for n, t in tips.items()}
        lost = [n for n, t in tips.items() if not t.contact.valid]

        self._update_odometry(observation, tips)
        alpha = min(1.0, cfg.control_dt / stop.slip_window_s)
        prog.residual_lp_m_s += alpha * (prog.odometry.residual_rms_m_s - prog.residual_lp_m_s)
        prog.ticks += 1
        telemetry["odometry_residual_lp_m_s"] = prog.residual_lp_m_s
        twist, swing = swing_twist(prog.odometry.R_WO, task.axis_W)
        telemetry.update(
            commanded_angle_rad=float(np.sign(task.angle_rad)) * abs(prog.commanded_rad),
            estimated_angle_rad=twist,
            odometry_angle_rad=twist,
            odometry_share=1.0,
            estimated_off_axis_rad=swing,
            odometry_slip_m=prog.odometry.slip_m,
            odometry_residual_m_s=prog.odometry.residual_rms_m_s,
            estimate_flagged=0.0,
        )
        correction = None  # rad added to odometry's twist about u: the fused estimate's
        if self._normal_cue.started:  # the second cue, where the fingertips sense it
            cue = self._normal_cue.read(surface_normals_W(tips))
            if cue.valid:  # fused: w odometry + (1 - w) cue (StoppingConfig.odometry_weight)
                correction = (1.0 - stop.odometry_weight) * (cue.angle_rad - twist)
                telemetry["surface_normal_angle_rad"] = cue.angle_rad
                telemetry["estimated_angle_rad"] = twist + correction
                telemetry["odometry_share"] = stop.odometry_weight
                telemetry["estimate_flagged"] = float(abs(twist - cue.angle_rad) > self._tolerance)
                self._cue_seen = True
            elif self._cue_seen:  # the check is lost (a finger off, normals along u): unverified
                telemetry["estimate_flagged"] = 1.0
        axis_W, theta, goal_code = self._next_step(correction)
        if goal_code is not None:
            return self._hold(), ControlStatus(code=goal_code, telemetry=telemetry)
        settled = prog.ticks * cfg.control_dt >= stop.slip_window_s
        if (
            cfg.feedback is FeedbackMode.TOUCH
            and settled
            and prog.residual_lp_m_s > stop.slip_alarm_m_s
        ):
            return self._hold(), ControlStatus(
                code=Status.SLIPPING,
                reason=f"odometry residual {prog.residual_lp_m_s * 1e3:.1f} mm/s over "
                f"{stop.slip_window_s:g} s (alarm {stop.slip_alarm_m_s * 1e3:.1f} mm/s)",
                telemetry=telemetry,
            )

        push_W = self._adjust_forces(tips, telemetry)

        # s1 Sec. II.C-D: rotate every {F} about z_r by theta; move only if all fingers reach.
        solutions = self._solve(axis_W, theta, push_W)
        reachable = all(s.reachable for s in solutions.values())
        joint_step = self._largest_joint_step(solutions)
        if reachable and joint_step > cfg.max_joint_step_rad:  # slow down: servos lag
            theta *= cfg.max_joint_step_rad / joint_step
            solutions = self._solve(axis_W, theta, push_W)
            reachable = all(s.reachable for s in solutions.values())
        tried = solutions
        if not reachable:
            solutions = self._solve(axis_W, 0.0, push_W)  # force adjustment alone
            prog.unreachable_ticks += 1
            theta = 0.0
        else:
            prog.unreachable_ticks = 0
        if all(s.reachable for s in solutions.values()):
            self._commit(solutions, axis_W, theta)
            last_theta, T = self._last_step
            if last_theta != theta:  # the committed step is the last one solved, normally
                T = _rotation_about(axis_W, self._c_W, theta)
            prog.centroid_ref_W = apply(T, prog.centroid_ref_W)
            prog.R_cmd_W = T[:3, :3] @ prog.R_cmd_W
        else:  # nothing moves: drop this tick's force adjustment rather than let it pile up
            for f in self.hand.fingers:
                self._plans[f.name].X_WL = forward_kinematics(f.chain, finger_q(f, self._q_cmd))
        prog.commanded_rad += theta
        telemetry["ik_position_error_m"] = max(s.position_error_m for s in tried.values())
        if prog.unreachable_ticks >= stop.reach_patience_ticks:
            worst = max(tried, key=lambda n: tried[n].position_error_m)
            return self._hold(), ControlStatus(
                code=Status.REACH_LIMIT,
                reason=f"{worst} cannot follow its circle (IK miss "
                f"{tried[worst].position_error_m * 1e3:.2f} mm) after "
                f"{np.degrees(prog.commanded_rad):.1f} deg commanded",
                telemetry=telemetry,
            )
        prog.lost_ticks = prog.lost_ticks + 1 if lost else 0
        if prog.lost_ticks >= stop.contact_patience_ticks:
            return self._hold(), ControlStatus(
                code=Status.LOST_CONTACT,
                reason=f"no contact for {prog.lost_ticks} ticks: {', '.join(lost)}",
                telemetry=telemetry,
            )
        code = Status.OK if reachable else Status.UNREACHABLE
        reason = f"no contact: {', '.join(lost)}" if lost else ""
        return Command(q_target=self._q_cmd.copy()), ControlStatus(
            code=code, reason=reason, telemetry=telemetry
        )

    # -- pieces of a tick ---------------------------------------------------------------------
    def _adjust_forces(
        self, tips: dict[str, FingertipState], telemetry: dict[str, float]
    ) -> dict[str, FloatArray]:
        """s1 Sec. II.B: p_f* = p_f + delta z, per touching finger, plus the centroid hold.

        Returns the push axis of every finger (the fingertip's outward normal model), {W}.
        """
        keeping = self.config.keeping
        push_W = {f.name: self._push_axis(f.name, tips[f.name]) for f in self.hand.fingers}
        keep = keep_grasp(keeping, self.hand, self._q_cmd, tips, push_W,
                          centroid_ref_W=self._progress.centroid_ref_W)  # fmt: skip
        ax, ay, az = keep.anchor_W.tolist()
        for f in self.hand.fingers:
            target_key = self._telemetry_keys[f.name][1]
            telemetry[target_key] = keep.targets_n.get(f.name, keeping.f_desired_n)
            if f.name in keep.push_m:  # p_f* = p_f + delta z + a, in floats
                d, X = keep.push_m[f.name], self._plans[f.name].X_WL
                nx, ny, nz = push_W[f.name].tolist()
                X[0, 3] += d * nx + ax
                X[1, 3] += d * ny + ay
                X[2, 3] += d * nz + az
        return push_W

    def _push_axis(self, finger: str, tip: FingertipState) -> FloatArray:
        """The axis z the force law moves the finger's commanded point along, {W}."""
        plan, push = self._plans[finger], self.config.push
        if push is PushDirection.CONTACT_NORMAL and tip.contact.valid:
            return tip.normal_W
        if push is PushDirection.CARRIED_NORMAL:  # R_cmd n0, in floats
            (r0, r1, r2), (r3, r4, r5), (r6, r7, r8) = self._progress.R_cmd_W.tolist()
            x, y, z = plan.normal0_W.tolist()
            return np.array([r0 * x + r1 * y + r2 * z, r3 * x + r4 * y + r5 * z,
                             r6 * x + r7 * y + r8 * z])  # fmt: skip
        return (plan.X_WL @ plan.X_LF)[:3, 2]

    def _next_step(
        self, correction: float | None = None
    ) -> tuple[FloatArray, float, Status | None]:
        """The axis and angle of this tick's rotation step, or a terminal status.

        ``correction``: None, or the fused estimate's twist about u minus odometry's, rad (the
        cue is valid): the loop then steers by odometry turned by it about u (its swing kept)
        and is bounded by ``stopping.cue_command_bound``.
        """
        cfg, task, prog = self.config, self._task, self._progress
        assert task is not None
        step = math.radians(cfg.speed.step_deg)
        if cfg.speed.ramp_s > 0:
            step *= min(1.0, prog.ticks * cfg.control_dt / cfg.speed.ramp_s)
        if cfg.feedback is FeedbackMode.NONE:
            sign = float(np.sign(task.angle_rad))
            remaining = abs(task.angle_rad) - abs(prog.commanded_rad)
            if remaining <= 1e-12:
                return task.axis_W, 0.0, Status.DONE
            return task.axis_W, sign * min(step, remaining), None
        ux, uy, uz = task.axis_W.tolist()  # a unit vector (ReorientTask normalises it)
        a = task.angle_rad
        R_goal = so3_exp_floats(ux * a, uy * a, uz * a)
        # the rotation still to go, {W}: log(R_goal R_WO^T)
        R_WO = prog.odometry.R_WO.tolist()
        bound = cfg.stopping.command_bound
        if correction is not None:  # R_swing R_twist(theta + correction): only the twist moves
            R_WO = matmul_floats(R_WO, so3_exp_floats(ux * correction, uy * correction,
                                                      uz * correction))  # fmt: skip
            cue_bound = cfg.stopping.cue_command_bound
            bound = bound if cue_bound is None else cue_bound
        ex, ey, ez = so3_log_floats(mul_transpose_floats(R_goal, R_WO))
        e = math.sqrt(ex * ex + ey * ey + ez * ez)
        if e <= math.radians(cfg.stopping.done_tolerance_deg):
            return task.axis_W, 0.0, Status.DONE
        if bound is not None and abs(prog.commanded_rad) >= bound * abs(task.angle_rad):
            return task.axis_W, 0.0, Status.DONE
        step *= self._ramp_down(e)
        return np.array((ex / e, ey / e, ez / e)), min(step, e), None

    def _ramp_down(self, remaining_rad: float) -> float:
        """Fraction of the full step near the goal: linear in the rotation still to go.

        The slow zone is ``speed.ramp_down_deg``, at most two thirds of the task's angle, so a small
        rotation is not slowed from its first tick (it must still finish in the time a trial
        allows).
        """
        cfg, task = self.config, self._task
        assert task is not None
        zone = min(math.radians(cfg.speed.ramp_down_deg), _RAMP_DOWN_SHARE * abs(task.angle_rad))
        if zone <= 0:
            return 1.0
        return min(max(remaining_rad / zone, cfg.speed.ramp_down_floor), 1.0)  # np.clip's order

    def _solve(
        self, axis_W: FloatArray, theta: float, normals_W: dict[str, FloatArray]
    ) -> dict[str, IkResult]:
        """T_wf' = T_wr T(z_r, theta) T_wr^-1 T_wf per finger, then closed-form IK (Sec. II.C-D).

        With ``rolling_compensation`` the dome centre moves instead by the contact point's step
        on its circle minus the rolling of the dome, dphi x (r n), with dphi the distal link's
        turn per radian in the last step times theta. This is the rolling-without-slipping
        condition v_o = omega_obj x (p_c - c) - omega_tip x (r n) for a dome of centre p_o and
        radius r touching at p_c = p_o + r n. When the IK reproduces the rotated orientation
        this equals the paper's rigid rotation of {F}; when a 4-DOF finger cannot turn its tip
        (FACTS: round fingertips roll), it keeps the contact from sliding.
        """
        ux, uy, uz = axis_W.tolist()
        n = math.sqrt(ux * ux + uy * uy + uz * uz)
        ux, uy, uz = ux / n, uy / n, uz / n  # as axis_angle_to_matrix normalises it
        T_rows = _rotation_rows(so3_exp_floats(ux * theta, uy * theta, uz * theta), self._c_W)
        T = np.array(T_rows)
        self._last_step = (theta, T)  # the tick's move, if this step is the one committed
        kappa = self.config.orientation_weight
        b = kappa * theta
        tip_turn = so3_exp_floats(ux * b, uy * b, uz * b) if kappa > 0 else None
        out = {}
        q_cmd = self._q_cmd.tolist()
        for f in self.hand.fingers:
            plan = self._plans[f.name]
            q_f = tuple([q_cmd[i] for i in f.joint_indices])  # floats, as the IK reads them
            X_rows = plan.X_WL.tolist()
            z_W: tuple[float, float, float] | None = None
            if tip_turn is not None and f.kind is FingerKind.FINGER:
                z_W = _turned_z(tip_turn, X_rows)  # turn the tip by kappa theta about the axis
            if not self.config.rolling_compensation:
                p_f_L = plan.X_LF[:3, 3]
                out[f.name] = solve_finger_ik(
                    f, apply(T @ plan.X_WL, p_f_L), p_f_L, q_f, z_W_target=z_W, tol_m=_IK_TOL_M
                )
                continue
            target = _rolling_target(
                T_rows, X_rows, f.tip_center_L, f.tip_radius, normals_W[f.name],
                theta, plan.tip_turn_W,  # the dome's turn, predicted from the last step
            )  # fmt: skip
            out[f.name] = solve_finger_ik(
                f, target, self._tip_centres[f.name], q_f, z_W_target=z_W, tol_m=_IK_TOL_M
            )
        return out

    def _initial_tip_turn(self, kind: FingerKind, axis_W: FloatArray) -> FloatArray:
        """Before any step: a finger turns kappa per radian about the axis, a thumb not at all."""
        if kind is FingerKind.FINGER:
            return self.config.orientation_weight * np.asarray(axis_W, dtype=float)
        return np.zeros(3)

    def _largest_joint_step(self, solutions: dict[str, IkResult]) -> float:
        """Largest change of any joint target the solutions ask for, rad."""
        q_cmd = self._q_cmd.tolist()
        return max(
            abs(a - q_cmd[i])
            for f in self.hand.fingers
            for a, i in zip(solutions[f.name].q.tolist(), f.joint_indices, strict=True)
        )

    def _commit(self, solutions: dict[str, IkResult], axis_W: FloatArray, theta: float) -> None:
        """Send the IK solutions; the commanded {F} becomes what the finger can actually reach.

        Also keeps, per finger, how far its distal link turned per radian of this step (about
        ``axis_W``), which predicts the dome's rolling in the next step: learnt from steps of at
        least a quarter of the full step only, and bounded to 2 rad/rad.
        """
        learn = abs(theta) >= _TIP_TURN_MIN_STEP_SHARE * math.radians(self.config.speed.step_deg)
        for f in self.hand.fingers:
            q_f = solutions[f.name].q
            set_finger_q(f, self._q_cmd, q_f)
            plan = self._plans[f.name]
            R, o = link_pose_floats(f.chain, q_f)
            if learn:
                rows = [r[:3] for r in plan.X_WL.tolist()[:3]]
                x, y, z = so3_log_floats(mul_transpose_floats((R[0:3], R[3:6], R[6:9]), rows))
                x, y, z = x / theta, y / theta, z / theta
                n = math.sqrt(x * x + y * y + z * z)
                bound = min(1.0, _TIP_TURN_MAX / n) if n > 0 else 1.0
                plan.tip_turn_W = np.array([x * bound, y * bound, z * bound])
            plan.X_WL = np.array(
                [[R[0], R[1], R[2], o[0]], [R[3], R[4], R[5], o[1]], [R[6], R[7], R[8], o[2]],
                 [0.0, 0.0, 0.0, 1.0]]
            )  # fmt: skip

    def _hold(self) -> Command:
        return Command(q_target=self._q_cmd.copy())

    def _update_odometry(self, observation: Observation, tips: dict[str, FingertipState]) -> None:
        """Touch odometry: object twist from the fingertips' material velocities at the contacts."""
        prog, cfg = self._progress, self.config
        q = np.asarray(observation.joints.q, dtype=float)
        dq_all = [0.0] * q.shape[0] if prog.q_prev is None else (q - prog.q_prev).tolist()
        prog.q_prev = q.copy()
        points, velocities = [], []
        dt = cfg.control_dt
        for f in self.hand.fingers:
            tip = tips[f.name]
            if not tip.contact.valid:
                continue
            px, py, pz = tip.contact.p_L.tolist()
            vx = vy = vz = 0.0  # J dq / dt, J the contact point's Jacobian, in floats
            for (jx, jy, jz), i in zip(
                point_jacobian_floats(f.chain, finger_q(f, q), (px, py, pz)),
                f.joint_indices,
                strict=True,
            ):
                d = dq_all[i]
                vx, vy, vz = vx + jx * d, vy + jy * d, vz + jz * d
            points.append(tip.p_W.tolist())
            velocities.append((vx / dt, vy / dt, vz / dt))
        prog.odometry = update_touch_odometry_floats(
            prog.odometry, points, velocities, self._c_W, cfg.control_dt
        )


def _rolling_target(
    T: list[list[float]],
    X_WL: list[list[float]],
    c_L: FloatArray,
    radius: float,
    n_W: FloatArray,
    theta: float,
    tip_turn_W: FloatArray,
) -> tuple[float, float, float]:
    """The dome centre's target p_o + T p_c - p_c - dphi x r n (:meth:`CircularReorientation.
    _solve`), p_o = X_WL c_L (X_WL's rows), p_c = p_o + r n and dphi = theta ``tip_turn_W``,
    in floats."""
    (r0, r1, r2, ox), (r3, r4, r5, oy), (r6, r7, r8, oz), _ = X_WL
    cx, cy, cz = c_L.tolist()
    nx, ny, nz = n_W.tolist()
    rx, ry, rz = radius * nx, radius * ny, radius * nz
    ux, uy, uz = tip_turn_W.tolist()
    dx, dy, dz = theta * ux, theta * uy, theta * uz
    px = r0 * cx + r1 * cy + r2 * cz + ox  # p_o
    py = r3 * cx + r4 * cy + r5 * cz + oy
    pz = r6 * cx + r7 * cy + r8 * cz + oz
    qx, qy, qz = px + rx, py + ry, pz + rz  # p_c
    (t0, t1, t2, tx), (t3, t4, t5, ty), (t6, t7, t8, tz), _ = T
    return (
        px + (t0 * qx + t1 * qy + t2 * qz + tx) - qx - (dy * rz - dz * ry),
        py + (t3 * qx + t4 * qy + t5 * qz + ty) - qy - (dz * rx - dx * rz),
        pz + (t6 * qx + t7 * qy + t8 * qz + tz) - qz - (dx * ry - dy * rx),
    )


def _rotation_rows(R: Any, c_W: FloatArray) -> list[list[float]]:
    """The rows of T = [R, c - R c; 0 1], the rotation R about the point c (m, {W}), in floats:
    :func:`~inhand.spatial.transforms.rotation_about_line`'s motion."""
    (r0, r1, r2), (r3, r4, r5), (r6, r7, r8) = R
    cx, cy, cz = c_W.tolist()
    return [
        [r0, r1, r2, cx - (r0 * cx + r1 * cy + r2 * cz)],
        [r3, r4, r5, cy - (r3 * cx + r4 * cy + r5 * cz)],
        [r6, r7, r8, cz - (r6 * cx + r7 * cy + r8 * cz)],
        [0.0, 0.0, 0.0, 1.0],
    ]


def _turned_z(R: Any, X_WL: list[list[float]]) -> tuple[float, float, float]:
    """R z with z the third column of X_WL's rotation (its rows), in floats (per finger and
    tick)."""
    (_, _, z0, _), (_, _, z1, _), (_, _, z2, _), _ = X_WL
    (a0, a1, a2), (a3, a4, a5), (a6, a7, a8) = R
    return (a0 * z0 + a1 * z1 + a2 * z2, a3 * z0 + a4 * z1 + a5 * z2, a6 * z0 + a7 * z1 + a8 * z2)


def _rotation_about(axis_W: FloatArray, c_W: FloatArray, theta: float) -> FloatArray:
    """T_wr T(z_r, theta) T_wr^-1 with T_wr the rotation-axis frame {R} (s1 Sec. II.A, C).

    The product does not depend on which x, y axes {R} has; it is the rotation by theta about
    the line through c along u (``spatial.transforms.rotation_about_line``).
    """
    return rotation_about_line(axis_W, c_W, theta)


def _fingertip_rotation(z_L: FloatArray) -> FloatArray:
    """R_LF of {F}: z the sensor normal, y along the last joint axis (L's y), x = y x z."""
    z = z_L / np.linalg.norm(z_L)
    y = np.array([0.0, 1.0, 0.0]) - z[1] * z
    if np.linalg.norm(y) < 1e-6:  # normal along the joint axis: any y orthogonal to z
        y = np.cross(z, [1.0, 0.0, 0.0])
    y /= np.linalg.norm(y)
    return np.column_stack([np.cross(y, z), y, z])
