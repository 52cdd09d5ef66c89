"""Algorithm 1 of s5 on exact synthetic rolling, its analytic Jacobian (Eq. 12), Eq. 13."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from inhand.errors import ConfigError, SensorError
from inhand.estimation.gaussian_fusion import chi2_interval, fuse_hand_estimates, nees
from inhand.estimation.haptic_tracking import (
    HandPoseEstimate,
    HapticTrackInit,
    estimate_object_pose,
    init_haptic_track,
    initial_angle_jacobian,
    track_object_pose,
    tracking_jacobian,
)
from inhand.spatial.se2 import rot2, se2, se2_from_params, se2_params, wrap_angle
from inhand.spatial.wrench import moment_2d

R0 = 0.04  # hand radius, m
# Hand 2 wrench covariance of s5 (Eq. A8): fx, fy in N, tau in N m.
SIGMA_W2 = np.array(
    [
        [0.00037124, 4.1716e-5, -1.7737e-6],
        [4.1716e-5, 0.00030033, 3.4014e-7],
        [-1.7737e-6, 3.4014e-7, 7.1323e-8],
    ]
)


def _n(a: float) -> np.ndarray:
    return np.array([math.cos(a), math.sin(a)])


def _t(a: float) -> np.ndarray:
    return np.array([-math.sin(a), math.cos(a)])


@dataclass(frozen=True)
class Rolling:
    """A straight object side rolling without slip on the rim, built from geometry alone.

    The side is the line a_O + s e_O in the object frame O. At rim angle alpha the side is
    tangent to the rim at c(alpha) = r0 n(alpha), along t(alpha), and the side's point at
    arc coordinate s(alpha) = s0 + r0 (alpha - alpha0) touches it (equal arc lengths).
    """

    a_O: np.ndarray
    e_angle: float
    alpha0: float
    s0: float
    r0: float = R0

    def side_point(self, s: float) -> np.ndarray:
        return self.a_O + s * _n(self.e_angle)

    def X_HO(self, alpha: float) -> np.ndarray:
        theta = alpha + math.pi / 2 - self.e_angle  # R(theta) e_O = t(alpha)
        s = self.s0 + self.r0 * (alpha - self.alpha0)
        p = self.r0 * _n(alpha) - rot2(theta) @ self.side_point(s)
        return se2(p[0], p[1], theta)


def _wrench(alpha: float, fn: float, ft: float, r0: float = R0) -> tuple[np.ndarray, float]:
    f = -fn * _n(alpha) + ft * _t(alpha)  # the object pushes into the hand
    return f, moment_2d(r0 * _n(alpha), f)


ROLL = Rolling(a_O=np.array([0.01, -0.03]), e_angle=0.4, alpha0=0.3, s0=0.02)


def test_the_synthetic_motion_really_rolls_without_slip() -> None:
    """Self-check of the generator: the touching material point has zero relative velocity."""
    for alpha in (0.3, 0.9, -0.4):
        s = ROLL.s0 + R0 * (alpha - ROLL.alpha0)
        X = ROLL.X_HO(alpha)
        p_contact = X[:2, :2] @ ROLL.side_point(s) + X[:2, 2]
        assert np.allclose(p_contact, R0 * _n(alpha), atol=1e-15)
        h = 1e-6
        pts = [(ROLL.X_HO(alpha + d) @ np.append(ROLL.side_point(s), 1.0))[:2] for d in (h, -h)]
        assert np.linalg.norm(pts[0] - pts[1]) / (2 * h) < 1e-8  # m per rad of roll
        # while the object as a whole does move
        assert np.linalg.norm(ROLL.X_HO(alpha + 0.1)[:2, 2] - X[:2, 2]) > 1e-3


@pytest.mark.parametrize("alpha_t", [0.3, 0.9, -0.5, 1.6, -1.2])
def test_exact_rolling_is_tracked_while_the_hand_moves(alpha_t: float) -> None:
    X_WH_0 = np.array([0.3, -0.1, 0.7])
    X_WH_t = np.array([0.25, 0.05, -0.9])  # the hand translates and turns too
    X_W3_0 = se2_params(se2_from_params(X_WH_0) @ ROLL.X_HO(ROLL.alpha0))
    truth = se2_params(se2_from_params(X_WH_t) @ ROLL.X_HO(alpha_t))
    f0, tau0 = _wrench(ROLL.alpha0, 3.0, 0.4)
    init = init_haptic_track(f0, tau0, X_W3_0, X_WH_0, R0)
    assert init.alpha_h0_rad == pytest.approx(ROLL.alpha0, abs=1e-12)
    f, tau = _wrench(alpha_t, 2.0, -0.8)
    pose = track_object_pose(init, X_WH_t, f, tau, R0)
    assert np.allclose(pose[:2], truth[:2], atol=1e-9)
    assert float(wrap_angle(pose[2] - truth[2])) == pytest.approx(0.0, abs=1e-9)
    # the object did move: a tracker that ignored the roll would be off
    if abs(alpha_t - ROLL.alpha0) > 0.1:
        frozen = se2_params(se2_from_params(X_WH_t) @ init.X_H3_0)
        assert np.linalg.norm(frozen[:2] - truth[:2]) > 1e-3


@st.composite
def configurations(draw: st.DrawFn) -> tuple[HapticTrackInit, np.ndarray, np.ndarray, float]:
    ang = st.floats(-math.pi, math.pi)
    pos = st.floats(-0.5, 0.5)
    X_WH_0 = np.array([draw(pos), draw(pos), draw(ang)])
    X_W3_0 = np.array([draw(pos), draw(pos), draw(ang)])
    alpha0 = draw(ang)
    init = HapticTrackInit(alpha_h0_rad=alpha0, X_W3_0=X_W3_0, X_WH_0=X_WH_0)
    X_WH_t = np.array([draw(pos), draw(pos), draw(ang)])
    # a roll of less than a half turn: at delta alpha = +-pi the tracker's wrap jumps
    alpha_t = alpha0 + draw(st.floats(-3.0, 3.0))
    f, tau = _wrench(alpha_t, draw(st.floats(0.5, 10.0)), draw(st.floats(-3.0, 3.0)) * 0.3)
    return init, X_WH_t, f, tau


@settings(max_examples=60, deadline=None)
@given(configurations())
def test_jacobian_matches_central_differences(
    cfg: tuple[HapticTrackInit, np.ndarray, np.ndarray, float],
) -> None:
    init, X_WH_t, f, tau = cfg
    J = tracking_jacobian(init, X_WH_t, f, tau, R0)
    w = np.array([*f, tau])
    h = np.array([1e-6, 1e-6, 1e-6 * R0])
    fd = np.empty((3, 3))
    for i in range(3):
        up, dn = w.copy(), w.copy()
        up[i] += h[i]
        dn[i] -= h[i]
        p_up = track_object_pose(init, X_WH_t, up[:2], up[2], R0)
        p_dn = track_object_pose(init, X_WH_t, dn[:2], dn[2], R0)
        diff = p_up - p_dn
        diff[2] = float(wrap_angle(diff[2]))
        fd[:, i] = diff / (2 * h[i])
    scale = np.max(np.abs(J)) + 1e-12
    assert np.allclose(J, fd, rtol=1e-5, atol=1e-6 * scale)
    assert np.linalg.matrix_rank(J, tol=1e-9 * scale) == 1  # depends on W only via alpha_t


def _setup(alpha_t: float = 0.8) -> tuple[HapticTrackInit, np.ndarray]:
    X_WH_0 = np.array([0.0, 0.0, 0.2])
    X_W3_0 = se2_params(se2_from_params(X_WH_0) @ ROLL.X_HO(ROLL.alpha0))
    init = init_haptic_track(*_wrench(ROLL.alpha0, 3.0, 0.0), X_W3_0, X_WH_0, R0)
    return init, np.array([0.02, -0.01, 0.5])


def test_covariance_is_eq_13_and_is_consistent_with_monte_carlo() -> None:
    """Orientation NEES of noisy-wrench samples against J Sigma J^T hits the chi2(1) rate."""
    init, X_WH_t = _setup()
    f, tau = _wrench(0.8, 3.0, 0.5)
    est = estimate_object_pose(init, X_WH_t, f, tau, R0, SIGMA_W2)
    J = tracking_jacobian(init, X_WH_t, f, tau, R0)
    assert est.valid
    assert np.allclose(est.cov, J @ SIGMA_W2 @ J.T)
    assert np.allclose(est.pose, track_object_pose(init, X_WH_t, f, tau, R0))
    assert est.delta_alpha_rad == pytest.approx(0.8 - ROLL.alpha0)
    rng = np.random.default_rng(7)
    noise = rng.multivariate_normal(np.zeros(3), SIGMA_W2, size=2000)
    err = np.array(
        [
            float(
                wrap_angle(
                    track_object_pose(init, X_WH_t, f + w[:2], tau + w[2], R0)[2] - est.pose[2]
                )
            )
            for w in noise
        ]
    )
    assert np.std(err) == pytest.approx(math.sqrt(est.cov[2, 2]), rel=0.08)
    lo, hi = chi2_interval(1, 0.95)
    rate = np.mean((err**2 / est.cov[2, 2] >= lo) & (err**2 / est.cov[2, 2] <= hi))
    assert rate == pytest.approx(0.95, abs=0.02)


@settings(max_examples=40, deadline=None)
@given(configurations())
def test_initial_angle_jacobian_matches_central_differences(
    cfg: tuple[HapticTrackInit, np.ndarray, np.ndarray, float],
) -> None:
    init, X_WH_t, f, tau = cfg
    j0 = initial_angle_jacobian(init, X_WH_t, f, tau, R0)
    h = 1e-7
    poses = []
    for sign in (1.0, -1.0):
        moved = HapticTrackInit(
            alpha_h0_rad=init.alpha_h0_rad + sign * h, X_W3_0=init.X_W3_0, X_WH_0=init.X_WH_0
        )
        poses.append(track_object_pose(moved, X_WH_t, f, tau, R0))
    fd = poses[0] - poses[1]
    fd[2] = float(wrap_angle(fd[2]))
    fd /= 2 * h
    assert np.allclose(j0, fd, rtol=1e-5, atol=1e-7)
    assert j0[2] == pytest.approx(-1.0)  # the object turns back by what alpha_h0 is off


def test_alpha_h0_variance_is_propagated_and_matches_monte_carlo() -> None:
    """A biased alpha_h0 (one draw per track) spreads the pose as j0 var0 j0^T predicts."""
    _, X_WH_t = _setup()
    X_WH_0 = np.array([0.0, 0.0, 0.2])
    X_W3_0 = se2_params(se2_from_params(X_WH_0) @ ROLL.X_HO(ROLL.alpha0))
    f0, tau0 = _wrench(ROLL.alpha0, 3.0, 0.0)
    S0 = SIGMA_W2 / 40  # the mean of 40 samples
    init = init_haptic_track(f0, tau0, X_W3_0, X_WH_0, R0, Sigma_W0=S0)
    from inhand.estimation.wrench_contact import contact_angle_gradient

    g = contact_angle_gradient(f0, tau0, R0)
    assert init.alpha_h0_var_rad2 == pytest.approx(g @ S0 @ g, rel=1e-12)
    f, tau = _wrench(0.8, 3.0, 0.5)
    exact0 = HapticTrackInit(alpha_h0_rad=init.alpha_h0_rad, X_W3_0=X_W3_0, X_WH_0=X_WH_0)
    with_v0 = estimate_object_pose(init, X_WH_t, f, tau, R0, SIGMA_W2)
    without = estimate_object_pose(exact0, X_WH_t, f, tau, R0, SIGMA_W2)
    j0 = initial_angle_jacobian(init, X_WH_t, f, tau, R0)
    assert np.allclose(with_v0.cov - without.cov, init.alpha_h0_var_rad2 * np.outer(j0, j0))
    assert np.linalg.matrix_rank(with_v0.cov, tol=1e-16) == 2  # alpha_t and alpha_h0
    rng = np.random.default_rng(3)
    noise = rng.multivariate_normal(np.zeros(3), S0, size=1500)
    errs = []
    for w in noise:
        biased = init_haptic_track(f0 + w[:2], tau0 + w[2], X_W3_0, X_WH_0, R0)
        e = track_object_pose(biased, X_WH_t, f, tau, R0) - with_v0.pose
        e[2] = float(wrap_angle(e[2]))
        errs.append(e)
    emp = np.cov(np.array(errs).T)
    pred = with_v0.cov - without.cov
    assert np.sqrt(np.diag(emp)) == pytest.approx(np.sqrt(np.diag(pred)), rel=0.08)


def test_slip_and_normal_model_error_lie_along_the_contact_frame() -> None:
    init, X_WH_t = _setup()
    alpha = 0.8
    f, tau = _wrench(alpha, 3.0, 0.5)
    bare = estimate_object_pose(init, X_WH_t, f, tau, R0, SIGMA_W2)
    est = estimate_object_pose(
        init, X_WH_t, f, tau, R0, SIGMA_W2, slip_std_m=2e-5, normal_std_m=3e-6
    )
    extra = est.cov - bare.cov
    R = rot2(float(X_WH_t[2]))
    t_W, n_W = R @ _t(alpha), R @ _n(alpha)
    assert t_W @ extra[:2, :2] @ t_W == pytest.approx(4e-10, rel=1e-9)
    assert n_W @ extra[:2, :2] @ n_W == pytest.approx(9e-12, rel=1e-9)
    assert np.allclose(extra[2], 0.0) and np.allclose(extra[:, 2], 0.0)  # position only
    with pytest.raises(ConfigError, match="slip_std_m"):
        estimate_object_pose(init, X_WH_t, f, tau, R0, SIGMA_W2, slip_std_m=-1.0)
    with pytest.raises(ConfigError, match="alpha_h0_var_rad2"):
        HapticTrackInit(
            alpha_h0_rad=0.0, X_W3_0=np.zeros(3), X_WH_0=np.zeros(3), alpha_h0_var_rad2=-1.0
        )


def test_orientation_noise_scales_as_one_over_force() -> None:
    init, X_WH_t = _setup()
    s = [
        math.sqrt(
            estimate_object_pose(init, X_WH_t, *_wrench(0.8, fn, 0.0), R0, SIGMA_W2).cov[2, 2]
        )
        for fn in (2.0, 4.0)
    ]
    assert s[0] / s[1] == pytest.approx(2.0, rel=1e-6)


def test_cov_floor_is_added_and_makes_the_covariance_full_rank() -> None:
    init, X_WH_t = _setup()
    f, tau = _wrench(0.8, 3.0, 0.5)
    bare = estimate_object_pose(init, X_WH_t, f, tau, R0, SIGMA_W2)
    floor = np.array([1e-8, 2e-8, 1e-6])
    floored = estimate_object_pose(init, X_WH_t, f, tau, R0, SIGMA_W2, cov_floor=floor)
    assert np.linalg.matrix_rank(bare.cov, tol=1e-14) == 1
    assert np.allclose(floored.cov - bare.cov, np.diag(floor), atol=1e-18)
    assert np.linalg.eigvalsh(floored.cov)[0] > 0.0


def test_no_contact_gives_an_invalid_estimate_and_tracking_raises() -> None:
    init, X_WH_t = _setup()
    est = estimate_object_pose(init, X_WH_t, np.array([0.01, 0.0]), 0.0, R0, SIGMA_W2)
    assert not est.valid
    assert np.all(est.pose == 0.0) and np.all(est.cov == 0.0)
    tangential = estimate_object_pose(init, X_WH_t, 2.0 * _t(0.8), 2.0 * R0, R0, SIGMA_W2)
    assert not tangential.valid
    with pytest.raises(SensorError, match="no valid contact"):
        track_object_pose(init, X_WH_t, np.zeros(2), 0.0, R0)
    with pytest.raises(SensorError, match="t0"):
        init_haptic_track(np.zeros(2), 0.0, np.zeros(3), np.zeros(3), R0)


NOT_SYMMETRIC = SIGMA_W2 + np.array([[0, 1e-4, 0], [0, 0, 0], [0, 0, 0]])
NOT_PSD = np.diag([1e-4, -1e-4, 1e-8])


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"Sigma_W": NOT_SYMMETRIC}, ConfigError, "symmetric"),
        ({"Sigma_W": NOT_PSD}, ConfigError, "semi-definite"),
        ({"Sigma_W": np.eye(2)}, ConfigError, "Sigma_W"),
        ({"Sigma_W": np.full((3, 3), np.nan)}, ConfigError, "Sigma_W"),
        ({"r0_m": 0.0}, ConfigError, "r0_m"),
        ({"X_WH_t": np.array([0.0, 0.0])}, ConfigError, "X_WH_t"),
        ({"X_WH_t": np.array([0.0, np.nan, 0.0])}, ConfigError, "X_WH_t"),
        ({"f_H": np.array([np.nan, 1.0])}, SensorError, "finite"),
        ({"f_H": np.array([1.0, 1.0, 0.0])}, ConfigError, "f_H"),
        ({"cov_floor": np.array([-1.0, 0.0, 0.0])}, ConfigError, "cov_floor"),
        ({"cov_floor": np.array([1.0, 0.0])}, ConfigError, "cov_floor"),
    ],
)
def test_bad_inputs_raise_naming_the_value(kwargs: dict, error: type, match: str) -> None:
    init, X_WH_t = _setup()
    f, tau = _wrench(0.8, 3.0, 0.5)
    args = {"X_WH_t": X_WH_t, "f_H": f, "tau_H": tau, "r0_m": R0, "Sigma_W": SIGMA_W2}
    args.update(kwargs)
    with pytest.raises(error, match=match):
        estimate_object_pose(init, **args)


def test_init_and_estimate_dataclasses_validate() -> None:
    with pytest.raises(ConfigError, match="X_W3_0"):
        HapticTrackInit(alpha_h0_rad=0.0, X_W3_0=np.zeros(2), X_WH_0=np.zeros(3))
    with pytest.raises(ConfigError, match="alpha_h0_rad"):
        HapticTrackInit(alpha_h0_rad=math.nan, X_W3_0=np.zeros(3), X_WH_0=np.zeros(3))
    with pytest.raises(ConfigError, match="finite"):
        HandPoseEstimate(True, np.array([0.0, np.inf, 0.0]), np.eye(3))
    init = HapticTrackInit(alpha_h0_rad=0.0, X_W3_0=[1.0, 2.0, 3.0], X_WH_0=np.zeros(3))
    with pytest.raises(ValueError, match="read-only"):
        init.X_W3_0[0] = 5.0


# Hand 1 wrench covariance of s5 (Eq. A7).
SIGMA_W1 = np.array(
    [
        [1.1829e-5, 1.9456e-6, 4.261e-9],
        [1.9456e-6, 3.3399e-5, 6.4659e-8],
        [4.261e-9, 6.4659e-8, 1.9294e-9],
    ]
)
# Two hands squeezing a box of half-height 0.03 m from below (side y = -h) and above (y = +h).
SIDE_1 = Rolling(a_O=np.array([0.0, -0.03]), e_angle=math.pi, alpha0=1.2, s0=0.005)
SIDE_2 = Rolling(a_O=np.array([0.0, 0.03]), e_angle=0.0, alpha0=-1.9, s0=-0.01)
FLOOR = np.array([1e-12, 1e-12, 1e-12])


def _dual_case() -> tuple[list[HapticTrackInit], list[np.ndarray], list[float], np.ndarray]:
    """Both hands roll on their sides while the object moves; hand poses follow from rolling."""
    X_W3_0, X_W3_t = np.array([0.1, 0.2, 0.3]), np.array([0.12, 0.17, 0.9])
    inits, hands, alphas = [], [], [1.5, -1.5]
    for side, alpha_t in zip((SIDE_1, SIDE_2), alphas, strict=True):
        X_WH_0 = se2_from_params(X_W3_0) @ np.linalg.inv(side.X_HO(side.alpha0))
        X_WH_t = se2_from_params(X_W3_t) @ np.linalg.inv(side.X_HO(alpha_t))
        f0, tau0 = _wrench(side.alpha0, 3.0, 0.2)
        inits.append(init_haptic_track(f0, tau0, X_W3_0, se2_params(X_WH_0), R0))
        hands.append(se2_params(X_WH_t))
    return inits, hands, alphas, X_W3_t


def test_two_hands_fused_track_the_true_pose_and_reduce_the_error() -> None:
    inits, hands, alphas, truth = _dual_case()
    sigmas = (SIGMA_W1, SIGMA_W2)
    wrenches = [_wrench(a, 3.0, 0.3 * (-1) ** i) for i, a in enumerate(alphas)]
    exact = [
        estimate_object_pose(i, X, f, tau, R0, S, cov_floor=FLOOR)
        for i, X, (f, tau), S in zip(inits, hands, wrenches, sigmas, strict=True)
    ]
    for e in (*exact, fuse_hand_estimates(exact)):
        assert np.allclose(e.pose[:2], truth[:2], atol=1e-9)
        assert float(wrap_angle(e.pose[2] - truth[2])) == pytest.approx(0.0, abs=1e-9)
    rng = np.random.default_rng(11)
    err_hand: list[list[np.ndarray]] = [[], []]
    err_fused, nees_theta = [], []
    for _ in range(400):
        ests = []
        for h in range(2):
            w = rng.multivariate_normal(np.zeros(3), sigmas[h])
            f, tau = wrenches[h]
            ests.append(
                estimate_object_pose(
                    inits[h], hands[h], f + w[:2], tau + w[2], R0, sigmas[h], cov_floor=FLOOR
                )
            )
            err_hand[h].append(ests[h].pose - truth)
        fused = fuse_hand_estimates(ests)
        e = fused.pose - truth
        e[2] = float(wrap_angle(e[2]))
        err_fused.append(e)
        nees_theta.append(nees(e[2:], fused.cov[2:, 2:]))
    rms_hand = [np.sqrt(np.mean(np.square(err_hand[h]), axis=0)) for h in range(2)]
    rms_fused = np.sqrt(np.mean(np.square(err_fused), axis=0))
    assert rms_fused[2] < min(r[2] for r in rms_hand)
    # each hand errs only along one line; two lines intersect at the truth (to first order)
    assert np.linalg.norm(rms_fused[:2]) < 0.1 * min(np.linalg.norm(r[:2]) for r in rms_hand)
    lo, hi = chi2_interval(1, 0.95)
    rate = np.mean((np.array(nees_theta) >= lo) & (np.array(nees_theta) <= hi))
    assert rate == pytest.approx(0.95, abs=0.04)
