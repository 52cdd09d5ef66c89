"""The haptic tracker (s5 Sec. 4-5) as a pure estimator, on synthetic dual-arm rolling.

The synthetic truth is built from geometry alone: the object moves, each straight side rolls
without slip on its disc hand (the contact point's arc length on the rim equals its travel along
the side), and each 2R arm's joints are solved so that its hand is where that rolling puts it.
The tracker only sees the joints, the contact wrenches and one start pose measurement.
"""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap
from dataclasses import dataclass, replace

import numpy as np
import pytest
from scipy.optimize import fsolve
from scipy.spatial.transform import Rotation

from inhand.errors import ConfigError
from inhand.estimation.gaussian_fusion import chi2_interval, fuse_hand_estimates, nees
from inhand.estimation.haptic_floats import pose_between, start_covariance
from inhand.estimation.haptic_tracker import (
    HapticReadings,
    HapticTrackerConfig,
    HapticTrackerState,
    initial_haptic_tracker,
    update_haptic_tracker,
)
from inhand.estimation.haptic_tracking import estimate_object_pose, init_haptic_track
from inhand.estimation.start_pose import StartPoseSource
from inhand.kinematics.planar_arm import PlanarArm, planar_arm_ik, planar_arm_pose
from inhand.sensors.readings import JointState, PoseMeasurement, Wrench
from inhand.spatial.se2 import rot2, se2, se2_from_params, se2_params, wrap_angle
from inhand.spatial.wrench import moment_2d

R0 = 0.05  # hand radius, m
W = 0.08  # object width between the two sides, m
ARMS = (
    PlanarArm(base_W=(-0.25, 0.0), elbow_sign=-1),
    PlanarArm(base_W=(0.25, 0.0), elbow_sign=1),
)
X_W3_START = np.array([0.0, 0.35, 0.05])
MOTION = np.array([0.012, 0.018, 0.2])  # object displacement over the motion: m, m, rad
T0, DT = 1.0, 0.005
# s5 Eqs. A7, A8: the hands' wrench covariances [fx, fy, tau]
SIGMA_W = (
    np.array(
        [
            [1.1829e-5, 1.9456e-6, 4.261e-9],
            [1.9456e-6, 3.3399e-5, 6.4659e-8],
            [4.261e-9, 6.4659e-8, 1.9294e-9],
        ]
    ),
    np.array(
        [
            [0.00037124, 4.1716e-5, -1.7737e-6],
            [4.1716e-5, 0.00030033, 3.4014e-7],
            [-1.7737e-6, 3.4014e-7, 7.1323e-8],
        ]
    ),
)
# a motion-capture frame A 1.2 m above the plane looking down (x along W's x, z down)
X_WA = np.eye(4)
X_WA[:3, :3] = np.diag([1.0, -1.0, -1.0])
X_WA[:3, 3] = [0.0, 0.35, 1.2]
COV_A = np.diag([0.32e-3, 0.32e-3, 0.48e-3, 3.2e-3, 3.2e-3, 3.2e-3]) ** 2
MARKER_Z = 0.015  # marker frame height above the plane, m


def _n(a: float) -> np.ndarray:
    return np.array([math.cos(a), math.sin(a)])


@dataclass(frozen=True)
class Side:
    """A straight object side a_O + s e_O rolling without slip on a rim of radius R0."""

    a_O: tuple[float, float]
    e_angle: float
    alpha0: float
    s0: float = 0.0

    def X_HO(self, alpha: float) -> np.ndarray:
        theta = alpha + math.pi / 2 - self.e_angle  # the side lies along the rim's tangent
        s = self.s0 + R0 * (alpha - self.alpha0)  # equal arc lengths: no slip
        p = R0 * _n(alpha) - rot2(theta) @ (np.array(self.a_O) + s * _n(self.e_angle))
        return se2(p[0], p[1], theta)


def _object_pose(t: float) -> np.ndarray:
    u = min(max((t - T0) / 0.3, 0.0), 1.0)
    return X_W3_START + (3 * u**2 - 2 * u**3) * MOTION


def _start_sides() -> tuple[tuple[Side, Side], tuple[np.ndarray, np.ndarray]]:
    """Hand 1 on side a1a2 (x = -W/2), hand 2 on a3a4 (x = +W/2), contacts at mid-side."""
    X = se2_from_params(X_W3_START)
    sides, qs = [], []
    for arm, sign in zip(ARMS, (-1.0, 1.0), strict=True):
        p = (X @ [sign * (W / 2 + R0), 0.0, 1.0])[:2]
        q = planar_arm_ik(arm, p).q
        th_H = planar_arm_pose(arm, q)[2]
        normal = X_W3_START[2] + (0.0 if sign < 0 else math.pi)  # rim normal toward the object
        alpha0 = float(wrap_angle(normal - th_H))
        e_angle = math.pi / 2 if sign < 0 else -math.pi / 2
        sides.append(Side(a_O=(sign * W / 2, 0.0), e_angle=e_angle, alpha0=alpha0))
        qs.append(q)
    return (sides[0], sides[1]), (qs[0], qs[1])


SIDES, Q_START = _start_sides()


def _solve_hand(i: int, X_W3: np.ndarray, guess: np.ndarray) -> np.ndarray:
    """(q_shoulder, q_elbow, alpha) with the hand where rolling side i on it puts it."""

    def residual(z: np.ndarray) -> np.ndarray:
        want = se2_params(se2_from_params(X_W3) @ np.linalg.inv(SIDES[i].X_HO(float(z[2]))))
        got = planar_arm_pose(ARMS[i], z[:2])
        return np.array([*(got[:2] - want[:2]), float(wrap_angle(got[2] - want[2]))])

    z = fsolve(residual, guess, xtol=1e-13)
    assert np.max(np.abs(residual(z))) < 1e-12
    return z


@dataclass(frozen=True)
class Sample:
    t: float
    X_W3: np.ndarray
    q: np.ndarray  # (4,)
    alpha: tuple[float, float]


def _trajectory(t_end: float = T0 + 0.35) -> list[Sample]:
    out: list[Sample] = []
    z = [np.append(Q_START[i], SIDES[i].alpha0) for i in range(2)]
    for t in np.arange(0.75, t_end, DT):
        X = _object_pose(float(t))
        z = [_solve_hand(i, X, z[i]) for i in range(2)]
        out.append(Sample(float(t), X, np.concatenate([z[0][:2], z[1][:2]]), (z[0][2], z[1][2])))
    return out


TRAJ = _trajectory()
SQUEEZE = ((3.0, 0.2), (3.0, -0.3))  # per hand: normal and tangential force, N


def _wrench(i: int, alpha: float, t: float, noise: np.ndarray | None = None) -> Wrench:
    fn, ft = SQUEEZE[i]
    f = -fn * _n(alpha) + ft * np.array([-math.sin(alpha), math.cos(alpha)])
    tau = moment_2d(R0 * _n(alpha), f)
    w = np.array([f[0], f[1], tau]) + (0.0 if noise is None else noise)
    return Wrench(t=t, force_S=np.array([w[0], w[1], 0.0]), torque_S=np.array([0.0, 0.0, w[2]]))


def _measurement(X_W3: np.ndarray, t: float, e_A: np.ndarray | None = None) -> PoseMeasurement:
    """The marker frame (level, over the object frame) as the motion capture reports it."""
    X_WB = np.eye(4)
    X_WB[:3, :3] = Rotation.from_euler("z", X_W3[2]).as_matrix()
    X_WB[:3, 3] = [X_W3[0], X_W3[1], MARKER_Z]
    X_AB = np.linalg.inv(X_WA) @ X_WB
    p, R = X_AB[:3, 3], X_AB[:3, :3]
    if e_A is not None:
        p, R = p + e_A[:3], Rotation.from_rotvec(e_A[3:]).as_matrix() @ R
    return PoseMeasurement(t=t, p_AB=p, quat_AB=Rotation.from_matrix(R).as_quat(scalar_first=True))


def _config(**kw: object) -> HapticTrackerConfig:
    base: dict[str, object] = {
        "arms": ARMS,
        "r0_m": R0,
        "sigma_W": SIGMA_W,
        "t0_s": T0,
        "init_window_s": 0.2,
        "min_force_n": 1.0,
        "start": StartPoseSource(X_WA=X_WA, cov_A=COV_A),
    }
    base.update(kw)
    return HapticTrackerConfig(**base)  # type: ignore[arg-type]


def _wrench_noise(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 2, 3) draws of both hands' wrench noise (Eqs. A7, A8)."""
    L = [np.linalg.cholesky(S) for S in SIGMA_W]
    z = rng.standard_normal((n, 2, 3))
    return np.stack([z[:, h] @ L[h].T for h in range(2)], axis=1)


def _run(
    config: HapticTrackerConfig,
    noise: np.ndarray | None = None,
    e_A: np.ndarray | None = None,
    traj: list[Sample] = TRAJ,
) -> list[HapticTrackerState]:
    state = initial_haptic_tracker(config)
    start = _measurement(X_W3_START, 0.95, e_A)  # in the still window before t0
    states = []
    zero = np.zeros((2, 3))
    for k, s in enumerate(traj):
        w = zero if noise is None else noise[k]
        readings = HapticReadings(
            joints=JointState(t=s.t, q=s.q),
            wrenches=(_wrench(0, s.alpha[0], s.t, w[0]), _wrench(1, s.alpha[1], s.t, w[1])),
            start_pose=start if s.t >= 0.95 else None,
        )
        state = update_haptic_tracker(state, readings)
        states.append(state)
    return states


def test_the_synthetic_motion_rolls_both_sides_and_moves_the_object() -> None:
    alphas = np.array([s.alpha for s in TRAJ])
    rolled = np.degrees(np.ptp(alphas, axis=0))
    assert np.all(rolled > 5.0)  # both sides really roll on their hands
    assert np.ptp([s.X_W3[2] for s in TRAJ]) == pytest.approx(MOTION[2])


def test_exact_readings_are_tracked_exactly_by_each_hand_and_the_fusion() -> None:
    # with model error terms: at t0 (no roll yet) each hand's wrench covariance lies along its
    # contact tangent, the two tangents are parallel, and Eq. 14 alone would be undefined
    states = _run(_config(slip_std_m=1e-5, normal_std_m=1e-6, floor_angle_std_deg=0.01))
    before = [st for st in states if st.estimate.t < T0 - 1e-9]
    assert all(st.estimate.fused is None and not st.tracking for st in before)
    tracked = [st for st in states if st.estimate.t >= T0 - 1e-9]
    assert tracked and all(st.tracking for st in tracked) and not tracked[-1].failure
    for st, s in zip(tracked, TRAJ[len(before) :], strict=True):
        est = st.estimate
        for e in (*est.hands, est.fused):
            assert e is not None and e.valid
            np.testing.assert_allclose(e.pose[:2], s.X_W3[:2], atol=1e-9)
            assert float(wrap_angle(e.pose[2] - s.X_W3[2])) == pytest.approx(0.0, abs=1e-9)
        # Eq. 6's heading from each hand's contact tangent, also before t0
        np.testing.assert_allclose(est.theta_haptic, [s.X_W3[2]] * 2, atol=1e-9)
    # a tracker that ignored the rolling would be off by millimetres
    assert np.linalg.norm(TRAJ[-1].X_W3[:2] - X_W3_START[:2]) > 0.01


def test_it_matches_algorithm_1_and_eq_14_of_the_reference_functions_on_noisy_wrenches() -> None:
    """The tracker's float path gives the numbers of init_haptic_track + estimate_object_pose
    + fuse_hand_estimates (numpy), with the start term added as the module says."""
    cfg = _config(slip_std_m=1.3e-5, normal_std_m=3e-6, floor_angle_std_deg=0.05)
    walls = _wrench_noise(np.random.default_rng(5), len(TRAJ))
    st = _run(cfg, noise=walls)[-1]
    i0 = next(k for k, s in enumerate(TRAJ) if s.t >= T0 - 0.2)
    k0 = next(k for k, s in enumerate(TRAJ) if s.t >= T0 - 1e-9)
    start = st.start
    assert start is not None
    floor = np.array([0.0, 0.0, math.radians(0.05) ** 2])
    own = []
    for h in range(2):
        ws = [_wrench(h, s.alpha[h], s.t, walls[k][h]) for k, s in enumerate(TRAJ)]
        mean = np.mean([[w.force_S[0], w.force_S[1], w.torque_S[2]] for w in ws[i0 : k0 + 1]], 0)
        n = k0 + 1 - i0
        X_WH_0 = planar_arm_pose(ARMS[h], TRAJ[k0].q[2 * h : 2 * h + 2])
        init = init_haptic_track(
            mean[:2], mean[2], start.pose, X_WH_0, R0, Sigma_W0=SIGMA_W[h] / n, min_force_n=1.0
        )
        X_WH = planar_arm_pose(ARMS[h], TRAJ[-1].q[2 * h : 2 * h + 2])
        w = ws[-1]
        e = estimate_object_pose(
            init, X_WH, w.force_S[:2], w.torque_S[2], R0, SIGMA_W[h], cov_floor=floor,
            slip_std_m=1.3e-5, normal_std_m=3e-6, min_force_n=1.0,
        )  # fmt: skip
        own.append(e)
        got = st.estimate.hands[h]
        common = np.array(start_covariance(start.cov.tolist(), start.pose[2], e.pose[2]))
        np.testing.assert_allclose(got.pose, e.pose, rtol=0, atol=1e-12)
        np.testing.assert_allclose(got.cov, e.cov + common, rtol=1e-9, atol=1e-18)
    fused = fuse_hand_estimates(own)
    common = np.array(start_covariance(start.cov.tolist(), start.pose[2], fused.pose[2]))
    np.testing.assert_allclose(st.estimate.fused.pose, fused.pose, rtol=0, atol=1e-12)
    np.testing.assert_allclose(st.estimate.fused.cov, fused.cov + common, rtol=1e-9, atol=1e-18)


def test_a_start_pose_error_moves_rigidly_with_the_object_and_is_in_the_covariance() -> None:
    """X_W3_t = A X_W3_0 with A rigid: a start error [dp, dtheta] is [R(theta_t - theta_0) dp,
    dtheta] at t, exactly; the start term of the covariance is that map applied to Sigma_0."""
    dp_W = np.array([3e-4, -2e-4, 0.0])
    e_A = np.concatenate([X_WA[:3, :3].T @ dp_W, X_WA[:3, :3].T @ [0.0, 0.0, 2e-3]])
    st = _run(_config(), e_A=e_A)[-1]
    fused = st.estimate.fused
    err = fused.pose - TRAJ[-1].X_W3
    np.testing.assert_allclose(err[:2], rot2(MOTION[2]) @ dp_W[:2], atol=1e-9)
    assert float(wrap_angle(err[2])) == pytest.approx(2e-3, abs=1e-9)
    # the covariance is the hands' own (a start source claiming exactness gives it) plus
    # B Sigma_0 B^T, Sigma_0 the measurement's covariance projected to the plane
    exact = StartPoseSource(X_WA=X_WA, cov_A=np.zeros((6, 6)))
    own = _run(_config(start=exact), e_A=e_A)[-1].estimate.fused
    J = np.zeros((3, 6))
    J[0, :3], J[1, :3], J[2, 3:] = X_WA[0, :3], X_WA[1, :3], X_WA[2, :3]
    S0 = J @ COV_A @ J.T
    B = np.eye(3)
    B[:2, :2] = rot2(fused.pose[2] - st.start.pose[2])
    np.testing.assert_allclose(fused.cov - own.cov, B @ S0 @ B.T, rtol=1e-9, atol=1e-20)
    np.testing.assert_allclose(st.start.cov, S0, rtol=1e-12, atol=1e-20)


def test_the_covariance_is_honest_over_start_and_wrench_noise() -> None:
    """Monte Carlo over the start measurement's error (drawn from its covariance) and the wrench
    noise of every tick: the fused pose's 3-dof NEES at the end of the motion is chi-square."""
    rng = np.random.default_rng(8)
    cfg = _config(floor_angle_std_deg=0.01)
    traj = TRAJ[next(k for k, s in enumerate(TRAJ) if s.t >= T0 - 0.25) :: 2]  # 10 ms ticks
    values, without = [], []
    for _ in range(300):
        e_A = rng.multivariate_normal(np.zeros(6), COV_A)
        st = _run(cfg, noise=_wrench_noise(rng, len(traj)), e_A=e_A, traj=traj)[-1]
        e = st.estimate.fused.pose - traj[-1].X_W3
        e[2] = float(wrap_angle(e[2]))
        values.append(nees(e, st.estimate.fused.cov))
        common = start_covariance(
            st.start.cov.tolist(), st.start.pose[2], st.estimate.fused.pose[2]
        )
        without.append(nees(e, st.estimate.fused.cov - np.array(common)))
    lo, hi = chi2_interval(3, 0.95)
    v = np.array(values)
    assert np.mean((v >= lo) & (v <= hi)) == pytest.approx(0.95, abs=0.04)
    assert np.mean(v) == pytest.approx(3.0, abs=0.5)
    # without the start term the same errors would look 10x too large
    assert np.median(without) > 10 * np.median(v)


def test_each_estimate_is_formed_with_the_hand_where_its_wrench_was() -> None:
    """A wrench whose state lags the tick (delay + lag) is paired with the hand pose
    interpolated at that time, not the tick's: on the moving hands that is tens of um."""
    lag = 0.002
    cfg = _config(state_lag_s=lag)
    traj = [s for s in TRAJ if s.t <= T0 + 0.16]
    state = initial_haptic_tracker(cfg)
    start = _measurement(X_W3_START, 0.95)
    err_aligned = []
    for k, s in enumerate(traj):
        # the wrench stamped at the tick describes the state `lag` earlier: roll it there
        t_w = s.t - lag
        X_w = _object_pose(t_w)
        alpha_w = [float(s.alpha[h]) for h in range(2)]
        if k > 0 and s.t > T0:
            prev = traj[k - 1]
            u = (t_w - prev.t) / (s.t - prev.t)
            alpha_w = [prev.alpha[h] + u * (s.alpha[h] - prev.alpha[h]) for h in range(2)]
        readings = HapticReadings(
            joints=JointState(t=s.t, q=s.q),
            wrenches=(_wrench(0, alpha_w[0], s.t), _wrench(1, alpha_w[1], s.t)),
            start_pose=start if s.t >= 0.95 else None,
        )
        state = update_haptic_tracker(state, readings)
        est = state.estimate
        assert est.wrench_t == pytest.approx((t_w, t_w))
        if est.fused is not None and s.t > T0 + 0.05:
            err_aligned.append(np.linalg.norm(est.fused.pose[:2] - X_w[:2]))
    speed = np.linalg.norm(TRAJ[-1].X_W3[:2] - X_W3_START[:2]) / 0.3
    assert max(err_aligned) < 0.1 * speed * lag  # the unaligned pairing would be ~ speed * lag


def test_it_waits_for_a_start_pose_in_the_still_window_and_says_why_it_did_not_start() -> None:
    state = initial_haptic_tracker(_config())
    old = _measurement(X_W3_START, 0.5)  # before the window [t0 - 0.2, t0]
    for s in TRAJ[:60]:
        state = update_haptic_tracker(
            state,
            HapticReadings(
                joints=JointState(t=s.t, q=s.q),
                wrenches=(_wrench(0, s.alpha[0], s.t), _wrench(1, s.alpha[1], s.t)),
                start_pose=old,
            ),
        )
    assert not state.tracking and state.estimate.fused is None
    assert "no valid start pose" in state.failure and "0.2 s before t0" in state.failure


def test_no_contact_at_t0_is_a_failure_and_invalid_wrenches_are_no_readings() -> None:
    state = initial_haptic_tracker(_config())
    start = _measurement(X_W3_START, 0.95)
    for s in TRAJ[:60]:
        light = replace(_wrench(0, s.alpha[0], s.t), force_S=np.array([0.1, 0.0, 0.0]))
        invalid = replace(_wrench(1, s.alpha[1], s.t), valid=False)
        state = update_haptic_tracker(
            state,
            HapticReadings(
                joints=JointState(t=s.t, q=s.q), wrenches=(light, invalid), start_pose=start
            ),
        )
    assert state.failure.startswith("hand 1: no valid contact at t0")
    assert math.isnan(state.estimate.theta_haptic[0]) and math.isnan(state.estimate.wrench_t[1])
    assert state.estimate.hands == (None, None)


def test_without_t0_it_gives_the_orientation_from_each_wrench_only() -> None:
    cfg = _config(t0_s=None, start=None)
    states = _run(cfg)
    assert all(st.estimate.fused is None and st.estimate.hands == (None, None) for st in states)
    for st, s in zip(states, TRAJ, strict=True):
        np.testing.assert_allclose(st.estimate.theta_haptic, [s.X_W3[2]] * 2, atol=1e-9)


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"r0_m": 0.0}, "r0_m"),
        ({"init_window_s": -1.0}, "init_window_s"),
        ({"slip_std_m": float("nan")}, "slip_std_m"),
        ({"start": None}, "start pose source"),
        ({"sigma_W": (SIGMA_W[0], -SIGMA_W[1])}, "sigma_W"),
    ],
)
def test_bad_configs_name_the_value(kwargs: dict, needle: str) -> None:
    with pytest.raises(ConfigError, match=needle):
        _config(**kwargs)


def test_a_bad_joint_vector_is_refused() -> None:
    state = initial_haptic_tracker(_config())
    with pytest.raises(ConfigError, match="4 finite joint angles"):
        update_haptic_tracker(
            state, HapticReadings(joints=JointState(t=0.0, q=np.zeros(3)), wrenches=(None, None))
        )


def test_pose_between_interpolates_and_unwraps() -> None:
    X0, X1 = (0.0, 0.0, math.pi - 0.1), (1.0, 2.0, -math.pi + 0.1)
    mid = pose_between(0.0, X0, 1.0, X1, 0.5)
    assert mid[:2] == pytest.approx((0.5, 1.0)) and abs(mid[2]) == pytest.approx(math.pi)
    assert pose_between(0.0, X0, 1.0, X1, 2.0) == pytest.approx(X1)  # clamped


def test_the_tracker_module_runs_where_the_simulator_cannot_be_imported() -> None:
    """The honesty rule, by running it: the tracker imports and tracks in a process where
    mujoco, inhand.sim, inhand.experiments and the scene builders raise on import."""
    code = textwrap.dedent(
        """
        import importlib.abc, sys
        BLOCKED = ("mujoco", "inhand.sim", "inhand.experiments", "inhand.runtime",
                   "inhand.models.objects", "inhand.models.scene")
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if any(name == b or name.startswith(b + ".") for b in BLOCKED):
                    raise ImportError(f"blocked: {name}")
        sys.meta_path.insert(0, Block())
        import numpy as np
        from inhand.estimation.haptic_tracker import (
            HapticReadings, HapticTrackerConfig, initial_haptic_tracker, update_haptic_tracker)
        from inhand.estimation.start_pose import StartPoseSource
        from inhand.kinematics.planar_arm import PlanarArm
        from inhand.sensors.readings import JointState, PoseMeasurement, Wrench
        cfg = HapticTrackerConfig(
            arms=(PlanarArm(base_W=(-0.25, 0.0)), PlanarArm(base_W=(0.25, 0.0))), r0_m=0.05,
            sigma_W=(np.eye(3) * 1e-6, np.eye(3) * 1e-6), t0_s=0.01,
            init_window_s=0.01, start=StartPoseSource(X_WA=np.eye(4), cov_A=np.eye(6) * 1e-8))
        s = initial_haptic_tracker(cfg)
        w = Wrench(t=0.0, force_S=np.array([-3.0, 0.0, 0.0]), torque_S=np.zeros(3))
        p = PoseMeasurement(t=0.0, p_AB=np.array([0.0, 0.35, 0.0]), quat_AB=np.eye(4)[0])
        for k in range(4):
            r = HapticReadings(joints=JointState(t=0.005 * k, q=np.array([1.2, 0.6, 1.9, -0.6])),
                               wrenches=(w, w), start_pose=p)
            s = update_haptic_tracker(s, r)
        assert s.tracking and s.estimate.fused.valid, s.failure
        assert not [m for m in sys.modules if m.startswith(BLOCKED)]
        print("ok")
        """
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr
