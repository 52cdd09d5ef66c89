"""GraspAcquisition on synthetic observations: approach, s1 force law, HOLDING, balanced targets.

Every observation is built by hand (no simulator): the encoders report the joints the controller
commanded on the previous tick (perfect servos) and each fingertip sensor reports a force chosen
by the test, in its sensor frame S (the distal link's orientation at the dome centre).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from inhand.control.grasp_acquisition import GraspAcquisition, GraspConfig
from inhand.control.grasp_keeping import ForceKeepingConfig
from inhand.control.interface import Observation, Status
from inhand.control.tasks import GraspTask, ReorientTask
from inhand.errors import ConfigError
from inhand.kinematics.chain import forward_kinematics, point_jacobian
from inhand.models.hands.allegro import KP, TIP_COMPLIANCE_M_PER_N, allegro_kinematics
from inhand.sensors.readings import Force3, JointState

HAND = allegro_kinematics()
CENTER_W = np.array([0.08, 0.0, 0.025])
#: Fingers wait beyond the grasp centre along the palm's z and close along -z; the thumb waits
#: on the near side and closes along +z (the layout of the reorient experiment's pre-grasp).
APPROACH_W = {
    "index": np.array([0.0, 0.0, -1.0]),
    "middle": np.array([0.0, 0.0, -1.0]),
    "ring": np.array([0.0, 0.0, -1.0]),
    "thumb": np.array([0.0, 0.0, 1.0]),
}
#: An open pre-grasp (PREGRASP_POSE-like): every tip 65 mm from the grasp centre along z, no joint
#: at a limit (IK of the reorient experiment's pre-grasp, rounded).
Q_OPEN = np.array(
    [
        *(-0.3188, 0.4734, 0.4529, 0.5737, 0.0, 0.3462, 0.6751, 0.4786),
        *(0.3188, 0.4734, 0.4529, 0.5737, 1.2, 1.0028, 0.4065, 1.6599),
    ]
)
DT = 0.01


def _X_WL(name: str, q: np.ndarray) -> np.ndarray:
    f = HAND.finger(name)
    return forward_kinematics(f.chain, q[list(f.joint_indices)])


def _tip_W(name: str, q: np.ndarray) -> np.ndarray:
    """The dome centre of a finger in {W} at the hand joints q."""
    X = _X_WL(name, q)
    return X[:3, :3] @ HAND.finger(name).tip_center_L + X[:3, 3]


def _obs(t: float, q: np.ndarray, forces_W: dict[str, np.ndarray] | None = None) -> Observation:
    """Encoders at q; each named finger's sensor reports the force f_W ({W}) in its frame S."""
    forces_W = forces_W or {}
    readings = {}
    for f in HAND.fingers:
        f_W = forces_W.get(f.name, np.zeros(3))
        f_S = _X_WL(f.name, q)[:3, :3].T @ f_W
        readings[f.sensor] = Force3(t=t, force_S=f_S, frame=f"{f.name}_tip")
    return Observation(
        t=t,
        joints=JointState(t=t, q=np.array(q, dtype=float), names=HAND.joint_names),
        q_command=np.array(q, dtype=float),
        readings=readings,
    )


def _pressing(magnitudes: dict[str, float]) -> dict[str, np.ndarray]:
    """Forces of an object lying along each finger's approach: outward normal n = approach,
    the force on the sensor is -|f| n."""
    return {n: -m * APPROACH_W[n] for n, m in magnitudes.items()}


def _stiffness(name: str, q: np.ndarray, n_W: np.ndarray) -> float:
    """Fingertip stiffness along n, N/m: 1 / (|J^T n|^2 / kp + pad compliance) (independent)."""
    f = HAND.finger(name)
    J = point_jacobian(f.chain, q[list(f.joint_indices)], f.tip_center_L)
    return 1.0 / (float(np.sum((J.T @ n_W) ** 2)) / KP + TIP_COMPLIANCE_M_PER_N)


def _all_finite(telemetry: dict) -> bool:
    return all(np.all(np.isfinite(np.asarray(v, dtype=float))) for v in telemetry.values())


# Balanced targets for three parallel fingers opposed by the thumb, weight w = 10, f_d = 5 N:
# (I + w G) f = f_d 1 with fingers a, thumb b gives 31 a - 10 b = 5 and 11 b - 30 a = 5.
FINGER_TARGET_N = 105.0 / 41.0
THUMB_TARGET_N = 305.0 / 41.0
BALANCED = {"index": FINGER_TARGET_N, "middle": FINGER_TARGET_N, "ring": FINGER_TARGET_N}
BALANCED["thumb"] = THUMB_TARGET_N


@pytest.mark.parametrize("explicit_approach", [True, False])
def test_free_fingertips_close_at_the_approach_speed(explicit_approach: bool) -> None:
    cfg = GraspConfig(approach_speed_m_s=0.03, control_dt=DT)
    task = GraspTask(center_W=CENTER_W, approach_W=APPROACH_W if explicit_approach else {})
    ctrl = GraspAcquisition(cfg, HAND)
    q = Q_OPEN.copy()
    ctrl.reset(_obs(0.0, q), task)
    step_m = cfg.approach_speed_m_s * cfg.control_dt  # 0.3 mm per tick
    start = {f: _tip_W(f, q) for f in HAND.finger_names}
    along = dict.fromkeys(HAND.finger_names, 0.0)
    n_ticks = 40
    for k in range(n_ticks):
        before = {f: _tip_W(f, q) for f in HAND.finger_names}
        cmd, status = ctrl.step(_obs(k * DT, q))
        assert status.code is Status.OK
        assert cmd.q_target.shape == (HAND.n_joints,)
        assert _all_finite(dict(status.telemetry))
        q = cmd.q_target
        for f in HAND.finger_names:
            if explicit_approach:
                a = APPROACH_W[f]
            else:  # towards the grasp centre from where the commanded tip was
                a = (CENTER_W - before[f]) / np.linalg.norm(CENTER_W - before[f])
            d = _tip_W(f, q) - before[f]
            # damped least squares reaches ~99 % of a 0.3 mm step, in the right direction
            assert np.linalg.norm(d - step_m * a) < 0.03 * step_m, (f, k, d / step_m)
            along[f] += float(d @ a)
    for f in HAND.finger_names:
        assert along[f] == pytest.approx(n_ticks * step_m, rel=0.03)
        moved = _tip_W(f, q) - start[f]
        if explicit_approach:  # straight along the approach: no lateral drift (< 0.2 mm in 12 mm)
            lateral = moved - (moved @ APPROACH_W[f]) * APPROACH_W[f]
            assert np.linalg.norm(lateral) < 2e-4, (f, lateral)


def test_force_law_backs_off_above_target_and_pushes_in_below() -> None:
    """s1 Sec. II.B along the approach axis: delta = -lambda e for e = f - f_target > 0, and
    +lambda |e| for e < 0, with lambda = loop_gain / k (k the fingertip stiffness)."""
    cfg = GraspConfig(control_dt=DT, keeping=ForceKeepingConfig(centroid_gain=0.05))
    ctrl = GraspAcquisition(cfg, HAND)
    q = Q_OPEN.copy()
    ctrl.reset(_obs(0.0, q), GraspTask(center_W=CENTER_W, approach_W=APPROACH_W))
    errors_n = {"index": +2.0, "middle": -1.0, "ring": 0.0, "thumb": +1.0}
    forces = _pressing({f: BALANCED[f] + e for f, e in errors_n.items()})
    cmd, status = ctrl.step(_obs(0.0, q, forces))
    for f, e in errors_n.items():
        assert status.telemetry[f"{f}_target_n"] == pytest.approx(BALANCED[f], rel=1e-9)
        assert status.telemetry[f"{f}_force_n"] == pytest.approx(BALANCED[f] + e, rel=1e-9)
        keep = cfg.keeping
        assert keep.loop_gain is not None
        lam = keep.loop_gain / _stiffness(f, q, APPROACH_W[f])
        expected = float(np.clip(-lam * e, -keep.max_push_m, keep.max_push_m))
        d = _tip_W(f, cmd.q_target) - _tip_W(f, q)
        along = float(d @ APPROACH_W[f])
        if e > 0:
            assert along < 0, f"{f} is pushed {e} N too hard but moved {along} m into the object"
        elif e < 0:
            assert along > 0, f"{f} is {-e} N short but moved {along} m away from the object"
        assert along == pytest.approx(expected, rel=0.03, abs=1e-9), f
        assert np.linalg.norm(d - along * APPROACH_W[f]) < 0.03 * abs(expected) + 1e-9, f


def test_force_law_step_is_bounded_per_tick() -> None:
    keep = ForceKeepingConfig(loop_gain=None, lambda_m_per_n=0.001, max_push_m=0.0005)
    cfg = GraspConfig(control_dt=DT, keeping=keep)
    ctrl = GraspAcquisition(cfg, HAND)
    q = Q_OPEN.copy()
    ctrl.reset(_obs(0.0, q), GraspTask(center_W=CENTER_W, approach_W=APPROACH_W))
    # a lone touching finger's target is f_d = 5 N; 20 N over it asks for 15 mm, bounded to 0.5
    cmd, _ = ctrl.step(_obs(0.0, q, _pressing({"middle": 20.0})))
    d = _tip_W("middle", cmd.q_target) - _tip_W("middle", q)
    assert float(d @ APPROACH_W["middle"]) == pytest.approx(-0.0005, rel=0.03)


def test_holding_after_settle_time_and_back_to_ok_when_a_finger_loses_contact() -> None:
    cfg = GraspConfig(control_dt=DT, settle_time_s=0.3, force_tolerance_n=1.0)
    need = round(cfg.settle_time_s / cfg.control_dt)  # 30 ticks
    ctrl = GraspAcquisition(cfg, HAND)
    q = Q_OPEN.copy()
    ctrl.reset(_obs(0.0, q), GraspTask(center_W=CENTER_W, approach_W=APPROACH_W))
    on_target = _pressing(BALANCED)
    t = 0.0
    codes = []
    for _ in range(need):
        cmd, status = ctrl.step(_obs(t, q, on_target))
        codes.append(status.code)
        q, t = cmd.q_target, t + DT
    assert codes[:-1] == [Status.OK] * (need - 1), "HOLDING came before settle_time_s"
    assert codes[-1] is Status.HOLDING, f"no HOLDING after {need} settled ticks"
    # forces on target, joints where commanded: the grasp is a fixed point, nothing moves
    assert np.allclose(q, Q_OPEN, atol=1e-12)
    cmd, status = ctrl.step(_obs(t, q, on_target))
    assert status.code is Status.HOLDING
    # the index loses contact: OK (not settled), and it closes again along its approach
    lost = dict(on_target)
    lost["index"] = np.zeros(3)
    cmd, status = ctrl.step(_obs(t, q, lost))
    assert status.code is Status.OK
    d = _tip_W("index", cmd.q_target) - _tip_W("index", q)
    assert float(d @ APPROACH_W["index"]) == pytest.approx(cfg.approach_speed_m_s * DT, rel=0.03)
    q, t = cmd.q_target, t + DT
    # one settled tick is not enough: the settle timer restarted from zero
    codes = []
    for _ in range(need):
        cmd, status = ctrl.step(_obs(t, q, on_target))
        codes.append(status.code)
        q, t = cmd.q_target, t + DT
    assert codes[:-1] == [Status.OK] * (need - 1)
    assert codes[-1] is Status.HOLDING


def test_a_finger_off_target_by_more_than_the_tolerance_blocks_holding() -> None:
    cfg = GraspConfig(control_dt=DT, settle_time_s=0.05, force_tolerance_n=1.0)
    ctrl = GraspAcquisition(cfg, HAND)
    q = Q_OPEN.copy()
    ctrl.reset(_obs(0.0, q), GraspTask(center_W=CENTER_W, approach_W=APPROACH_W))
    off = dict(BALANCED, thumb=THUMB_TARGET_N + 1.5)
    for k in range(20):
        _, status = ctrl.step(_obs(k * DT, Q_OPEN, _pressing(off)))
        assert status.code is Status.OK
    inside = dict(BALANCED, thumb=THUMB_TARGET_N + 0.9)  # within the tolerance: settles
    codes = [ctrl.step(_obs(k * DT, Q_OPEN, _pressing(inside)))[1].code for k in range(5)]
    assert codes == [Status.OK] * 4 + [Status.HOLDING]


@pytest.mark.parametrize(
    "settle_time_s",
    [
        0.05,
        0.3,
        0.1,
        0.14,
    ],
)
def test_holding_tick_count_is_settle_time_over_dt(settle_time_s: float) -> None:
    cfg = GraspConfig(control_dt=DT, settle_time_s=settle_time_s)
    ctrl = GraspAcquisition(cfg, HAND)
    ctrl.reset(_obs(0.0, Q_OPEN), GraspTask(center_W=CENTER_W, approach_W=APPROACH_W))
    ticks = 0
    while ticks < 100:
        ticks += 1
        if ctrl.step(_obs(ticks * DT, Q_OPEN, _pressing(BALANCED)))[1].code is Status.HOLDING:
            break
    assert ticks == math.ceil(settle_time_s / DT - 1e-9)


def test_thumb_opposing_three_fingers_gets_the_larger_balanced_target() -> None:
    ctrl = GraspAcquisition(GraspConfig(control_dt=DT), HAND)
    ctrl.reset(_obs(0.0, Q_OPEN), GraspTask(center_W=CENTER_W, approach_W=APPROACH_W))
    _, status = ctrl.step(_obs(0.0, Q_OPEN, _pressing(dict.fromkeys(HAND.finger_names, 5.0))))
    tel = status.telemetry
    targets = {f: float(tel[f"{f}_target_n"]) for f in HAND.finger_names}
    for f in ("index", "middle", "ring"):
        assert targets["thumb"] > 2.5 * targets[f]
        assert targets[f] == pytest.approx(FINGER_TARGET_N, rel=1e-9)
    assert targets["thumb"] == pytest.approx(THUMB_TARGET_N, rel=1e-9)
    # the targets nearly cancel: resultant 0.24 N instead of 10 N for equal 5 N forces
    resultant = sum(targets[f] * APPROACH_W[f] for f in HAND.finger_names)
    assert np.linalg.norm(resultant) == pytest.approx(10.0 / 41.0, rel=1e-6)
    # without balancing every finger gets f_d (s1)
    plain_cfg = GraspConfig(control_dt=DT, keeping=ForceKeepingConfig(balance_forces=False))
    plain = GraspAcquisition(plain_cfg, HAND)
    plain.reset(_obs(0.0, Q_OPEN), GraspTask(center_W=CENTER_W, approach_W=APPROACH_W))
    _, status = plain.step(_obs(0.0, Q_OPEN, _pressing(dict.fromkeys(HAND.finger_names, 5.0))))
    assert all(status.telemetry[f"{f}_target_n"] == 5.0 for f in HAND.finger_names)


def test_fingers_without_contact_have_no_target_and_report_zero_force() -> None:
    ctrl = GraspAcquisition(GraspConfig(control_dt=DT), HAND)
    ctrl.reset(_obs(0.0, Q_OPEN), GraspTask(center_W=CENTER_W, approach_W=APPROACH_W))
    _, status = ctrl.step(_obs(0.0, Q_OPEN, _pressing({"thumb": 4.0})))
    tel = status.telemetry
    assert tel["thumb_target_n"] == 5.0  # alone in contact: f_d
    assert tel["thumb_force_n"] == pytest.approx(4.0)
    for f in ("index", "middle", "ring"):
        assert f"{f}_target_n" not in tel
        assert tel[f"{f}_force_n"] == 0.0
    assert tel["fingers_in_contact"] == 1.0
    below = dict(BALANCED, ring=0.2)  # under the 0.3 N contact threshold
    assert ctrl.step(_obs(DT, Q_OPEN, _pressing(below)))[1].telemetry["fingers_in_contact"] == 3.0


def test_wrong_task_type_raises_config_error() -> None:
    ctrl = GraspAcquisition(GraspConfig(), HAND)
    with pytest.raises(ConfigError, match=r"GraspTask.*ReorientTask"):
        ctrl.reset(_obs(0.0, Q_OPEN), ReorientTask(axis_W=np.array([1.0, 0, 0]), angle_rad=0.1))


@pytest.mark.parametrize(
    ("field", "value"),
    [("approach_speed_m_s", 0.0), ("control_dt", -0.01), ("settle_time_s", float("nan"))],
)
def test_grasp_config_rejects_bad_values_naming_them(field: str, value: float) -> None:
    with pytest.raises(ConfigError, match=f"GraspConfig.{field}"):
        GraspConfig(**{field: value})  # type: ignore[arg-type]
