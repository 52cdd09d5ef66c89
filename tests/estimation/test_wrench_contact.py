"""alpha* from a planar wrench (s5 Eqs. 3-6) on synthetic contacts with known geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from inhand.errors import ConfigError, SensorError
from inhand.estimation.wrench_contact import (
    contact_angle_gradient,
    estimate_circular_contact,
    object_orientation_from_tangent,
)
from inhand.spatial.se2 import wrap_angle
from inhand.spatial.wrench import moment_2d

R0 = 0.05  # hand radius, m


def _n(a: float) -> np.ndarray:
    return np.array([math.cos(a), math.sin(a)])


def _t(a: float) -> np.ndarray:
    return np.array([-math.sin(a), math.cos(a)])


def _wrench_at(alpha: float, f_normal: float, f_tangent: float) -> tuple[np.ndarray, float]:
    """Force of the object on the hand at c = r0 n(alpha), pushing in; tau = det([c f])."""
    f = -f_normal * _n(alpha) + f_tangent * _t(alpha)
    return f, moment_2d(R0 * _n(alpha), f)


@pytest.mark.parametrize("alpha_deg", [30.0, 120.0, -150.0, -60.0, 0.0, 90.0, 180.0, -90.0])
@pytest.mark.parametrize("f_tangent", [-1.5, 0.0, 0.7])
def test_contacts_in_all_four_quadrants(alpha_deg: float, f_tangent: float) -> None:
    alpha = math.radians(alpha_deg)
    f, tau = _wrench_at(alpha, 3.0, f_tangent)
    assert f @ _n(alpha) < 0.0  # pushes into the hand
    c = estimate_circular_contact(f, tau, R0)
    assert c.valid and not c.clipped
    assert float(wrap_angle(c.alpha_rad - alpha)) == pytest.approx(0.0, abs=1e-12)
    assert -math.pi < c.alpha_rad <= math.pi
    assert np.allclose(c.p_HC, R0 * _n(alpha), atol=1e-14)
    assert np.allclose(c.n_H, _n(alpha), atol=1e-12)
    assert np.allclose(c.t_H, _t(alpha), atol=1e-12)
    assert c.force_norm_n == pytest.approx(math.hypot(3.0, f_tangent))
    assert c.normal_force_n == pytest.approx(3.0)
    assert c.tangential_force_n == pytest.approx(f_tangent, abs=1e-12)


def test_the_plus_acos_branch_is_the_pulling_force() -> None:
    """Eq. 4's printed minus branch is right for a pushing force; a pulling one lands opposite
    on the wrench axis (the other rim intersection), which is how a sign-flipped sensor shows."""
    alpha = math.radians(40.0)
    f, tau = _wrench_at(alpha, 2.0, 0.0)  # normal force through the centre
    flipped = estimate_circular_contact(-f, -tau, R0)
    assert float(wrap_angle(flipped.alpha_rad - alpha - math.pi)) == pytest.approx(0.0, abs=1e-12)


@given(
    st.floats(-math.pi, math.pi),
    st.floats(0.2, 20.0),
    st.floats(-0.95, 0.95),
    st.floats(0.01, 0.3),
)
def test_recovers_any_pushing_contact(alpha: float, fn: float, mu: float, r0: float) -> None:
    f = -fn * _n(alpha) + mu * fn * _t(alpha)
    tau = moment_2d(r0 * _n(alpha), f)
    c = estimate_circular_contact(f, tau, r0)
    assert c.valid
    assert float(wrap_angle(c.alpha_rad - alpha)) == pytest.approx(0.0, abs=1e-9)
    assert moment_2d(c.p_HC, f) == pytest.approx(tau, abs=1e-12)  # Eq. 3 reproduced


def test_force_along_the_normal_gives_zero_torque_and_the_right_point() -> None:
    f, tau = _wrench_at(math.radians(-135.0), 4.0, 0.0)
    assert tau == pytest.approx(0.0, abs=1e-15)
    c = estimate_circular_contact(f, tau, R0)
    assert c.alpha_rad == pytest.approx(math.radians(-135.0), abs=1e-12)
    assert c.tangential_force_n == pytest.approx(0.0, abs=1e-12)


def test_purely_tangential_force_is_at_the_edge_of_validity() -> None:
    alpha = math.radians(70.0)
    f = 2.0 * _t(alpha)  # no normal component: |tau| = r0 |f| exactly
    tau = R0 * 2.0
    c = estimate_circular_contact(f, tau, R0)
    assert c.valid
    assert c.alpha_rad == pytest.approx(alpha, abs=1e-6)
    assert c.normal_force_n == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(SensorError, match="not differentiable"):
        contact_angle_gradient(f, tau * (1 + 1e-12), R0)


def test_ratio_slightly_above_one_is_clipped_beyond_tolerance_invalid() -> None:
    alpha = math.radians(-20.0)
    f = -1.5 * _t(alpha)
    tau = -R0 * 1.5 * (1.0 + 1e-9)  # rounding-size excess
    c = estimate_circular_contact(f, tau, R0)
    assert c.valid and c.clipped
    assert c.alpha_rad == pytest.approx(alpha, abs=1e-6)
    far = estimate_circular_contact(f, -R0 * 1.5 * 1.01, R0)  # the axis misses the rim
    assert not far.valid
    assert not estimate_circular_contact(f, tau, R0, ratio_tol=0.0).valid


@pytest.mark.parametrize("mag", [0.0, 0.05, 0.0999])
def test_zero_or_small_force_is_invalid_and_nan_free(mag: float) -> None:
    c = estimate_circular_contact(mag * _n(1.0), 0.0, R0)
    assert not c.valid
    assert c.force_norm_n == pytest.approx(mag)
    fields = [c.alpha_rad, *c.p_HC, *c.n_H, *c.t_H, c.normal_force_n, c.tangential_force_n]
    assert all(v == 0.0 for v in fields)
    assert estimate_circular_contact(mag * _n(1.0), 0.0, R0, min_force_n=0.0).valid == (mag > 0)


def test_orientation_from_tangent_follows_the_roll() -> None:
    """Eq. 6 with t parallel to n(theta_2): theta_2 = alpha + pi/2 and turns with alpha."""
    for alpha in np.linspace(-3.0, 3.0, 13):
        theta = object_orientation_from_tangent(_t(alpha))
        assert float(wrap_angle(theta - alpha - math.pi / 2)) == pytest.approx(0.0, abs=1e-12)
        assert np.allclose([math.cos(theta), math.sin(theta)], _t(alpha))
    with pytest.raises(ConfigError, match="t_H"):
        object_orientation_from_tangent([0.0, 0.0])


def test_gradient_matches_finite_differences() -> None:
    f, tau = _wrench_at(0.8, 2.5, -0.9)
    w = np.array([*f, tau])
    g = contact_angle_gradient(f, tau, R0)
    h = np.array([1e-6, 1e-6, 1e-8])
    fd = np.empty(3)
    for i in range(3):
        up, dn = w.copy(), w.copy()
        up[i] += h[i]
        dn[i] -= h[i]
        a_up = estimate_circular_contact(up[:2], up[2], R0).alpha_rad
        a_dn = estimate_circular_contact(dn[:2], dn[2], R0).alpha_rad
        fd[i] = float(wrap_angle(a_up - a_dn)) / (2 * h[i])
    assert np.allclose(g, fd, rtol=1e-6)


@pytest.mark.parametrize(
    ("args", "kwargs", "error", "match"),
    [
        (([1.0, 2.0, 3.0], 0.0, R0), {}, ConfigError, "f_H"),
        (([1.0, np.nan], 0.0, R0), {}, SensorError, "finite"),
        (([1.0, 0.0], np.inf, R0), {}, SensorError, "finite"),
        (([1.0, 0.0], 0.0, 0.0), {}, ConfigError, "r0_m"),
        (([1.0, 0.0], 0.0, -0.1), {}, ConfigError, "r0_m"),
        (([1.0, 0.0], 0.0, R0), {"min_force_n": -1.0}, ConfigError, "min_force_n"),
        (([1.0, 0.0], 0.0, R0), {"ratio_tol": np.nan}, ConfigError, "ratio_tol"),
    ],
)
def test_bad_inputs_raise(args: tuple, kwargs: dict, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        estimate_circular_contact(*args, **kwargs)
