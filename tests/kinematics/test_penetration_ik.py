"""s3's penetration-based execution: SLSQP joint tracking of fingertip targets (Sec. II.C) on the
Allegro (any registered hand works the same way)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from inhand.errors import ConfigError, ModelError
from inhand.kinematics.chain import forward_kinematics, point_jacobian
from inhand.kinematics.dls_ik import DlsIk
from inhand.kinematics.float_chain import float_chain
from inhand.kinematics.hand import FingerKind, HandKinematics
from inhand.kinematics.penetration_ik import (
    PenetrationIkConfig,
    SlsqpIk,
    solve_chain_target,
    solve_penetration_ik,
    tracking_cost,
)
from inhand.kinematics.slsqp_tracking import TrackingCost, tracked_point
from inhand.models.registry import get_hand

ROBOT = get_hand("allegro")
HAND: HandKinematics = ROBOT.kinematics()
Q_GRASP = np.array(ROBOT.grasp.pregrasp_pose if ROBOT.grasp else ROBOT.open_pose)


def _tip(name: str, q_hand: np.ndarray) -> np.ndarray:
    f = HAND.finger(name)
    return f.fk(q_hand[list(f.joint_indices)])[:3, 3]


def _random_q(rng: np.random.Generator, margin: float = 0.1) -> np.ndarray:
    return rng.uniform(HAND.lower + margin, HAND.upper - margin)


def test_float_chain_is_the_chain_fk_and_jacobian() -> None:
    rng = np.random.default_rng(0)
    for f in HAND.fingers:
        fc = float_chain(f.chain, f.tip_center_L)
        for _ in range(20):
            q = rng.uniform(f.lower, f.upper)
            p, cols = fc.point_and_jacobian(q.tolist())
            X = forward_kinematics(f.chain, q)
            np.testing.assert_allclose(p, X[:3, :3] @ f.tip_center_L + X[:3, 3], atol=1e-15)
            np.testing.assert_allclose(
                np.array(cols).T, point_jacobian(f.chain, q, f.tip_center_L), atol=1e-15
            )


def test_the_analytic_gradient_matches_central_differences() -> None:
    rng = np.random.default_rng(1)
    for _ in range(10):
        q, q_prev = _random_q(rng), _random_q(rng)
        targets = {f.name: _tip(f.name, q) + rng.normal(0, 0.01, 3) for f in HAND.fingers}
        cost, grad = tracking_cost(HAND, targets, q, q_prev)
        idx = [i for f in HAND.fingers for i in f.joint_indices]
        h, fd = 1e-6, np.empty(len(idx))
        for k, i in enumerate(idx):
            dq = np.zeros(HAND.n_joints)
            dq[i] = h
            fd[k] = (tracking_cost(HAND, targets, q + dq, q_prev)[0] - tracking_cost(
                HAND, targets, q - dq, q_prev)[0]) / (2 * h)  # fmt: skip
        assert cost > 0
        np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(fd)))


def test_the_gradient_in_the_preconditioned_variables_is_p_transposed_times_the_q_gradient() -> (
    None
):
    rng = np.random.default_rng(2)
    f = HAND.finger("thumb")
    q0 = rng.uniform(f.lower + 0.1, f.upper - 0.1)
    part = tracked_point(f.chain, f.tip_center_L, f.fk(q0)[:3, 3] + [0.003, 0.0, -0.002], 0)
    cost = TrackingCost([part], q0, PenetrationIkConfig())
    z = rng.normal(0, 0.05, 4)
    c, g = cost(z)
    h, fd = 1e-7, np.empty(4)
    for k in range(4):
        dz = np.zeros(4)
        dz[k] = h
        fd[k] = (cost(z + dz)[0] - cost(z - dz)[0]) / (2 * h)
    np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-6 * np.max(np.abs(fd)))
    assert c == pytest.approx(cost.value_and_grad_q(cost.q(z))[0])


def test_reachable_fk_targets_are_reached_within_1e_5_m() -> None:
    rng = np.random.default_rng(3)
    for _ in range(25):
        q_true = _random_q(rng)
        q_prev = np.clip(q_true + rng.normal(0.0, 0.1, HAND.n_joints), HAND.lower, HAND.upper)
        targets = {f.name: _tip(f.name, q_true) for f in HAND.fingers}
        r = solve_penetration_ik(HAND, targets, q_prev)
        assert r.reachable and r.converged, r.residual_m
        for f in HAND.fingers:
            assert np.linalg.norm(_tip(f.name, r.q) - targets[f.name]) < 1e-5


def test_a_tick_sized_step_from_the_previous_solution_lands_within_a_micrometre() -> None:
    rng = np.random.default_rng(4)
    d = rng.normal(size=(4, 3))
    d *= 2e-4 / np.linalg.norm(d, axis=1, keepdims=True)
    targets = {f.name: _tip(f.name, Q_GRASP) + d[i] for i, f in enumerate(HAND.fingers)}
    r = solve_penetration_ik(HAND, targets, Q_GRASP)
    assert max(r.residual_m.values()) < 1e-6
    assert r.iterations <= 15  # measured 5-7; the unpreconditioned problem took 10-50


def test_bounds_hold_when_the_target_lies_behind_a_limit_and_for_a_start_outside_them() -> None:
    f = HAND.finger("index")
    q_lim = f.upper.copy()
    q_lim[0] = 0.0
    beyond = f.fk(q_lim)[:3, 3] + 0.01 * (f.fk(q_lim)[:3, 3] - f.fk(q_lim - 0.2)[:3, 3])
    q_out = f.upper + 0.3  # outside: clipped before the solve
    for q_prev in (q_lim - 0.1, q_out):
        s, _, _ = solve_chain_target(f.chain, f.tip_center_L, beyond, q_prev)
        assert np.all(s.q >= f.lower) and np.all(s.q <= f.upper)
        assert s.residual_m == pytest.approx(np.linalg.norm(f.fk(s.q)[:3, 3] - beyond))
    q_hand = Q_GRASP.copy()
    q_hand[list(f.joint_indices)] = q_out
    r = solve_penetration_ik(HAND, {"index": beyond}, q_hand)
    assert np.all(r.q >= HAND.lower) and np.all(r.q <= HAND.upper)


def test_an_unreachable_target_returns_the_nearest_reachable_point_flagged() -> None:
    """A target 0.3 m from the palm: SLSQP returns, without an exception, a point no farther
    from it than the best of 20000 sampled postures (the nearest of the workspace), flagged."""
    f = HAND.finger("middle")
    target = np.array([0.05, 0.0, 0.3])
    s, converged, _ = solve_chain_target(f.chain, f.tip_center_L, target, Q_GRASP[4:8])
    rng = np.random.default_rng(5)
    samples = rng.uniform(f.lower, f.upper, size=(20_000, 4))
    fc = float_chain(f.chain, f.tip_center_L)
    best = min(np.linalg.norm(np.array(fc.point(q.tolist())) - target) for q in samples)
    assert not s.reachable and converged
    assert s.residual_m > 0.1
    assert s.residual_m <= best + 1e-6
    r = solve_penetration_ik(HAND, {"middle": target, "index": _tip("index", Q_GRASP)}, Q_GRASP)
    assert not r.reachable and not r.fingers["middle"].reachable
    assert r.fingers["index"].reachable  # the fingers' problems are independent


def test_it_agrees_with_the_dls_ik_on_reachable_targets() -> None:
    """Both stay near the start on the redundant joint: their solutions differ by < 10 % of the
    step (measured: median 0.3 %, max 6 %) and their tips by < 1e-5 m."""
    rng, dls = np.random.default_rng(6), DlsIk()
    for k in range(40):
        f = HAND.fingers[k % 4]
        q = rng.uniform(f.lower + 0.1, f.upper - 0.1)
        q0 = q + rng.normal(0.0, 0.02, 4)
        target = f.fk(q)[:3, 3]
        s, _, _ = solve_chain_target(f.chain, f.tip_center_L, target, q0)
        d = dls(f.chain, f.tip_center_L, target, q0)
        assert s.reachable and d.reachable
        step = np.linalg.norm(d.q - q0)
        assert np.max(np.abs(s.q - d.q)) < 0.1 * step + 1e-6
        assert np.linalg.norm(f.fk(s.q)[:3, 3] - f.fk(d.q)[:3, 3]) < 1e-5


def test_fingers_without_a_target_keep_their_joints() -> None:
    targets = {"thumb": _tip("thumb", Q_GRASP) + np.array([0.0, 0.0, 1e-3])}
    r = solve_penetration_ik(HAND, targets, Q_GRASP)
    thumb = list(HAND.finger("thumb").joint_indices)
    others = [i for i in range(HAND.n_joints) if i not in thumb]
    np.testing.assert_array_equal(r.q[others], Q_GRASP[others])
    assert set(r.fingers) == {"thumb"} and r.reachable
    empty = solve_penetration_ik(HAND, {}, Q_GRASP)
    np.testing.assert_array_equal(empty.q, Q_GRASP)


def test_it_serves_as_a_finger_ik_solver() -> None:
    f = dataclasses.replace(HAND.finger("ring"), kind=FingerKind.GENERIC, ik_solver=SlsqpIk())
    q = np.array([0.1, 0.6, 0.5, 0.4])
    r = f.ik(f.fk(q)[:3, 3], q + 0.05)
    assert r.reachable and r.position_error_m < 1e-5


def test_bad_inputs_and_configs_are_refused_with_the_bad_value() -> None:
    with pytest.raises(ModelError, match="pinky"):
        solve_penetration_ik(HAND, {"pinky": np.zeros(3)}, Q_GRASP)
    with pytest.raises(ConfigError, match="target of index"):
        solve_penetration_ik(HAND, {"index": [np.nan, 0.0, 0.0]}, Q_GRASP)
    with pytest.raises(ConfigError, match="q_prev"):
        solve_penetration_ik(HAND, {}, np.zeros(3))
    with pytest.raises(ConfigError, match="ftol"):
        PenetrationIkConfig(ftol=0.0)
    with pytest.raises(ConfigError, match="max_iterations"):
        PenetrationIkConfig(max_iterations=0)
    with pytest.raises(ConfigError, match="preconditioner_damping"):
        PenetrationIkConfig(regularization_m_per_rad=1e-2, preconditioner_damping_m_per_rad=1e-3)
