"""SE(2) transforms and angle wrapping: group properties and bad inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from inhand.errors import ConfigError
from inhand.spatial.se2 import rot2, se2, se2_from_params, se2_inv, se2_params, wrap_angle

position = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)
angle = st.floats(-20.0, 20.0, allow_nan=False, allow_infinity=False)


@given(angle)
def test_wrap_angle_lands_in_the_half_open_interval_and_keeps_the_direction(a: float) -> None:
    w = float(wrap_angle(a))
    assert -math.pi < w <= math.pi
    assert math.cos(w) == pytest.approx(math.cos(a), abs=1e-9)
    assert math.sin(w) == pytest.approx(math.sin(a), abs=1e-9)
    k = (a - w) / (2 * math.pi)
    assert k == pytest.approx(round(k), abs=1e-9)


@given(st.floats(-1e3, 1e3, allow_nan=False) | st.sampled_from([math.pi, -math.pi, -1e-300]))
def test_wrap_angle_of_a_float_is_the_array_result_bit_for_bit(a: float) -> None:
    assert float(wrap_angle(a)) == float(wrap_angle(np.array([a]))[0])


def test_wrap_angle_edges_and_arrays() -> None:
    assert float(wrap_angle(math.pi)) == math.pi
    assert float(wrap_angle(-math.pi)) == math.pi
    assert float(wrap_angle(3 * math.pi)) == pytest.approx(math.pi)
    assert float(wrap_angle(-1e-17)) == -1e-17
    out = wrap_angle([0.0, 2 * math.pi + 0.5, -2 * math.pi - 0.5])
    assert out.shape == (3,)
    assert np.allclose(out, [0.0, 0.5, -0.5])


@given(position, position, angle, position, position, angle)
def test_compose_invert_and_params_round_trip(
    x1: float, y1: float, t1: float, x2: float, y2: float, t2: float
) -> None:
    A, B = se2(x1, y1, t1), se2(x2, y2, t2)
    assert np.allclose(se2_inv(A) @ A, np.eye(3), atol=1e-12)
    assert np.allclose(A @ se2_inv(A), np.eye(3), atol=1e-12)
    p = se2_params(A @ B)
    # composition: position R1 p2 + p1, heading t1 + t2
    assert np.allclose(p[:2], rot2(t1) @ [x2, y2] + [x1, y1], atol=1e-12)
    assert float(wrap_angle(p[2] - (t1 + t2))) == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(se2_params(A), [x1, y1, wrap_angle(t1)], atol=1e-12)
    assert np.allclose(se2_from_params([x1, y1, t1]), A)


def test_se2_maps_points_like_eq_7() -> None:
    T = se2(1.0, 2.0, math.pi / 2)
    assert np.allclose(T @ [1.0, 0.0, 1.0], [1.0, 3.0, 1.0])


@pytest.mark.parametrize(
    "bad",
    [
        np.eye(2),
        np.full((3, 3), np.nan),
        np.array([[2.0, 0, 0], [0, 1, 0], [0, 0, 1]]),  # not a rotation
        np.array([[1.0, 0, 0], [0, -1, 0], [0, 0, 1]]),  # a reflection
        np.array([[1.0, 0, 0], [0, 1, 0], [0.1, 0, 1]]),  # bad last row
    ],
)
def test_bad_matrices_are_refused(bad: np.ndarray) -> None:
    with pytest.raises(ConfigError, match="T must"):
        se2_params(bad)
    with pytest.raises(ConfigError, match="T must"):
        se2_inv(bad)


def test_bad_params_name_the_value() -> None:
    with pytest.raises(ConfigError, match="X_WH"):
        se2_from_params([1.0, 2.0], name="X_WH")
    with pytest.raises(ConfigError, match="pose"):
        se2_from_params([1.0, np.inf, 0.0])
