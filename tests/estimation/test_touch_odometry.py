"""Touch odometry: exact rigid twists, rank deficiency, slip residual, rotation integration."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.estimation.touch_odometry import (
    initial_touch_odometry,
    solve_object_twist,
    update_touch_odometry,
    update_touch_odometry_floats,
)
from inhand.spatial.rotations import rotation_angle, so3_exp


def _rigid(rng: np.random.Generator, k: int) -> tuple[np.ndarray, ...]:
    """Random contacts on a ~30 mm object and the velocities of a random rigid twist there."""
    p_ref = rng.normal(size=3) * 0.05
    p = p_ref + rng.normal(size=(k, 3)) * 0.03
    v_O = rng.normal(size=3) * 0.05
    omega = rng.normal(size=3) * 2.0
    v = v_O + np.cross(omega, p - p_ref)
    return p, v, p_ref, v_O, omega


@pytest.mark.parametrize("k", [3, 4])
@pytest.mark.parametrize("seed", range(10))
def test_exact_rigid_twist_is_recovered(k: int, seed: int) -> None:
    p, v, p_ref, v_O, omega = _rigid(np.random.default_rng(seed), k)
    tw = solve_object_twist(p, v, p_ref)
    assert tw.rank == 6
    assert np.allclose(tw.v_W, v_O, atol=1e-9)
    assert np.allclose(tw.omega_W, omega, atol=1e-9)
    assert tw.residual_rms_m_s < 1e-9


def test_weights_do_not_change_an_exact_solution() -> None:
    p, v, p_ref, v_O, omega = _rigid(np.random.default_rng(11), 4)
    tw = solve_object_twist(p, v, p_ref, weights=[1.0, 5.0, 0.1, 2.0])
    assert np.allclose(tw.omega_W, omega, atol=1e-9) and np.allclose(tw.v_W, v_O, atol=1e-9)


def test_two_contacts_are_rank_deficient_and_min_norm() -> None:
    rng = np.random.default_rng(2)
    p = np.array([[0.03, 0.0, 0.0], [-0.03, 0.0, 0.0]])  # the line through them is the x axis
    p_ref = np.zeros(3)  # on the line
    omega = np.array([0.7, -1.1, 0.4])
    v_O = rng.normal(size=3) * 0.02
    v = v_O + np.cross(omega, p - p_ref)
    tw = solve_object_twist(p, v, p_ref)
    assert tw.rank == 5
    assert tw.residual_rms_m_s < 1e-12
    # spin about the contact line is unobservable: min-norm sets it to zero
    assert np.allclose(tw.omega_W, [0.0, omega[1], omega[2]], atol=1e-9)
    assert np.allclose(tw.v_W, v_O, atol=1e-9)
    assert solve_object_twist(p[:1], v[:1], p_ref).rank == 3


def test_residual_grows_with_slip_at_one_contact() -> None:
    p, v, p_ref, _, _ = _rigid(np.random.default_rng(5), 4)
    residuals = []
    for slip in (0.0, 0.001, 0.005, 0.02):
        v_slip = v.copy()
        v_slip[2] += slip * np.array([1.0, 0.0, 0.0])
        residuals.append(solve_object_twist(p, v_slip, p_ref).residual_rms_m_s)
    assert residuals[0] < 1e-12
    assert all(b > a for a, b in itertools.pairwise(residuals))
    # linear in the slip speed, and a finite fraction of it
    assert residuals[3] / residuals[1] == pytest.approx(20.0, rel=1e-6)
    assert 0.1 * 0.02 < residuals[3] < 0.02


def test_constant_omega_integrates_to_its_exponential() -> None:
    omega = np.array([0.4, -0.9, 1.3])
    p = np.array([[0.03, 0.0, 0.0], [0.0, 0.03, 0.0], [0.0, 0.0, 0.03], [-0.02, -0.02, 0.0]])
    state = initial_touch_odometry()
    dt = 1e-3
    for _ in range(1000):
        # the contacts turn with the object (rolling): rotate them by the current estimate
        p_now = p @ state.R_WO.T
        state = update_touch_odometry(state, p_now, np.cross(omega, p_now), np.zeros(3), dt)
    assert state.updated and state.rank == 6 and state.n_contacts == 4
    assert np.allclose(state.R_WO, so3_exp(omega), atol=1e-6)
    assert state.t == pytest.approx(1.0)
    assert state.slip_m < 1e-9
    assert np.allclose(state.R_WO @ state.R_WO.T, np.eye(3), atol=1e-12)


def test_slip_integrates_the_residual() -> None:
    p, v, p_ref, _, _ = _rigid(np.random.default_rng(8), 3)
    v = v.copy()
    v[0] += [0.01, 0.0, 0.0]
    rms = solve_object_twist(p, v, p_ref).residual_rms_m_s
    state = initial_touch_odometry()
    for _ in range(50):
        state = update_touch_odometry(state, p, v, p_ref, 0.01)
    assert state.slip_m == pytest.approx(50 * 0.01 * rms)
    assert state.residual_rms_m_s == pytest.approx(rms)


def test_fewer_than_two_valid_contacts_do_not_rotate() -> None:
    omega = np.array([0.0, 0.0, 1.0])
    p = np.array([[0.03, 0.0, 0.0], [np.nan, 0.0, 0.0], [0.0, 0.03, 0.0]])
    v = np.cross(omega, np.nan_to_num(p))
    start = update_touch_odometry(initial_touch_odometry(), p, v, np.zeros(3), 0.1)
    assert start.updated and start.n_contacts == 2  # the NaN contact is dropped
    s1 = update_touch_odometry(start, p[:1], v[:1], np.zeros(3), 0.1)
    assert not s1.updated and s1.n_contacts == 1
    assert np.array_equal(s1.R_WO, start.R_WO) and s1.slip_m == start.slip_m
    assert s1.t == pytest.approx(0.2)
    s0 = update_touch_odometry(s1, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(3), 0.1)
    assert not s0.updated and s0.n_contacts == 0
    assert rotation_angle(s0.R_WO) == pytest.approx(0.1, abs=1e-9)


def test_pure_update_does_not_mutate_state() -> None:
    state = initial_touch_odometry()
    p, v, p_ref, _, _ = _rigid(np.random.default_rng(1), 3)
    new = update_touch_odometry(state, p, v, p_ref, 0.1)
    assert np.array_equal(state.R_WO, np.eye(3)) and state.t == 0.0
    assert new is not state and rotation_angle(new.R_WO) > 0.0


def test_bad_inputs_raise() -> None:
    p = np.zeros((3, 3))
    with pytest.raises(ConfigError, match=r"\(k, 3\)"):
        solve_object_twist(np.zeros((3, 2)), np.zeros((3, 2)), np.zeros(3))
    with pytest.raises(ConfigError, match="weights"):
        solve_object_twist(p, p, np.zeros(3), weights=[1.0, -1.0, 1.0])
    with pytest.raises(ConfigError, match="dt"):
        update_touch_odometry(initial_touch_odometry(), p, p, np.zeros(3), 0.0)
    with pytest.raises(ConfigError, match="finite"):
        solve_object_twist([[np.nan, 0, 0]], [[0, 0, 0]], np.zeros(3))


# -- the float solve and its fallback ------------------------------------------------------------
def _lstsq_reference(p: np.ndarray, v: np.ndarray, p_ref: np.ndarray) -> np.ndarray:
    """(v_O, omega) by numpy's lstsq of the stacked system (the solver before the float path)."""
    rows = []
    for rx, ry, rz in p - p_ref:
        rows += [[1, 0, 0, 0, rz, -ry], [0, 1, 0, -rz, 0, rx], [0, 0, 1, ry, -rx, 0]]
    return np.linalg.lstsq(np.array(rows, float), v.reshape(-1), rcond=1e-9)[0]


@pytest.mark.parametrize("seed", range(10))
def test_noisy_twist_agrees_with_the_stacked_lstsq(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for k in (3, 4, 5):
        p, v, p_ref, _, _ = _rigid(rng, k)
        v = v + rng.normal(size=v.shape) * 0.005  # slip: a non-zero residual
        tw = solve_object_twist(p, v, p_ref)
        x = _lstsq_reference(p, v, p_ref)
        assert tw.rank == 6
        assert np.allclose(tw.v_W, x[:3], rtol=0.0, atol=1e-12 * np.linalg.norm(x))
        assert np.allclose(tw.omega_W, x[3:], rtol=0.0, atol=1e-12 * np.linalg.norm(x[3:]))


@pytest.mark.parametrize("k", [3, 4, 6])
def test_collinear_contacts_fall_back_to_the_min_norm_rank_5_solution(k: int) -> None:
    rng = np.random.default_rng(k)
    d = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    p = np.outer(rng.normal(size=k) * 0.03, d)  # on the line through the origin along d
    omega, v_O = np.array([0.7, -1.1, 0.4]), np.array([0.01, 0.0, -0.02])
    v = v_O + np.cross(omega, p)
    tw = solve_object_twist(p, v, np.zeros(3))
    assert tw.rank == 5 and tw.residual_rms_m_s < 1e-12
    assert np.allclose(tw.omega_W, omega - (omega @ d) * d, atol=1e-9)  # no spin about d
    assert np.allclose(tw.v_W, v_O, atol=1e-9)
    state = update_touch_odometry(initial_touch_odometry(), p, v, np.zeros(3), 0.01)
    assert state.rank == 5 and np.allclose(state.omega_W, tw.omega_W, atol=1e-15)


def test_float_update_is_the_array_update() -> None:
    """The same step on float triples: NaN contacts dropped, < 2 contacts, rank 5 and rank 6."""
    rng = np.random.default_rng(4)
    p, v, p_ref, _, _ = _rigid(rng, 4)
    cases = [(p, v), (p[:2], v[:2]), (p[:1], v[:1]), (p[:0], v[:0])]
    p_nan = p.copy()
    p_nan[1, 2] = np.nan
    cases.append((p_nan, v))
    a = b = initial_touch_odometry()
    for _ in range(3):
        for P, V in cases:
            a = update_touch_odometry(a, P, V, p_ref, 0.01)
            b = update_touch_odometry_floats(b, P.tolist(), V.tolist(), tuple(p_ref), 0.01)
            assert np.array_equal(a.R_WO, b.R_WO) and np.array_equal(a.omega_W, b.omega_W)
            assert (a.slip_m, a.n_contacts, a.rank, a.updated, a.t) == (
                b.slip_m, b.n_contacts, b.rank, b.updated, b.t
            )  # fmt: skip
    with pytest.raises(ConfigError, match="as long"):
        update_touch_odometry_floats(a, p.tolist(), v[:2].tolist(), p_ref, 0.01)
    with pytest.raises(ConfigError, match="dt"):
        update_touch_odometry_floats(a, p.tolist(), v.tolist(), p_ref, -0.01)
    with pytest.raises(ConfigError, match="p_ref_W"):
        update_touch_odometry_floats(a, p.tolist(), v.tolist(), (0.0, np.inf, 0.0), 0.01)


def test_a_step_is_the_svd_projection_of_the_turned_rotation() -> None:
    """R_WO <- polar(exp([omega dt]x) R_WO), the SVD's U V^T, to rounding."""
    rng = np.random.default_rng(6)
    state = initial_touch_odometry()
    for _ in range(20):
        p, v, p_ref, _, _ = _rigid(rng, 4)
        new = update_touch_odometry(state, p, v, p_ref, 0.05)
        U, _, Vt = np.linalg.svd(so3_exp(new.omega_W * 0.05) @ state.R_WO)
        assert np.allclose(new.R_WO, U @ Vt, rtol=0.0, atol=1e-15)
        state = new


def test_rotation_does_not_drift_over_100k_steps() -> None:
    omega = np.array([0.4, -0.9, 1.3])  # rad/s
    p = np.array([[0.03, 0.0, 0.0], [0.0, 0.03, 0.0], [0.0, 0.0, 0.03], [-0.02, -0.02, 0.0]])
    P, V = p.tolist(), np.cross(omega, p).tolist()
    state, dt, n = initial_touch_odometry(), 1e-4, 100_000
    worst = 0.0
    for i in range(n):
        state = update_touch_odometry_floats(state, P, V, (0.0, 0.0, 0.0), dt)
        if i % 1000 == 0:
            worst = max(worst, float(np.abs(state.R_WO.T @ state.R_WO - np.eye(3)).max()))
    assert worst < 1e-15
    assert np.linalg.det(state.R_WO) == pytest.approx(1.0, abs=1e-15)
    assert np.allclose(state.R_WO, so3_exp(omega * n * dt), rtol=0.0, atol=1e-11)
    assert state.slip_m < 1e-12
