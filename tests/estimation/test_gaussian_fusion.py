"""Product of Gaussians (s5 Eq. 14), fusion of the hands' estimates, NEES and its interval."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import stats

from inhand.errors import ConfigError
from inhand.estimation.gaussian_fusion import (
    chi2_interval,
    fuse_gaussians,
    fuse_hand_estimates,
    nees,
)
from inhand.estimation.haptic_tracking import HandPoseEstimate


def test_two_1d_gaussians_textbook() -> None:
    m, S = fuse_gaussians([[1.0], [4.0]], [[[1.0]], [[2.0]]])
    # m = (m1/s1 + m2/s2) / (1/s1 + 1/s2) = (1 + 2) / 1.5 = 2, S = 1 / 1.5
    assert m[0] == pytest.approx(2.0)
    assert S[0, 0] == pytest.approx(2.0 / 3.0)


def test_equal_covariances_give_the_mean_of_means() -> None:
    C = np.array([[2.0, 0.3], [0.3, 1.0]])
    means = [np.array([1.0, 2.0]), np.array([3.0, -1.0]), np.array([-1.0, 0.5])]
    m, S = fuse_gaussians(means, [C] * 3)
    assert np.allclose(m, np.mean(means, axis=0))
    assert np.allclose(S, C / 3)


@st.composite
def spd(draw: st.DrawFn, k: int) -> np.ndarray:
    A = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=k * k, max_size=k * k)))
    return A.reshape(k, k) @ A.reshape(k, k).T + 0.1 * np.eye(k)


@given(st.integers(1, 4).flatmap(lambda k: st.tuples(spd(k), spd(k), spd(k))), st.integers(0, 99))
def test_matches_information_form_eq_14_and_is_order_free(
    covs: tuple[np.ndarray, ...], seed: int
) -> None:
    k = covs[0].shape[0]
    means = list(np.random.default_rng(seed).normal(size=(3, k)))
    m, S = fuse_gaussians(means, list(covs))
    info = sum(np.linalg.inv(C) for C in covs)
    S_ref = np.linalg.inv(info)
    m_ref = S_ref @ sum(np.linalg.inv(C) @ mu for C, mu in zip(covs, means, strict=True))
    assert np.allclose(S, S_ref, atol=1e-9)
    assert np.allclose(m, m_ref, atol=1e-8)
    m2, S2 = fuse_gaussians(means[::-1], list(covs)[::-1])
    assert np.allclose(m2, m, atol=1e-8) and np.allclose(S2, S, atol=1e-9)


def test_angles_fuse_across_the_wrap() -> None:
    a, b = math.pi - 0.1, -math.pi + 0.1  # 0.2 rad apart across +-pi
    m, _ = fuse_gaussians([[a], [b]], [[[1.0]], [[1.0]]], angle_indices=(0,))
    assert abs(m[0]) == pytest.approx(math.pi)  # not 0, the naive average
    m, _ = fuse_gaussians([[a], [b]], [[[1.0]], [[3.0]]], angle_indices=(0,))
    assert m[0] == pytest.approx(math.pi - 0.1 + 0.05)  # weights 3/4, 1/4 toward a
    m, _ = fuse_gaussians([[1.0, a], [2.0, b]], [np.eye(2), np.eye(2)], angle_indices=(1,))
    assert m[0] == pytest.approx(1.5)
    assert -math.pi < m[1] <= math.pi


def test_a_singular_covariance_is_exact_along_its_null_direction() -> None:
    exact_x = np.diag([0.0, 1.0])  # knows x exactly
    m, S = fuse_gaussians([[1.0, 0.0], [3.0, 2.0]], [exact_x, np.eye(2)])
    assert m[0] == pytest.approx(1.0) and m[1] == pytest.approx(1.0)
    assert S[0, 0] == pytest.approx(0.0, abs=1e-15) and S[1, 1] == pytest.approx(0.5)
    with pytest.raises(ConfigError, match="singular"):
        fuse_gaussians([[1.0, 0.0], [3.0, 2.0]], [exact_x, exact_x])


def _estimate(pose: list[float], cov: np.ndarray, valid: bool = True) -> HandPoseEstimate:
    return HandPoseEstimate(valid, np.array(pose), cov)


def test_hand_fusion_fuses_position_and_orientation_apart_and_skips_invalid() -> None:
    C1 = np.array([[1e-6, 2e-7, 1e-6], [2e-7, 4e-6, 0.0], [1e-6, 0.0, 1e-4]])
    C2 = np.array([[4e-6, 0.0, 0.0], [0.0, 1e-6, -1e-6], [0.0, -1e-6, 4e-4]])
    e1 = _estimate([0.10, 0.20, math.pi - 0.01], C1)
    e2 = _estimate([0.12, 0.18, -math.pi + 0.01], C2)
    junk = _estimate([9.0, 9.0, 0.0], np.eye(3), valid=False)
    fused = fuse_hand_estimates([e1, junk, e2])
    assert fused.valid
    p, Sp = fuse_gaussians([e1.pose[:2], e2.pose[:2]], [C1[:2, :2], C2[:2, :2]])
    assert np.allclose(fused.pose[:2], p) and np.allclose(fused.cov[:2, :2], Sp)
    # orientation: weights 4/5 and 1/5 across the wrap
    expected = math.pi - 0.01 + 0.2 * 0.02
    assert fused.pose[2] == pytest.approx(expected)
    assert fused.cov[2, 2] == pytest.approx(1.0 / (1e4 + 2.5e3))
    assert np.all(fused.cov[:2, 2] == 0.0)  # cross terms dropped, as the paper fuses apart
    one = fuse_hand_estimates([junk, e2])
    assert np.allclose(one.pose, e2.pose)
    none = fuse_hand_estimates([junk])
    assert not none.valid and np.all(none.cov == 0.0)


def test_joint_hand_fusion_keeps_the_cross_covariance() -> None:
    # each hand's pose error lies along one line (rank one, as Eq. 13 gives) plus a small floor
    d1, d2 = np.array([1.0, 0.0, 2.0]), np.array([0.0, 1.0, -2.0])
    C1 = 1e-6 * np.outer(d1, d1) + 1e-10 * np.eye(3)
    C2 = 1e-6 * np.outer(d2, d2) + 1e-10 * np.eye(3)
    truth = np.array([0.1, 0.2, 0.3])
    e1 = _estimate(truth + 1e-3 * d1, C1)  # each hand wrong along its own uncertain line
    e2 = _estimate(truth - 1e-3 * d2, C2)
    joint = fuse_hand_estimates([e1, e2], joint=True)
    info = np.linalg.inv(C1) + np.linalg.inv(C2)
    expected = np.linalg.solve(info, np.linalg.inv(C1) @ e1.pose + np.linalg.inv(C2) @ e2.pose)
    assert np.allclose(joint.pose, expected, atol=1e-9)
    assert np.allclose(joint.cov, np.linalg.inv(info), rtol=1e-6, atol=1e-16)
    # the two lines cross at the truth: joint fusion finds it, fusing apart cannot
    apart = fuse_hand_estimates([e1, e2])
    assert np.linalg.norm(joint.pose - truth) < 1e-5
    assert np.linalg.norm(apart.pose - truth) > 1e-4


def test_nees_of_samples_lands_in_the_interval_at_the_expected_rate() -> None:
    rng = np.random.default_rng(3)
    C = np.array([[2.0, 0.5, 0.1], [0.5, 1.0, -0.2], [0.1, -0.2, 0.5]])
    samples = rng.multivariate_normal(np.zeros(3), C, size=4000)
    values = np.array([nees(e, C) for e in samples])
    lo, hi = chi2_interval(3, 0.95)
    rate = np.mean((values >= lo) & (values <= hi))
    assert rate == pytest.approx(0.95, abs=0.01)  # binomial sd 0.0034
    assert np.mean(values) == pytest.approx(3.0, abs=0.15)
    # the mean over N runs falls in the n_samples interval; an overconfident cov does not
    lo_n, hi_n = chi2_interval(3, 0.95, n_samples=4000)
    assert lo_n < np.mean(values) < hi_n
    assert np.mean([nees(e, C / 2) for e in samples[:200]]) > chi2_interval(3, n_samples=200)[1]


def test_chi2_interval_values() -> None:
    lo, hi = chi2_interval(1, 0.95)
    assert lo == pytest.approx(0.000982, rel=1e-3) and hi == pytest.approx(5.0239, rel=1e-4)
    lo2, hi2 = chi2_interval(2, 0.9)
    assert stats.chi2.cdf(lo2, 2) == pytest.approx(0.05)
    assert stats.chi2.cdf(hi2, 2) == pytest.approx(0.95)
    lo_n, hi_n = chi2_interval(2, 0.9, n_samples=50)  # the mean of 50 values: narrower, about 2
    assert lo2 < lo_n < 2.0 < hi_n < hi2
    assert stats.chi2.cdf(hi_n * 50, 100) == pytest.approx(0.95)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: fuse_gaussians([], []), "n >= 1"),
        (lambda: fuse_gaussians([[1.0]], [[[1.0]], [[1.0]]]), "n >= 1"),
        (lambda: fuse_gaussians([[1.0], [1.0, 2.0]], [[[1.0]], [[1.0]]]), r"means\[1\]"),
        (lambda: fuse_gaussians([[np.nan]], [[[1.0]]]), r"means\[0\]"),
        (lambda: fuse_gaussians([[1.0]], [[[-1.0]]]), "semi-definite"),
        (lambda: fuse_gaussians([[1.0, 0.0]], [[[1.0, 0.5], [0.0, 1.0]]]), "symmetric"),
        (lambda: fuse_gaussians([[1.0]], [[[1.0]]], angle_indices=(1,)), "angle_indices"),
        (lambda: nees([1.0, 0.0], np.diag([1.0, 0.0])), "positive definite"),
        (lambda: nees([1.0, np.inf], np.eye(2)), "error"),
        (lambda: chi2_interval(0), "dof"),
        (lambda: chi2_interval(2, 1.0), "prob"),
        (lambda: chi2_interval(2, n_samples=0), "n_samples"),
    ],
)
def test_bad_inputs_raise(call: object, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        call()  # type: ignore[operator]
