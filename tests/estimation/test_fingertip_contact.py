"""Fingertip contact from a 3-axis force: exact for normal forces, invalid below threshold."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from inhand.errors import ConfigError
from inhand.estimation.fingertip_contact import estimate_fingertip_contact
from inhand.sensors.readings import Force3
from inhand.spatial.rotations import axis_angle_to_matrix
from inhand.spatial.transforms import make

C_L = np.array([0.01, -0.02, 0.05])
R = 0.0137


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


@given(
    st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).filter(
        lambda v: np.linalg.norm(v) > 0.1
    ),
    st.floats(0.5, 30.0),
)
def test_normal_force_in_any_direction_gives_the_true_point(n: list[float], mag: float) -> None:
    n_true = _unit(np.array(n))  # outward normal at the true contact
    p_true = C_L + R * n_true
    f_L = -mag * n_true  # the object pushes into the dome
    c = estimate_fingertip_contact(Force3(t=0.0, force_S=f_L), center_L=C_L, radius=R)
    assert c.valid
    assert c.force_n == pytest.approx(mag)
    assert np.allclose(c.p_L, p_true, atol=1e-12)
    assert np.allclose(c.normal_L, n_true, atol=1e-12)
    assert np.allclose(c.force_L, f_L)
    assert np.linalg.norm(c.p_L - C_L) == pytest.approx(R)


def test_sensor_frame_rotation_is_applied() -> None:
    R_LS = axis_angle_to_matrix([0.2, 1.0, -0.3], 1.3)
    n_true = _unit(np.array([0.3, -0.4, 0.8]))
    f_L = -4.0 * n_true
    reading = Force3(t=0.0, force_S=R_LS.T @ f_L)
    c = estimate_fingertip_contact(reading, center_L=C_L, radius=R, X_LS=make(R_LS, [1, 2, 3]))
    assert np.allclose(c.p_L, C_L + R * n_true, atol=1e-12)
    assert np.allclose(c.force_L, f_L)


def test_friction_tilts_the_estimate_by_the_force_angle() -> None:
    """Documented bias: a tangential component moves the estimate by r * angle along the dome."""
    n_true = np.array([0.0, 0.0, 1.0])
    f_L = -5.0 * n_true + np.array([2.0, 0.0, 0.0])  # friction on the tip along +x
    c = estimate_fingertip_contact(Force3(t=0.0, force_S=f_L), center_L=C_L, radius=R)
    angle = np.arccos(np.clip(c.normal_L @ n_true, -1, 1))
    assert angle == pytest.approx(np.arctan2(2.0, 5.0))
    assert c.normal_L[0] < 0.0  # displaced opposite to the friction on the tip


@pytest.mark.parametrize("mag", [0.0, 0.1, 0.299])
def test_below_threshold_is_invalid(mag: float) -> None:
    f = mag * _unit(np.array([1.0, 2.0, -3.0]))
    c = estimate_fingertip_contact(Force3(t=0.0, force_S=f), center_L=C_L, radius=R)
    assert not c.valid
    assert c.force_n == pytest.approx(mag)
    assert np.array_equal(c.p_L, C_L) and np.array_equal(c.normal_L, np.zeros(3))
    no_threshold = estimate_fingertip_contact(
        Force3(t=0.0, force_S=f), center_L=C_L, radius=R, min_force_n=0.0
    )
    assert no_threshold.valid == (mag > 0.0)


@pytest.mark.parametrize(
    "force", [[np.nan, 0.0, -2.0], [np.inf, 1.0, 1.0], [1.0, 2.0], [[1.0, 2.0, 3.0]] * 2]
)
def test_non_finite_or_malformed_readings_are_invalid_not_nan(force: list[float]) -> None:
    reading = Force3(t=0.0, force_S=np.asarray(force, dtype=float))
    c = estimate_fingertip_contact(reading, center_L=C_L, radius=R)
    assert not c.valid and c.force_n == 0.0
    for a in (c.p_L, c.normal_L, c.force_L):
        assert np.all(np.isfinite(a))


def test_invalid_reading_is_invalid_even_with_force() -> None:
    reading = Force3(t=0.0, valid=False, force_S=np.array([0.0, 0.0, -5.0]))
    c = estimate_fingertip_contact(reading, center_L=C_L, radius=R)
    assert not c.valid and c.force_n == pytest.approx(5.0)


def test_bad_geometry_raises() -> None:
    r = Force3(t=0.0, force_S=np.array([0.0, 0.0, -1.0]))
    with pytest.raises(ConfigError, match=r"radius.*-0\.01"):
        estimate_fingertip_contact(r, center_L=C_L, radius=-0.01)
    with pytest.raises(ConfigError, match="center_L"):
        estimate_fingertip_contact(r, center_L=[0.0, 0.0], radius=R)
    with pytest.raises(ConfigError, match="X_LS"):
        estimate_fingertip_contact(r, center_L=C_L, radius=R, X_LS=np.eye(3))
