"""Per-tick pose IK on the kuka-pair's chains in plain numpy, against mink's PoseDiffIk."""

from __future__ import annotations

import math
import pickle
import subprocess
import sys

import numpy as np
import pose_ik_checks
import pytest

from inhand.errors import ConfigError, ModelError
from inhand.kinematics.chain_pose_ik import ChainPoseIk, ChainPoseIkConfig, tip_jacobian
from inhand.kinematics.pose_diff_ik import PoseDiffIk, PoseDiffIkConfig
from inhand.models.arms.kuka_pair import OPEN_POSE, TIP_SITES, arm_chains, build_kuka_pair
from inhand.spatial.rotations import axis_angle_to_matrix, rotation_angle, so3_exp, so3_log

CHAINS = arm_chains()
Q_OPEN = np.array(OPEN_POSE)
LOWER = np.concatenate([c.lower for c in CHAINS])
UPPER = np.concatenate([c.upper for c in CHAINS])
DT = 0.008  # the s2 control period (125 Hz), s
W = np.array([1.0, 1.0, 1.0, 0.5, 0.5, 0.5])  # the default weights: m, and m per rad


def _ik(**config: float) -> ChainPoseIk:
    return ChainPoseIk(CHAINS, n_joints=14, nominal_q=Q_OPEN, config=ChainPoseIkConfig(**config))


def _shifted_and_turned(poses: list[np.ndarray]) -> list[np.ndarray]:
    """Each pose moved 2 cm along x, y and z and turned 10 deg about a tilted axis (in T)."""
    R_turn = axis_angle_to_matrix([1.0, -2.0, 0.5], math.radians(10.0))
    targets = []
    for X in poses:
        X_target = X.copy()
        X_target[:3, :3] = X[:3, :3] @ R_turn
        X_target[:3, 3] += 0.02
        targets.append(X_target)
    return targets


def _run(solver: ChainPoseIk | PoseDiffIk, targets: list[np.ndarray], steps: int) -> tuple:
    q = Q_OPEN.copy()
    speeds, q_min, q_max = [], q.copy(), q.copy()
    for _ in range(steps):
        qdot = solver.velocities(q, targets, DT)
        assert np.all(np.isfinite(qdot))
        q = q + qdot * DT
        speeds.append(np.max(np.abs(qdot)))
        q_min, q_max = np.minimum(q_min, q), np.maximum(q_max, q)
    return q, max(speeds), q_min, q_max


def _tip_twists(qdot: np.ndarray) -> list[np.ndarray]:
    """[v; omega] of each tip in B at the open posture for the joint velocities qdot."""
    return [tip_jacobian(c, Q_OPEN[list(c.joint_indices)]) @ qdot[list(c.joint_indices)]
            for c in CHAINS]  # fmt: skip


def _pose_error(X: np.ndarray, X_target: np.ndarray) -> np.ndarray:
    """[p* - p; log(R* R^T)] in B."""
    return np.concatenate([X_target[:3, 3] - X[:3, 3], so3_log(X_target[:3, :3] @ X[:3, :3].T)])


def _cosine(a: np.ndarray, b: np.ndarray) -> float:
    return float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))


def test_tip_poses_are_the_mujoco_sites() -> None:
    ref = PoseDiffIk(build_kuka_pair().compile(), TIP_SITES, nominal_q=Q_OPEN,
                     config=PoseDiffIkConfig())  # fmt: skip
    q = Q_OPEN + np.linspace(-0.3, 0.3, 14)
    for X, X_ref in zip(_ik().tip_poses(q), ref.tip_poses(q), strict=True):
        np.testing.assert_allclose(X, X_ref, atol=1e-12)


def test_shifted_and_turned_targets_are_reached_as_with_pose_diff_ik() -> None:
    ik = _ik()
    ref = PoseDiffIk(build_kuka_pair().compile(), TIP_SITES, nominal_q=Q_OPEN,
                     config=PoseDiffIkConfig())  # fmt: skip
    targets = _shifted_and_turned(ik.tip_poses(Q_OPEN))
    for solver in (ik, ref):
        q, top_speed, _, _ = _run(solver, targets, 200)
        for X, X_target in zip(ik.tip_poses(q), targets, strict=True):
            assert np.linalg.norm(X[:3, 3] - X_target[:3, 3]) < 5e-4
            assert math.degrees(rotation_angle(X[:3, :3].T @ X_target[:3, :3])) < 0.1
        assert top_speed <= 1.0 + 1e-12


def test_first_step_moves_the_tips_as_pose_diff_ik_does() -> None:
    # speed caps lifted: at the cap the QP reshapes its step inside the joint box while
    # ChainPoseIk scales its step as a whole (twist cosines 0.89 and 0.93 at 1 rad/s)
    ik = _ik(max_joint_speed_rad_s=1e3)
    ref = PoseDiffIk(build_kuka_pair().compile(), TIP_SITES, nominal_q=Q_OPEN,
                     config=PoseDiffIkConfig(max_joint_speed_rad_s=None))  # fmt: skip
    targets = _shifted_and_turned(ik.tip_poses(Q_OPEN))
    ours = _tip_twists(ik.velocities(Q_OPEN, targets, DT))
    theirs = _tip_twists(ref.velocities(Q_OPEN, targets, DT))
    for v, v_ref, X, X_target in zip(ours, theirs, ik.tip_poses(Q_OPEN), targets, strict=True):
        assert _cosine(v, v_ref) > 0.999
        # dead-beat: one step covers the pose error (to the damping and the 10 deg curvature)
        error = np.concatenate(
            [X_target[:3, 3] - X[:3, 3], so3_log(X_target[:3, :3] @ X[:3, :3].T)]
        )
        np.testing.assert_allclose(v * DT, error, atol=1e-4)


def test_a_capped_step_keeps_the_direction_of_the_damped_least_squares_step() -> None:
    ik = _ik()
    targets = _shifted_and_turned(ik.tip_poses(Q_OPEN))
    qdot = ik.velocities(Q_OPEN, targets, DT)
    for c, X, X_target in zip(CHAINS, ik.tip_poses(Q_OPEN), targets, strict=True):
        idx = list(c.joint_indices)
        Jw = W[:, None] * tip_jacobian(c, Q_OPEN[idx])
        e = W * np.concatenate(
            [X_target[:3, 3] - X[:3, 3], so3_log(X_target[:3, :3] @ X[:3, :3].T)]
        )
        dls = Jw.T @ np.linalg.solve(Jw @ Jw.T + 1e-8 * np.eye(6), e) / DT  # lambda = 1e-4
        assert np.max(np.abs(dls)) > 10.0  # far over the 1 rad/s cap
        assert np.max(np.abs(qdot[idx])) == pytest.approx(1.0, abs=1e-12)
        assert _cosine(qdot[idx], dls) > 1.0 - 1e-12


def test_targets_out_of_reach_keep_the_joints_in_the_box() -> None:
    ik = _ik(max_joint_speed_rad_s=0.5)
    targets = [X.copy() for X in ik.tip_poses(Q_OPEN)]
    targets[0][:3, 3] += (-2.0, 0.0, 2.0)  # 2.8 m away: the arm stretches toward it
    targets[1][:3, 3] += (0.0, 3.0, 0.0)
    targets[1][:3, :3] = targets[1][:3, :3] @ axis_angle_to_matrix([0.0, 0.0, 1.0], 3.1)
    q, top_speed, q_min, q_max = _run(ik, targets, 600)
    assert top_speed <= 0.5 + 1e-12
    assert np.all(q_min >= LOWER + 0.05 - 1e-9) and np.all(q_max <= UPPER - 0.05 + 1e-9)
    assert np.linalg.norm(q - Q_OPEN) > 1.0  # it did move


def test_a_joint_inside_the_margin_band_is_sent_back_at_the_speed_cap() -> None:
    ik = _ik()
    q = Q_OPEN.copy()
    q[1] = UPPER[1] - 0.01  # 0.04 rad into the 0.05 rad band
    assert ik.velocities(q, ik.tip_poses(q), DT)[1] == pytest.approx(-1.0, abs=1e-12)


def test_a_singular_posture_gives_finite_capped_velocities() -> None:
    ik = _ik()
    q = np.zeros(14)  # both arms straight up: joints 1, 3, 5, 7 on one line
    sigma = np.linalg.svd(W[:, None] * tip_jacobian(CHAINS[0], q[:7]), compute_uv=False)
    assert sigma[-1] < 1e-9  # a true singularity: the damping is at its largest
    targets = [X.copy() for X in ik.tip_poses(q)]
    for X in targets:
        X[:3, 3] += (0.01, 0.0, -0.01)
    qdot = ik.velocities(q, targets, DT)
    assert np.all(np.isfinite(qdot)) and np.max(np.abs(qdot)) <= 1.0 + 1e-12
    assert np.max(np.abs(qdot)) > 0.1  # and it moves


def test_near_a_singularity_the_damping_bounds_the_step() -> None:
    q = np.zeros(14)
    q[[3, 10]] = 0.01  # elbows all but straight: two singular values of Jw below 2e-3
    targets = []
    for c, X in zip(CHAINS, _ik().tip_poses(q), strict=True):
        U, sigma, _ = np.linalg.svd(W[:, None] * tip_jacobian(c, q[list(c.joint_indices)]))
        assert sigma[-1] < 1e-9 and 1e-3 < sigma[-2] < 2e-3
        e_w = 1e-3 * U[:, -2]  # 1 mm (weighted) along the weakest direction the arm can move
        X_target = X.copy()
        X_target[:3, 3] += e_w[:3]
        X_target[:3, :3] = so3_exp(e_w[3:] / 0.5) @ X[:3, :3]
        targets.append(X_target)
    qdot = _ik(max_joint_speed_rad_s=1e3).velocities(q, targets, DT)  # uncapped
    for c in CHAINS:
        dq = np.linalg.norm(qdot[list(c.joint_indices)]) * DT
        # |dq| <= |e_w| / (2 lambda) at lambda ~ 1e-2 (undamped: |e_w| / sigma = 0.6 rad)
        assert 0.01 < dq <= 1e-3 / (2 * 1e-2)


def test_targets_at_the_current_poses_give_zero_velocity() -> None:
    pose_ik_checks.check_still_at_the_current_poses(_ik(), check_rotation=True)


def test_joints_in_no_chain_stay_still() -> None:
    ik = ChainPoseIk(CHAINS[1:], n_joints=15, nominal_q=np.append(Q_OPEN, 0.0),
                     config=ChainPoseIkConfig())  # fmt: skip
    q = np.append(Q_OPEN, 0.3)
    targets = _shifted_and_turned(ik.tip_poses(q))
    qdot = ik.velocities(q, targets, DT)
    assert np.all(qdot[:7] == 0.0) and qdot[14] == 0.0 and np.max(np.abs(qdot[7:14])) > 0.5


def test_runs_where_mujoco_and_mink_cannot_be_imported() -> None:
    ik = _ik()
    targets = _shifted_and_turned(ik.tip_poses(Q_OPEN))
    expected = ik.velocities(Q_OPEN, targets, DT)
    script = (
        "import pickle, sys\n"
        "sys.modules['mujoco'] = None\n"
        "sys.modules['mink'] = None\n"
        "ik, q, targets, dt = pickle.loads(sys.stdin.buffer.read())\n"
        "sys.stdout.buffer.write(pickle.dumps(ik.velocities(q, targets, dt)))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script],
        input=pickle.dumps((ik, Q_OPEN, targets, DT)),
        capture_output=True,
        check=True,
    )
    np.testing.assert_array_equal(pickle.loads(done.stdout), expected)


NOT_ROTATION = np.diag([2.0, 1.0, 1.0, 1.0])
MIRROR = np.diag([1.0, 1.0, -1.0, 1.0])


@pytest.mark.parametrize(
    ("q", "targets", "dt", "match"),
    [
        (np.zeros(13), [np.eye(4)] * 2, DT, "q must be 14 finite"),
        (np.full(14, math.nan), [np.eye(4)] * 2, DT, "q must be 14 finite"),
        (Q_OPEN, [np.eye(4)], DT, r"one finite 4 x 4 target pose per chain \('arm1', 'arm2'\)"),
        (Q_OPEN, [np.eye(4), np.eye(3)], DT, "one finite 4 x 4 target pose per chain"),
        (Q_OPEN, "eye", DT, "one finite 4 x 4 target pose per chain"),
        (Q_OPEN, [np.eye(4), np.diag([1.0, 1.0, math.inf, 1.0])], DT, "target of arm2"),
        (Q_OPEN, [np.eye(4) + np.eye(4, k=3) * math.nan, np.eye(4)], DT, "target of arm1"),
        (Q_OPEN, [NOT_ROTATION, np.eye(4)], DT, "target of arm1 must be a finite rigid"),
        (Q_OPEN, [np.eye(4), MIRROR], DT, "target of arm2 must be a finite rigid"),
        (Q_OPEN, [np.eye(4), np.eye(4) + np.eye(4, k=-3)], DT, "target of arm2.*last row"),
        (Q_OPEN, [np.eye(4)] * 2, 0.0, "dt must be finite and > 0"),
        (Q_OPEN, [np.eye(4)] * 2, math.nan, "dt must be finite and > 0"),
        (Q_OPEN, [np.eye(4)] * 2, True, "dt must be finite and > 0"),
    ],
)
def test_a_malformed_call_names_the_value(
    q: object, targets: object, dt: float, match: str
) -> None:
    with pytest.raises(ConfigError, match=match):
        _ik().velocities(q, targets, dt)  # type: ignore[arg-type]


def test_a_malformed_q_for_tip_poses_names_it() -> None:
    with pytest.raises(ConfigError, match="q must be 14 finite"):
        _ik().tip_poses(np.zeros(7))


def test_a_bad_construction_names_the_value() -> None:
    cfg = ChainPoseIkConfig()
    with pytest.raises(ConfigError, match="n_joints must be an integer >= 1, got 0"):
        ChainPoseIk(CHAINS, n_joints=0, nominal_q=Q_OPEN, config=cfg)
    with pytest.raises(ConfigError, match=r"n_joints must be an integer >= 1, got 14\.0"):
        ChainPoseIk(CHAINS, n_joints=14.0, nominal_q=Q_OPEN, config=cfg)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="chains must be a non-empty sequence"):
        ChainPoseIk((), n_joints=14, nominal_q=Q_OPEN, config=cfg)
    with pytest.raises(ModelError, match=r"distinct and in \[0, 10\).*arm2"):
        ChainPoseIk(CHAINS, n_joints=10, nominal_q=Q_OPEN[:10], config=cfg)
    with pytest.raises(ModelError, match="distinct"):
        ChainPoseIk((CHAINS[0], CHAINS[0]), n_joints=14, nominal_q=Q_OPEN, config=cfg)
    with pytest.raises(ConfigError, match="nominal_q must be 14 finite"):
        ChainPoseIk(CHAINS, n_joints=14, nominal_q=Q_OPEN[:7], config=cfg)
    with pytest.raises(ConfigError, match="nominal_q must lie inside the joint limits of arm2"):
        ChainPoseIk(CHAINS, n_joints=14, nominal_q=Q_OPEN + np.eye(14)[8] * 4.0, config=cfg)
    with pytest.raises(ModelError, match=r"arm1_joint1.*range <= 2 x joint_margin_rad \(3.0\)"):
        ChainPoseIk(CHAINS, n_joints=14, nominal_q=Q_OPEN,
                    config=ChainPoseIkConfig(joint_margin_rad=3.0))  # fmt: skip


@pytest.mark.parametrize(
    "bad",
    [
        {"orientation_weight": 0.0},
        {"damping": 0.0},
        {"damping": math.nan},
        {"singularity_margin": -0.1},
        {"singular_damping": -1.0},
        {"joint_margin_rad": -0.01},
        {"limit_gain": 0.0},
        {"limit_gain": 1.5},
        {"max_joint_speed_rad_s": math.inf},
        {"posture_gain": 2.0},
        {"posture_gain": "0.1"},
    ],
)
def test_a_bad_config_names_the_field(bad: dict[str, object]) -> None:
    name, value = next(iter(bad.items()))
    with pytest.raises(ConfigError, match=rf"ChainPoseIkConfig\.{name} must be .*{value!r}"):
        ChainPoseIkConfig(**bad)  # type: ignore[arg-type]
