"""CircularReorientation (s1) on synthetic observations: a fixed, consistent contact state.

The hand holds a virtual 50 mm cube (joints from a settled grasp of the reorient experiment):
the three fingers press down on its top face (outward fingertip normal -z in {W}), the thumb up
on its bottom face (+z). Every tick the encoders report the joints commanded on the previous tick
(perfect servos) and each sensor reports, in its own frame S, the force it reported at the start
(the contact stays at the same point of the dome), scaled to the finger's balanced target.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from inhand.control.circular_reorientation import (
    CircularReorientation,
    FeedbackMode,
    PushDirection,
    ReorientConfig,
    RotationSpeedConfig,
    StoppingConfig,
)
from inhand.control.grasp_keeping import ForceKeepingConfig
from inhand.control.interface import ControlStatus, Observation, Status
from inhand.control.tasks import GraspTask, ReorientTask
from inhand.errors import ConfigError
from inhand.estimation.surface_normal_cue import NormalCueReading
from inhand.kinematics.chain import forward_kinematics, point_jacobian
from inhand.kinematics.finger_ik import IkResult, solve_finger_ik
from inhand.kinematics.hand import FingerKind
from inhand.models.hands.allegro import KP, TIP_COMPLIANCE_M_PER_N, allegro_kinematics
from inhand.sensors.readings import Force3, JointState
from inhand.spatial.transforms import apply, rotation_about_line

HAND = allegro_kinematics()
DT = 0.01
#: Joints of a settled four-finger grasp of a 50 mm cube (reorient experiment, start of rotation).
Q_GRASP = np.array(
    [
        *(-0.2919, 0.4526, 0.862, 0.9157, -0.0062, 0.338, 1.0566, 0.7472),
        *(0.2821, 0.4419, 0.8523, 0.908, 1.3896, 0.4982, 0.5771, 1.1712),
    ]
)
NORMAL_W = {
    "index": np.array([0.0, 0.0, -1.0]),
    "middle": np.array([0.0, 0.0, -1.0]),
    "ring": np.array([0.0, 0.0, -1.0]),
    "thumb": np.array([0.0, 0.0, 1.0]),
}
# balanced targets (I + 10 G) f = 5 * 1 for three parallel fingers against the thumb
TARGET_N = {"index": 105 / 41, "middle": 105 / 41, "ring": 105 / 41, "thumb": 305 / 41}


def _keeping(**overrides: object) -> ForceKeepingConfig:
    """The controller's default grasp keeping with some fields changed."""
    return dataclasses.replace(ReorientConfig().keeping, **overrides)  # type: ignore[arg-type]


def _X_WL(name: str, q: np.ndarray) -> np.ndarray:
    f = HAND.finger(name)
    return forward_kinematics(f.chain, q[list(f.joint_indices)])


#: The initial contact force on each sensor, in its frame S (= L's orientation): the target force
#: along -n, n the outward normal towards the object.
FORCE_S = {n: _X_WL(n, Q_GRASP)[:3, :3].T @ (-TARGET_N[n] * NORMAL_W[n]) for n in NORMAL_W}
#: The contact point on each dome in L: p = c + r n_L (the point the rotation carries, p_f).
P_F_L = {
    f.name: f.tip_center_L - f.tip_radius * FORCE_S[f.name] / np.linalg.norm(FORCE_S[f.name])
    for f in HAND.fingers
}


def _obs(t: float, q: np.ndarray, scale: float | dict[str, float] = 1.0) -> Observation:
    s = scale if isinstance(scale, dict) else dict.fromkeys(FORCE_S, scale)
    return Observation(
        t=t,
        joints=JointState(t=t, q=np.array(q, dtype=float), names=HAND.joint_names),
        q_command=np.array(q, dtype=float),
        readings={
            f"{n}_force": Force3(t=t, force_S=s[n] * FORCE_S[n], frame=f"{n}_tip") for n in FORCE_S
        },
    )


def _p_f(name: str, q: np.ndarray) -> np.ndarray:
    """The commanded contact point p_f of a finger in {W} at joints q."""
    return apply(_X_WL(name, q), P_F_L[name])


def _finite(telemetry: object) -> bool:
    return all(np.all(np.isfinite(np.asarray(v, dtype=float))) for v in telemetry.values())  # type: ignore[attr-defined]


def _constant(step_deg: float) -> RotationSpeedConfig:
    """A constant theta of ``step_deg`` per tick (no speed ramps)."""
    return RotationSpeedConfig(step_deg=step_deg, ramp_s=0.0, ramp_down_deg=0.0)


def _rigid(**overrides: object) -> ReorientConfig:
    """The paper's loop as stated: open loop, {F} rotated rigidly, no centroid hold, constant
    theta (no speed ramps)."""
    kw: dict[str, object] = {
        "feedback": FeedbackMode.NONE,
        "rolling_compensation": False,
        "keeping": _keeping(centroid_gain=0.0),
        "speed": _constant(RotationSpeedConfig().step_deg),
        "control_dt": DT,
    }
    kw.update(overrides)
    return ReorientConfig(**kw)  # type: ignore[arg-type]


def _run(
    ctrl: CircularReorientation, q: np.ndarray, max_ticks: int, scale: float = 1.0
) -> list[tuple[np.ndarray, ControlStatus]]:
    """Tick until a terminal status; joints follow the commands. Returns per-tick records."""
    out = []
    for k in range(1, max_ticks + 1):
        cmd, status = ctrl.step(_obs(k * DT, q, scale))
        assert cmd.q_target.shape == (HAND.n_joints,)
        assert np.all(np.isfinite(cmd.q_target))
        assert _finite(status.telemetry), status.telemetry
        out.append((cmd.q_target.copy(), status))
        q = cmd.q_target
        if status.code.is_terminal:
            break
    return out


@pytest.mark.parametrize(
    ("axis", "gamma_deg", "step_deg"),
    [((1.0, 0.0, 0.0), 5.0, 0.05), ((0.0, 1.0, 0.0), 3.0, 0.4), ((0.3, -0.2, 1.0), -4.0, 0.25)],
)
def test_open_loop_rotates_the_fingertip_points_rigidly_and_stops_at_gamma(
    axis: tuple[float, float, float], gamma_deg: float, step_deg: float
) -> None:
    """s1 Sec. II.C: T_wf' = T_wr T(z_r, theta) T_wr^-1 T_wf, so every commanded fingertip point
    p_f is the initial one rotated about (u, c) by the angle commanded so far; each tick turns
    by at most theta (less where the controller slows down for its servos); DONE on the tick
    after the commanded angle reaches gamma."""
    ctrl = CircularReorientation(_rigid(speed=_constant(step_deg)), HAND)
    task = ReorientTask(axis_W=np.array(axis), angle_rad=math.radians(gamma_deg))
    ctrl.reset(_obs(0.0, Q_GRASP), task)
    c_W = ctrl.rotation_point_W
    # c defaults to the centroid of the estimated contact points
    assert np.allclose(c_W, np.mean([_p_f(n, Q_GRASP) for n in NORMAL_W], axis=0), atol=1e-12)
    p0 = {n: _p_f(n, Q_GRASP) for n in NORMAL_W}
    records = _run(ctrl, Q_GRASP, 1000)
    codes = [s.code for _, s in records]
    n_steps = len(records) - 1
    assert codes == [Status.OK] * n_steps + [Status.DONE]
    assert n_steps >= math.ceil(abs(gamma_deg) / step_deg - 1e-9)
    # telemetry: the angle commanded before each tick's step, so tick k + 1 tells tick k's
    angles = [float(s.telemetry["commanded_angle_rad"]) for _, s in records]
    assert angles[0] == 0.0
    assert angles[-1] == pytest.approx(math.radians(gamma_deg), abs=1e-12)
    increments = np.diff(angles) * math.copysign(1.0, gamma_deg)
    assert np.all(increments > 0)
    assert np.all(increments <= math.radians(step_deg) * (1 + 1e-12))
    for k in range(n_steps):
        T = rotation_about_line(task.axis_W, c_W, angles[k + 1])
        q = records[k][0]
        for n in NORMAL_W:
            assert np.linalg.norm(_p_f(n, q) - apply(T, p0[n])) < 1e-9, (n, k)
    q_last = records[n_steps - 1][0]
    assert np.array_equal(records[n_steps][0], q_last), "DONE must hold the last command"
    # the dome contact points are carried rigidly: their distances to each other are kept
    for a in NORMAL_W:
        for b in NORMAL_W:
            d0 = np.linalg.norm(p0[a] - p0[b])
            assert np.linalg.norm(_p_f(a, q_last) - _p_f(b, q_last)) == pytest.approx(d0, abs=1e-9)


def test_open_loop_takes_ceil_gamma_over_theta_steps_at_full_speed() -> None:
    """Small steps (the joints move < 1 mrad a tick): every tick turns by theta, the last by the
    rest, DONE on tick ceil(gamma / theta) + 1."""
    for gamma_deg, step_deg in ((5.0, 0.05), (1.0, 0.03)):  # 100 steps; 33.3 -> 34 steps
        ctrl = CircularReorientation(_rigid(speed=_constant(step_deg)), HAND)
        task = ReorientTask(axis_W=np.array([1.0, 0, 0]), angle_rad=math.radians(gamma_deg))
        ctrl.reset(_obs(0.0, Q_GRASP), task)
        records = _run(ctrl, Q_GRASP, 200)
        n_steps = math.ceil(gamma_deg / step_deg - 1e-9)
        assert [s.code for _, s in records] == [Status.OK] * n_steps + [Status.DONE]
        angles = np.array([float(s.telemetry["commanded_angle_rad"]) for _, s in records])
        expected = np.minimum(np.arange(n_steps + 1) * step_deg, gamma_deg)
        assert np.allclose(np.degrees(angles), expected, atol=1e-9)


@pytest.mark.parametrize("feedback", list(FeedbackMode))
def test_speed_ramps_up_over_ramp_s_and_in_touch_down_over_the_last_ramp_down_deg(
    feedback: FeedbackMode,
) -> None:
    """theta grows linearly over ramp_s and is the full step after it; with TOUCH it shrinks
    linearly with the estimated rotation still to go over the last ramp_down_deg, never below
    floor x theta (the estimate follows the fingers exactly here); NONE keeps the full step to
    gamma (s1 Algorithm 1). Either way the goal is reached."""
    step, ramp_s, down_deg, floor, gamma = 0.1, 0.2, 2.0, 0.2, 6.0
    speed = RotationSpeedConfig(
        step_deg=step, ramp_s=ramp_s, ramp_down_deg=down_deg, ramp_down_floor=floor
    )
    cfg = _rigid(
        speed=speed,
        feedback=feedback,
        max_joint_step_rad=1.0,
    )
    ctrl = CircularReorientation(cfg, HAND)
    task = ReorientTask(axis_W=np.array([1.0, 0, 0]), angle_rad=math.radians(gamma))
    ctrl.reset(_obs(0.0, Q_GRASP), task)
    records = _run(ctrl, Q_GRASP, 2000)
    assert records[-1][1].code is Status.DONE
    angles = np.degrees([float(s.telemetry["commanded_angle_rad"]) for _, s in records])
    inc = np.diff(angles)
    ramp_ticks = round(ramp_s / DT)
    # up: tick k (1-based) turns k / ramp_ticks of the step
    assert np.allclose(inc[:ramp_ticks], step * np.arange(1, ramp_ticks + 1) / ramp_ticks)
    to_go = gamma - angles[:-1]  # before each step
    after_ramp = np.arange(len(inc)) >= ramp_ticks
    near = to_go < down_deg
    full = after_ramp & ~near
    assert full.sum() > 10
    assert np.allclose(inc[full], step)
    if feedback is FeedbackMode.NONE:
        assert np.allclose(inc[near], np.minimum(step, to_go[near]))
        assert angles[-1] == pytest.approx(gamma, abs=1e-9)
        assert len(inc) == pytest.approx(gamma / step + ramp_ticks / 2, abs=1.5)
    else:  # stops within the tolerance of the goal, ever slower as it nears it
        assert angles[-1] == pytest.approx(gamma, abs=0.5)
        assert np.all(np.diff(inc[near]) <= 1e-12)
        assert inc[near].min() >= floor * step - 1e-12
        # the estimate lags the command by at most one step (encoders read the last command)
        bound = step * np.maximum((to_go[near] + step) / down_deg, floor)
        assert np.all(inc[near] <= bound + 1e-9)
        assert inc[near][0] < 0.999 * step
        # slower than the full step to within the 0.5 deg tolerance
        assert len(inc) > (gamma - 0.5) / step + ramp_ticks / 2 + 5


def test_ramp_down_slows_at_most_two_thirds_of_a_small_rotation() -> None:
    """A 3 deg task with a 10 deg ramp-down: the slow zone is the last 2 deg, so the first tick
    takes the full step and the steps shrink only once less than 2 deg remain."""
    step, gamma = 0.1, 3.0
    speed = RotationSpeedConfig(step_deg=step, ramp_s=0.0, ramp_down_deg=10.0, ramp_down_floor=0.1)
    cfg = _rigid(
        speed=speed,
        feedback=FeedbackMode.TOUCH,
        max_joint_step_rad=1.0,
    )
    ctrl = CircularReorientation(cfg, HAND)
    task = ReorientTask(axis_W=np.array([1.0, 0, 0]), angle_rad=math.radians(gamma))
    ctrl.reset(_obs(0.0, Q_GRASP), task)
    records = _run(ctrl, Q_GRASP, 2000)
    assert records[-1][1].code is Status.DONE
    angles = np.degrees([float(s.telemetry["commanded_angle_rad"]) for _, s in records])
    inc = np.diff(angles)
    to_go = gamma - angles[:-1]
    assert np.allclose(inc[to_go > 2.0 + step], step)
    assert inc[0] == pytest.approx(step)
    slow = to_go < 2.0
    assert np.all(inc[slow] < step) and np.all(np.diff(inc[slow]) <= 1e-12)


def test_rotation_point_from_the_task_is_used() -> None:
    c = np.array([0.08, 0.0, 0.03])
    ctrl = CircularReorientation(_rigid(speed=_constant(0.5)), HAND)
    task = ReorientTask(axis_W=np.array([1.0, 0.0, 0.0]), angle_rad=math.radians(2.0), point_W=c)
    ctrl.reset(_obs(0.0, Q_GRASP), task)
    assert np.array_equal(ctrl.rotation_point_W, c)
    records = _run(ctrl, Q_GRASP, 500)
    assert records[-1][1].code is Status.DONE
    T = rotation_about_line(task.axis_W, c, math.radians(2.0))
    q = records[-1][0]
    for n in NORMAL_W:
        assert np.linalg.norm(_p_f(n, q) - apply(T, _p_f(n, Q_GRASP))) < 1e-9


def _stiffness(name: str, q: np.ndarray, n_W: np.ndarray) -> float:
    f = HAND.finger(name)
    J = point_jacobian(f.chain, q[list(f.joint_indices)], f.tip_center_L)
    return 1.0 / (float(np.sum((J.T @ n_W) ** 2)) / KP + TIP_COMPLIANCE_M_PER_N)


@pytest.mark.parametrize("push", list(PushDirection))
@pytest.mark.parametrize("scale", [0.5, 1.6])
def test_force_law_moves_the_commanded_points_along_the_push_axis(
    push: PushDirection, scale: float
) -> None:
    """s1 Sec. II.B: p_f* = p_f + delta z with delta = +lambda|e| (push in) for f < f_d and
    -lambda|e| for f > f_d; at the start every push axis is the contact normal."""
    cfg = _rigid(speed=_constant(1e-9), push=push, keeping=_keeping(centroid_gain=0.05))
    ctrl = CircularReorientation(cfg, HAND)
    ctrl.reset(_obs(0.0, Q_GRASP), ReorientTask(axis_W=np.array([1.0, 0, 0]), angle_rad=0.5))
    cmd, status = ctrl.step(_obs(DT, Q_GRASP, scale))
    assert status.code is Status.OK
    for n, normal in NORMAL_W.items():
        assert status.telemetry[f"{n}_target_n"] == pytest.approx(TARGET_N[n], rel=1e-9)
        e = (scale - 1.0) * TARGET_N[n]
        lam = cfg.keeping.loop_gain / _stiffness(n, Q_GRASP, normal)  # type: ignore[operator]
        delta = float(np.clip(-lam * e, -cfg.keeping.max_push_m, cfg.keeping.max_push_m))
        d = _p_f(n, cmd.q_target) - _p_f(n, Q_GRASP)
        along = float(d @ normal)  # normal points from the fingertip into the object
        assert math.copysign(1.0, along) == (1.0 if scale < 1 else -1.0), (n, along)
        assert along == pytest.approx(delta, rel=1e-6), n
        assert np.linalg.norm(d - along * normal) < 1e-9, n


def test_force_law_with_rolling_compensation_still_pushes_towards_the_object() -> None:
    cfg = ReorientConfig(
        feedback=FeedbackMode.NONE, speed=RotationSpeedConfig(step_deg=1e-6), control_dt=DT
    )
    ctrl = CircularReorientation(cfg, HAND)
    ctrl.reset(_obs(0.0, Q_GRASP), ReorientTask(axis_W=np.array([1.0, 0, 0]), angle_rad=0.5))
    cmd, _ = ctrl.step(_obs(DT, Q_GRASP, 0.5))
    for n, normal in NORMAL_W.items():
        d = apply(_X_WL(n, cmd.q_target), HAND.finger(n).tip_center_L) - apply(
            _X_WL(n, Q_GRASP), HAND.finger(n).tip_center_L
        )
        assert float(d @ normal) > 0.95 * np.linalg.norm(d) > 0, n


#: The line the unreachable rotation turns about: along the palm's z, 7 cm beyond the grasp
#: (palm x), so the fingertips travel a wide circle and leave the workspace after ~10 deg.
REACH_AXIS_W = np.array([0.0, 0.0, 1.0])
REACH_POINT_W = np.array([0.15, 0.0, 0.025])
REACH_STEP_DEG = 2.0


def _reach_limit_run(patience: int) -> tuple[list, CircularReorientation]:
    cfg = _rigid(
        speed=_constant(REACH_STEP_DEG), stopping=StoppingConfig(reach_patience_ticks=patience)
    )
    ctrl = CircularReorientation(cfg, HAND)
    task = ReorientTask(axis_W=REACH_AXIS_W, angle_rad=math.pi, point_W=REACH_POINT_W)
    ctrl.reset(_obs(0.0, Q_GRASP), task)
    return _run(ctrl, Q_GRASP, 600), ctrl


@pytest.mark.parametrize("patience", [25, 3])
def test_unreachable_axis_ends_in_reach_limit_and_holds_the_command(patience: int) -> None:
    records, _ = _reach_limit_run(patience)
    codes = [s.code for _, s in records]
    assert Status.UNREACHABLE in codes, "the hand never ran out of reach"
    first = codes.index(Status.UNREACHABLE)
    assert codes[:first] == [Status.OK] * first
    assert first > 3, "unreachable too early"
    # patience consecutive unreachable ticks, the last of them is the REACH_LIMIT
    assert codes[first:] == [Status.UNREACHABLE] * (patience - 1) + [Status.REACH_LIMIT]
    held = records[first - 1][0]
    for q, _ in records[first:]:
        # held: the zero-rotation re-solve reproduces it up to the IK's rounding
        assert np.allclose(q, held, rtol=0.0, atol=1e-9), "the command must be held"
    last = records[-1][1]
    assert last.code.is_terminal
    angle = float(last.telemetry["commanded_angle_rad"])
    # no step was taken once out of reach
    assert angle == pytest.approx(float(records[first][1].telemetry["commanded_angle_rad"]))
    assert math.radians(3.0) < angle < math.radians(90.0)
    assert f"{math.degrees(angle):.1f} deg" in last.reason
    assert last.reason.split()[0] in HAND.finger_names


def test_reach_limit_reason_names_the_finger_that_cannot_follow() -> None:
    records, _ = _reach_limit_run(3)
    first = [s.code for _, s in records].index(Status.UNREACHABLE)
    for _, status in records[first:]:
        assert status.telemetry["ik_position_error_m"] >= 1e-4  # the IK's reach tolerance
    reason = records[-1][1].reason
    named = HAND.finger(reason.split()[0])
    q_held = records[first - 1][0]
    q_f = q_held[list(named.joint_indices)]
    T = rotation_about_line(REACH_AXIS_W, REACH_POINT_W, math.radians(REACH_STEP_DEG))
    X = T @ _X_WL(named.name, q_held)
    z = X[:3, 2] if named.kind is FingerKind.FINGER else None
    ik = solve_finger_ik(named, apply(X, P_F_L[named.name]), P_F_L[named.name], q_f,
                         z_W_target=z, tol_m=1e-4)  # fmt: skip
    assert not ik.reachable, f"the reason names {named.name}, which can follow its circle"


@pytest.mark.parametrize(("rolling", "sign"), [(False, 1.0), (True, 1.0), (False, -1.0)])
def test_touch_feedback_tracks_the_commanded_rotation_and_stops_at_the_goal(
    rolling: bool, sign: float
) -> None:
    """Joints that follow the commands move the contacts as the object would if it turned with
    them, so touch odometry integrates the commanded rotation and TOUCH stops near gamma; the
    commanded angle in the telemetry carries gamma's sign (a negative gamma reads negative)."""
    gamma_deg, step_deg = sign * 5.0, 0.05
    cfg = ReorientConfig(
        feedback=FeedbackMode.TOUCH,
        rolling_compensation=rolling,
        keeping=_keeping(centroid_gain=0.05 if rolling else 0.0),
        speed=_constant(step_deg),  # constant theta (the ramps are tested above)
        control_dt=DT,
    )
    ctrl = CircularReorientation(cfg, HAND)
    axis = np.array([1.0, 0.0, 0.0])
    ctrl.reset(_obs(0.0, Q_GRASP), ReorientTask(axis_W=axis, angle_rad=math.radians(gamma_deg)))
    records = _run(ctrl, Q_GRASP, 400)
    codes = [s.code for _, s in records]
    assert codes[-1] is Status.DONE
    assert set(codes[:-1]) == {Status.OK}
    rel = 0.002 if not rolling else 0.05  # synthetic contacts fixed on the dome: not rolling
    # with rolling compensation the dome's turn is predicted from the previous step, so the
    # first steps (predicted from kappa alone) are not yet a rigid motion
    for i, (_, status) in enumerate(records):
        if rolling and i < 10:
            continue
        tel = status.telemetry
        cmd, est = float(tel["commanded_angle_rad"]), float(tel["estimated_angle_rad"])
        assert est == pytest.approx(cmd, rel=rel, abs=1e-6)
        assert float(tel["estimated_off_axis_rad"]) < math.radians(0.05)
        assert float(tel["odometry_residual_lp_m_s"]) < cfg.stopping.slip_alarm_m_s
    done = records[-1][1].telemetry
    est_deg = math.degrees(float(done["estimated_angle_rad"]))
    cmd_deg = math.degrees(float(done["commanded_angle_rad"]))
    # DONE once the estimate is within done_tolerance of gamma, not before
    tol_deg = cfg.stopping.done_tolerance_deg
    assert gamma_deg - tol_deg <= est_deg <= gamma_deg + tol_deg
    assert sign * cmd_deg <= abs(gamma_deg) + step_deg
    assert sign * cmd_deg >= abs(gamma_deg) - tol_deg - step_deg  # same sign as gamma
    prev = math.degrees(float(records[-2][1].telemetry["estimated_angle_rad"]))
    assert sign * prev < abs(gamma_deg) - tol_deg


@pytest.mark.parametrize("bound", [1.0, None])
def test_touch_stops_at_the_command_bound_when_odometry_reads_low(bound: float | None) -> None:
    """Joints that follow only half of each command (the face sliding under the fingertips, as
    touch sees it) make the odometry read about half the commanded rotation: the bound stops the
    loop when the command reaches gamma; unbounded it turns on until the estimate does."""
    gamma = math.radians(4.0)
    cfg = ReorientConfig(
        feedback=FeedbackMode.TOUCH,
        rolling_compensation=False,
        keeping=_keeping(centroid_gain=0.0),
        speed=_constant(RotationSpeedConfig().step_deg),
        # half-followed commands are no slip here
        stopping=StoppingConfig(command_bound=bound, slip_alarm_m_s=1.0),
        control_dt=DT,
    )
    ctrl = CircularReorientation(cfg, HAND)
    ctrl.reset(_obs(0.0, Q_GRASP), ReorientTask(axis_W=np.array([1.0, 0, 0]), angle_rad=gamma))
    q = Q_GRASP.copy()
    for k in range(1, 800):
        cmd, status = ctrl.step(_obs(k * DT, q))
        if status.code.is_terminal:
            break
        q = Q_GRASP + 0.5 * (cmd.q_target - Q_GRASP)
    assert status.code is Status.DONE
    commanded = float(status.telemetry["commanded_angle_rad"])
    estimated = float(status.telemetry["estimated_angle_rad"])
    if bound is None:
        assert estimated == pytest.approx(gamma, abs=math.radians(cfg.stopping.done_tolerance_deg))
        assert commanded > 1.5 * gamma
    else:
        assert commanded == pytest.approx(gamma, abs=math.radians(cfg.speed.step_deg))
        assert estimated < 0.7 * gamma


def test_touch_feedback_reports_slipping_when_the_fingers_slide() -> None:
    """Encoders that move without the commands (a finger sliding over the object) leave a
    residual no rigid motion explains; filtered past slip_alarm_m_s it is SLIPPING."""
    cfg = ReorientConfig(
        feedback=FeedbackMode.TOUCH, control_dt=DT, stopping=StoppingConfig(slip_alarm_m_s=0.005)
    )
    ctrl = CircularReorientation(cfg, HAND)
    ctrl.reset(_obs(0.0, Q_GRASP), ReorientTask(axis_W=np.array([1.0, 0, 0]), angle_rad=0.5))
    q = Q_GRASP.copy()
    for k in range(1, 200):
        q = q.copy()
        q[2] += 0.006 * (1 if k % 2 else -1)  # the index j2 jitters alone: ~25 mm/s at its tip
        _, status = ctrl.step(_obs(k * DT, q))
        assert _finite(status.telemetry)
        if status.code.is_terminal:
            break
    assert status.code is Status.SLIPPING
    assert "mm/s" in status.reason


def test_wrong_task_type_raises_config_error() -> None:
    ctrl = CircularReorientation(ReorientConfig(), HAND)
    with pytest.raises(ConfigError, match=r"ReorientTask.*GraspTask"):
        ctrl.reset(_obs(0.0, Q_GRASP), GraspTask(center_W=np.zeros(3)))


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        (
            {"axis_W": np.zeros(3), "angle_rad": 0.1},
            r"rotation axis.*non-zero.*\[0\.0, 0\.0, 0\.0\]",
        ),
        (
            {"axis_W": np.array([np.nan, 0, 1]), "angle_rad": 0.1},
            r"rotation axis.*\[nan, 0\.0, 1\.0\]",
        ),
        ({"axis_W": np.array([1.0, 0]), "angle_rad": 0.1}, r"rotation axis.*3-vector"),
        ({"axis_W": np.array([1.0, 0, 0]), "angle_rad": 0.0}, r"got 0\.0 deg"),
        ({"axis_W": np.array([1.0, 0, 0]), "angle_rad": math.radians(200)}, r"got 200\.\d* deg"),
        ({"axis_W": np.array([1.0, 0, 0]), "angle_rad": -math.radians(181)}, r"got -181\.\d* deg"),
        ({"axis_W": np.array([1.0, 0, 0]), "angle_rad": float("nan")}, r"got nan deg"),
        (
            {
                "axis_W": np.array([1.0, 0, 0]),
                "angle_rad": 0.1,
                "point_W": np.array([0, np.inf, 0]),
            },
            r"rotation point.*inf",
        ),
    ],
)
def test_reorient_task_rejects_bad_values_naming_them(kwargs: dict, needle: str) -> None:
    with pytest.raises(ConfigError, match=needle):
        ReorientTask(**kwargs)


def test_reorient_task_normalises_the_axis_and_accepts_180_deg() -> None:
    task = ReorientTask(axis_W=np.array([0.0, 3.0, 4.0]), angle_rad=-math.pi)
    assert np.allclose(task.axis_W, [0.0, 0.6, 0.8])


def test_defaults_are_the_former_flat_ones() -> None:
    """Nesting by concern changed no default (the figures in docs/reorient.md are with these)."""
    cfg = ReorientConfig()
    assert cfg.keeping == ForceKeepingConfig(loop_gain=0.01)
    assert cfg.speed == RotationSpeedConfig(
        step_deg=0.05, ramp_s=2.0, ramp_down_deg=10.0, ramp_down_floor=0.1
    )
    assert cfg.stopping == StoppingConfig(
        command_bound=1.0, done_tolerance_deg=0.5, reach_patience_ticks=25,
        contact_patience_ticks=50, slip_alarm_m_s=0.004, slip_window_s=0.5,
    )  # fmt: skip
    assert (cfg.feedback, cfg.push, cfg.rolling_compensation) == (
        FeedbackMode.TOUCH, PushDirection.CARRIED_NORMAL, True
    )  # fmt: skip
    assert (cfg.min_contact_force_n, cfg.orientation_weight, cfg.max_joint_step_rad) == (
        0.5, 0.5, 0.002
    )  # fmt: skip
    assert cfg.control_dt == 0.01


@pytest.mark.parametrize(
    ("cls", "kwargs", "needle"),
    [
        (RotationSpeedConfig, {"step_deg": 0.0},
         r"RotationSpeedConfig\.step_deg must be finite and > 0, got 0\.0"),
        (RotationSpeedConfig, {"step_deg": float("nan")}, r"RotationSpeedConfig\.step_deg .* nan"),
        (RotationSpeedConfig, {"ramp_s": -1.0},
         r"RotationSpeedConfig\.ramp_s must be finite and >= 0, got -1\.0"),
        (RotationSpeedConfig, {"ramp_down_deg": float("inf")},
         r"ramp_down_deg must be finite and >= 0, got inf"),
        (RotationSpeedConfig, {"ramp_down_floor": 0.0},
         r"ramp_down_floor must be in \(0, 1\], got 0\.0"),
        (RotationSpeedConfig, {"ramp_down_floor": 1.5}, r"ramp_down_floor .* got 1\.5"),
        (StoppingConfig, {"command_bound": 0.9},
         r"StoppingConfig\.command_bound must be None or >= 1, got 0\.9"),
        (StoppingConfig, {"command_bound": float("inf")}, r"command_bound .* got inf"),
        (StoppingConfig, {"cue_command_bound": 0.5},
         r"StoppingConfig\.cue_command_bound must be None or >= 1, got 0\.5"),
        (StoppingConfig, {"odometry_weight": 1.2},
         r"StoppingConfig\.odometry_weight must be in \[0, 1\], got 1\.2"),
        (StoppingConfig, {"reach_patience_ticks": 0},
         r"StoppingConfig\.reach_patience_ticks must be an integer >= 1, got 0"),
        (StoppingConfig, {"contact_patience_ticks": 2.5}, r"contact_patience_ticks .* got 2\.5"),
        (StoppingConfig, {"done_tolerance_deg": 0.0}, r"done_tolerance_deg .* 0\.0"),
        (StoppingConfig, {"slip_alarm_m_s": -1.0}, r"StoppingConfig\.slip_alarm_m_s .* -1\.0"),
        (StoppingConfig, {"slip_window_s": float("nan")}, r"slip_window_s .* got nan"),
        (ReorientConfig, {"control_dt": -0.01}, r"ReorientConfig\.control_dt .* got -0\.01"),
        (ReorientConfig, {"max_joint_step_rad": 0.0}, r"\.max_joint_step_rad .* 0\.0"),
        (ReorientConfig, {"keeping": {"centroid_gain": 0.0}},
         r"ReorientConfig\.keeping must be a ForceKeepingConfig, got \{"),
        (ReorientConfig, {"speed": {"step_deg": 0.1}},
         r"ReorientConfig\.speed must be a RotationSpeedConfig, got \{"),
        (ReorientConfig, {"stopping": StoppingConfig},
         r"ReorientConfig\.stopping must be a StoppingConfig, got <class"),
        (ReorientConfig, {"orientation_weight": 1.5},
         r"ReorientConfig\.orientation_weight must be in \[0, 1\], got 1\.5"),
        (ReorientConfig, {"orientation_weight": "half"}, r"orientation_weight .* got 'half'"),
        (ReorientConfig, {"feedback": "touch"},
         r"ReorientConfig\.feedback must be a FeedbackMode, got 'touch'"),
        (ReorientConfig, {"push": "z"}, r"push must be a PushDirection, got 'z'"),
    ],
)  # fmt: skip
def test_reorient_configs_reject_bad_values_naming_them(
    cls: type, kwargs: dict, needle: str
) -> None:
    with pytest.raises(ConfigError, match=needle):
        cls(**kwargs)


def test_the_tip_turn_is_learnt_from_full_steps_only_and_stays_bounded() -> None:
    """A step cut to a sliver (start ramp, joint-step limit) turns the tip by the force
    adjustment, not the rotation: dividing by the sliver gave 5e5 rad/rad and a 5.8 m rolling
    compensation target on the next full step (reorient-suite seed 1)."""
    cfg = ReorientConfig(feedback=FeedbackMode.NONE, control_dt=DT)
    ctrl = CircularReorientation(cfg, HAND)
    axis = np.array([1.0, 0.0, 0.0])
    ctrl.reset(_obs(0.0, Q_GRASP), ReorientTask(axis_W=axis, angle_rad=0.5))
    before = {f.name: ctrl._plans[f.name].tip_turn_W.copy() for f in HAND.fingers}
    # every distal link turns by 0.01 rad (a force adjustment's IK change)
    q_new = Q_GRASP.copy()
    for f in HAND.fingers:
        q_new[f.joint_indices[-1]] += 0.01
    solved = {
        f.name: IkResult(q=q_new[list(f.joint_indices)], reachable=True, position_error_m=0.0,
                         orientation_error_rad=0.0)
        for f in HAND.fingers
    }  # fmt: skip
    ctrl._commit(solved, axis, 1e-7)  # a sliver of a step: nothing learnt
    for f in HAND.fingers:
        np.testing.assert_array_equal(ctrl._plans[f.name].tip_turn_W, before[f.name])
    q_back = {n: IkResult(Q_GRASP[list(HAND.finger(n).joint_indices)], True, 0.0, 0.0)
              for n in before}  # fmt: skip
    ctrl._commit(q_back, axis, math.radians(cfg.speed.step_deg))  # a full step turning 0.01 rad
    for f in HAND.fingers:
        assert 1.0 < float(np.linalg.norm(ctrl._plans[f.name].tip_turn_W)) <= 2.0 + 1e-12


class _StubCue:
    """A surface-normal cue that reads ``angle_rad`` (set by the test each tick)."""

    started = True

    def __init__(self) -> None:
        self.angle_rad = 0.0
        self.valid = True

    def read(self, normals: object) -> NormalCueReading:
        return NormalCueReading(self.valid, self.angle_rad if self.valid else math.nan, 3.0)


@pytest.mark.parametrize(("cue_bound", "valid"), [(None, True), (1.3, True), (1.3, False)])
def test_touch_steers_by_odometry_fused_with_a_valid_cue(
    cue_bound: float | None, valid: bool
) -> None:
    """Joints that follow half of each command make odometry read about half the command; a
    cue that reads the whole command (a face turning under the domes) pulls the fused estimate
    up: w odometry + (1 - w) cue, which ends the rotation at gamma (or the cue's bound) instead
    of the command bound of odometry alone."""
    gamma, w = math.radians(4.0), 0.75
    cfg = ReorientConfig(
        feedback=FeedbackMode.TOUCH,
        rolling_compensation=False,
        keeping=_keeping(centroid_gain=0.0),
        speed=_constant(RotationSpeedConfig().step_deg),
        stopping=StoppingConfig(  # no cue bound: none at all (it falls back to command_bound)
            slip_alarm_m_s=1.0,
            odometry_weight=w,
            command_bound=1.0 if cue_bound else None,
            cue_command_bound=cue_bound,
        ),
        control_dt=DT,
    )
    ctrl = CircularReorientation(cfg, HAND)
    ctrl.reset(_obs(0.0, Q_GRASP), ReorientTask(axis_W=np.array([1.0, 0, 0]), angle_rad=gamma))
    cue = _StubCue()
    cue.valid = valid
    ctrl._normal_cue = cue  # type: ignore[assignment]
    q = Q_GRASP.copy()
    for k in range(1, 2000):
        cmd, status = ctrl.step(_obs(k * DT, q))
        tel = status.telemetry
        odometry = float(tel["odometry_angle_rad"])
        if valid:
            assert float(tel["estimated_angle_rad"]) == pytest.approx(
                w * odometry + (1 - w) * cue.angle_rad, abs=1e-12
            )
            assert tel["odometry_share"] == w
        else:
            assert float(tel["estimated_angle_rad"]) == odometry
            assert tel["odometry_share"] == 1.0
            assert tel["estimate_flagged"] == 0.0  # never valid: nothing was lost
        if status.code.is_terminal:
            break
        cue.angle_rad = float(tel["commanded_angle_rad"])
        q = Q_GRASP + 0.5 * (cmd.q_target - Q_GRASP)
    assert status.code is Status.DONE
    commanded = float(status.telemetry["commanded_angle_rad"])
    estimated = float(status.telemetry["estimated_angle_rad"])
    step = math.radians(cfg.speed.step_deg)
    if not valid:  # odometry alone: the command bound (1.0) ends it
        assert commanded == pytest.approx(gamma, abs=step)
    elif cue_bound is None:  # the fused estimate reaches gamma
        assert estimated == pytest.approx(gamma, abs=math.radians(cfg.stopping.done_tolerance_deg))
        assert commanded > 1.3 * gamma
    else:
        assert commanded == pytest.approx(cue_bound * gamma, abs=step)
        assert estimated < gamma


def test_a_cue_lost_after_it_was_valid_flags_the_estimate_and_odometry_steers_alone() -> None:
    cfg = ReorientConfig(feedback=FeedbackMode.TOUCH, control_dt=DT)
    ctrl = CircularReorientation(cfg, HAND)
    ctrl.reset(_obs(0.0, Q_GRASP), ReorientTask(axis_W=np.array([1.0, 0, 0]), angle_rad=0.3))
    cue = _StubCue()
    ctrl._normal_cue = cue  # type: ignore[assignment]
    q = Q_GRASP.copy()
    flags, shares = [], []
    for k in range(1, 31):
        cue.valid = k <= 10
        cue.angle_rad = 0.0
        cmd, status = ctrl.step(_obs(k * DT, q))
        flags.append(status.telemetry["estimate_flagged"])
        shares.append(status.telemetry["odometry_share"])
        q = cmd.q_target
    assert flags[:10] == [0.0] * 10 and flags[10:] == [1.0] * 20
    assert shares[:10] == [cfg.stopping.odometry_weight] * 10 and shares[10:] == [1.0] * 20
