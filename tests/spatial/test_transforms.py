"""Property tests for inhand.spatial.transforms (hypothesis)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from inhand.errors import ConfigError
from inhand.spatial.rotations import axis_angle_to_matrix, orthonormal_basis
from inhand.spatial.transforms import (
    apply,
    from_pos_quat,
    invert,
    make,
    rotation_about_line,
    rotz,
    se2,
)

FloatArray = NDArray[np.float64]

ATOL = 1e-9

coord = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
position = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)
angle = st.floats(-2 * math.pi, 2 * math.pi, allow_nan=False, allow_infinity=False)
points = st.tuples(position, position, position).map(lambda t: np.array(t, dtype=float))
point_clouds = hnp.arrays(np.float64, st.tuples(st.integers(0, 8), st.just(3)), elements=position)


@st.composite
def unit_vectors(draw: st.DrawFn) -> FloatArray:
    v = np.array(draw(st.tuples(coord, coord, coord)), dtype=float)
    n = float(np.linalg.norm(v))
    assume(n > 0.1)
    return v / n


@st.composite
def unit_quats(draw: st.DrawFn) -> FloatArray:
    q = np.array(draw(st.tuples(coord, coord, coord, coord)), dtype=float)
    n = float(np.linalg.norm(q))
    assume(n > 0.1)
    return q / n


@st.composite
def rotations(draw: st.DrawFn) -> FloatArray:
    q = draw(unit_quats())
    return np.asarray(Rotation.from_quat(q, scalar_first=True).as_matrix(), dtype=float)


@st.composite
def transforms(draw: st.DrawFn) -> FloatArray:
    return make(draw(rotations()), draw(points))


# --- make / invert / from_pos_quat ----------------------------------------------------------


def test_make_defaults_to_identity_parts() -> None:
    np.testing.assert_array_equal(make(), np.eye(4))
    X = make(p=[1.0, 2.0, 3.0])
    np.testing.assert_array_equal(X[:3, :3], np.eye(3))
    np.testing.assert_array_equal(X[:3, 3], [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(X[3], [0.0, 0.0, 0.0, 1.0])


@given(rotations(), points)
def test_invert_is_a_left_and_right_inverse(R: FloatArray, p: FloatArray) -> None:
    X = make(R, p)
    np.testing.assert_allclose(invert(X) @ X, np.eye(4), atol=ATOL)
    np.testing.assert_allclose(X @ invert(X), np.eye(4), atol=ATOL)
    np.testing.assert_allclose(invert(X), np.linalg.inv(X), atol=ATOL)


@given(transforms(), transforms())
def test_invert_of_a_product_reverses_it(X_AB: FloatArray, X_BC: FloatArray) -> None:
    np.testing.assert_allclose(invert(X_AB @ X_BC), invert(X_BC) @ invert(X_AB), atol=ATOL)


@given(points, unit_quats())
def test_from_pos_quat_matches_make(p: FloatArray, q: FloatArray) -> None:
    R = Rotation.from_quat(q, scalar_first=True).as_matrix()
    np.testing.assert_allclose(from_pos_quat(p, q), make(R, p), atol=ATOL)


# --- apply ----------------------------------------------------------------------------------


@given(transforms(), points)
def test_apply_one_point_is_the_homogeneous_product(X_AB: FloatArray, p_B: FloatArray) -> None:
    p_A = apply(X_AB, p_B)
    assert p_A.shape == (3,)
    np.testing.assert_allclose(p_A, (X_AB @ np.append(p_B, 1.0))[:3], atol=ATOL)


@given(transforms(), point_clouds)
def test_apply_many_points_is_row_by_row(X_AB: FloatArray, P_B: FloatArray) -> None:
    P_A = apply(X_AB, P_B)
    assert P_A.shape == P_B.shape
    for p_A, p_B in zip(P_A, P_B, strict=True):
        np.testing.assert_allclose(p_A, apply(X_AB, p_B), atol=ATOL)


@given(transforms(), transforms(), points)
def test_apply_composes(X_AB: FloatArray, X_BC: FloatArray, p_C: FloatArray) -> None:
    np.testing.assert_allclose(apply(X_AB @ X_BC, p_C), apply(X_AB, apply(X_BC, p_C)), atol=ATOL)


# --- rotz / rotation_about_line -------------------------------------------------------------


@given(angle)
def test_rotz_is_a_rotation_about_z(theta: float) -> None:
    np.testing.assert_allclose(
        rotz(theta), make(axis_angle_to_matrix([0.0, 0.0, 1.0], theta)), atol=ATOL
    )


@given(unit_vectors(), points, angle, st.floats(-2.0, 2.0))
def test_rotation_about_line_fixes_points_on_the_line(
    u: FloatArray, c: FloatArray, theta: float, s: float
) -> None:
    X = rotation_about_line(u, c, theta)
    p_on_line = c + s * u
    np.testing.assert_allclose(apply(X, p_on_line), p_on_line, atol=ATOL)


@given(unit_vectors(), points, angle)
def test_rotation_about_line_is_conjugated_rotz(u: FloatArray, c: FloatArray, theta: float) -> None:
    """s1 Sec. II.C: T_WF' = T_WR T(z_R, theta) T_WR^-1 T_WF."""
    X_WR = make(orthonormal_basis(u), c)
    expected = X_WR @ rotz(theta) @ invert(X_WR)
    np.testing.assert_allclose(rotation_about_line(u, c, theta), expected, atol=ATOL)


@given(unit_vectors(), points, angle, points)
def test_rotation_about_line_keeps_distance_to_the_line(
    u: FloatArray, c: FloatArray, theta: float, p: FloatArray
) -> None:
    def distance(x: FloatArray) -> float:
        d = x - c
        return float(np.linalg.norm(d - np.dot(d, u) * u))

    p2 = apply(rotation_about_line(u, c, theta), p)
    assert distance(p2) == pytest.approx(distance(p), abs=ATOL)
    assert np.dot(p2 - c, u) == pytest.approx(np.dot(p - c, u), abs=ATOL)


@given(unit_vectors(), points, angle, angle)
def test_rotations_about_one_line_add(u: FloatArray, c: FloatArray, a: float, b: float) -> None:
    np.testing.assert_allclose(
        rotation_about_line(u, c, a) @ rotation_about_line(u, c, b),
        rotation_about_line(u, c, a + b),
        atol=ATOL,
    )


def test_rotation_about_line_rejects_a_zero_axis() -> None:
    with pytest.raises(ConfigError):
        rotation_about_line([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 1.0)


# --- SE(2) ----------------------------------------------------------------------------------


@given(position, position, angle, position, position, angle)
def test_se2_composition(xa: float, ya: float, ta: float, xb: float, yb: float, tb: float) -> None:
    A, B = se2(xa, ya, ta), se2(xb, yb, tb)
    c, s = math.cos(ta), math.sin(ta)
    expected = se2(xa + c * xb - s * yb, ya + s * xb + c * yb, ta + tb)
    np.testing.assert_allclose(A @ B, expected, atol=ATOL)


@given(position, position, angle)
def test_se2_inverse_and_structure(x: float, y: float, theta: float) -> None:
    X = se2(x, y, theta)
    R = X[:2, :2]
    np.testing.assert_allclose(R.T @ R, np.eye(2), atol=ATOL)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=ATOL)
    np.testing.assert_array_equal(X[2], [0.0, 0.0, 1.0])
    np.testing.assert_allclose(X @ se2(0, 0, -theta) @ se2(-x, -y, 0), np.eye(3), atol=ATOL)


@given(position, position, angle)
def test_se2_is_the_planar_part_of_se3(x: float, y: float, theta: float) -> None:
    X3 = make(p=[x, y, 0.0]) @ rotz(theta)
    X2 = se2(x, y, theta)
    np.testing.assert_allclose(X3[:2, :2], X2[:2, :2], atol=ATOL)
    np.testing.assert_allclose(X3[:2, 3], X2[:2, 2], atol=ATOL)
