"""Property tests for inhand.spatial.rotations (hypothesis)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from inhand.errors import ConfigError
from inhand.spatial.rotations import (
    axis_angle_to_matrix,
    matrix_to_quat,
    normalize_axis,
    orthonormal_basis,
    quat_to_matrix,
    rotation_angle,
    skew,
    so3_exp,
    so3_log,
    swing_twist,
)

FloatArray = NDArray[np.float64]

MAX_ANGLE = math.pi - 1e-3  # keep away from the pi ambiguity of the rotation vector
ATOL = 1e-9

coord = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
vec3 = st.tuples(coord, coord, coord).map(lambda t: np.array(t, dtype=float))
angle = st.floats(-MAX_ANGLE, MAX_ANGLE, allow_nan=False, allow_infinity=False)
magnitude = st.floats(0.0, MAX_ANGLE, allow_nan=False, allow_infinity=False)


@st.composite
def unit_vectors(draw: st.DrawFn) -> FloatArray:
    """A unit 3-vector, drawn from the cube and normalised (never near zero)."""
    v = draw(vec3)
    n = float(np.linalg.norm(v))
    assume(n > 0.1)
    return v / n


@st.composite
def rotation_vectors(draw: st.DrawFn) -> FloatArray:
    """A rotation vector with angle in [0, pi - 1e-3] rad."""
    return draw(unit_vectors()) * draw(magnitude)


@st.composite
def rotations(draw: st.DrawFn) -> FloatArray:
    """A rotation matrix of any angle (from a unit quaternion)."""
    q = np.array(draw(st.tuples(coord, coord, coord, coord)), dtype=float)
    n = float(np.linalg.norm(q))
    assume(n > 0.1)
    return np.asarray(Rotation.from_quat(q / n, scalar_first=True).as_matrix(), dtype=float)


@st.composite
def unit_quats(draw: st.DrawFn) -> FloatArray:
    """A unit wxyz quaternion with w >= 0."""
    q = np.array(draw(st.tuples(coord, coord, coord, coord)), dtype=float)
    n = float(np.linalg.norm(q))
    assume(n > 0.1)
    q /= n
    return q if q[0] >= 0 else -q


def assert_rotation(R: FloatArray) -> None:
    assert R.shape == (3, 3)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=ATOL)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=ATOL)


# --- skew, exp, log -------------------------------------------------------------------------


@given(vec3, vec3)
def test_skew_is_the_cross_product(v: FloatArray, w: FloatArray) -> None:
    np.testing.assert_allclose(skew(v) @ w, np.cross(v, w), atol=1e-15)
    np.testing.assert_allclose(skew(v).T, -skew(v))


@given(rotation_vectors())
def test_exp_is_orthonormal_with_det_one(omega: FloatArray) -> None:
    assert_rotation(so3_exp(omega))


@given(rotation_vectors())
def test_log_inverts_exp(omega: FloatArray) -> None:
    np.testing.assert_allclose(so3_log(so3_exp(omega)), omega, atol=ATOL)


@given(rotations())
def test_exp_inverts_log(R: FloatArray) -> None:
    np.testing.assert_allclose(so3_exp(so3_log(R)), R, atol=ATOL)


@given(rotation_vectors())
def test_exp_agrees_with_scipy(omega: FloatArray) -> None:
    np.testing.assert_allclose(so3_exp(omega), Rotation.from_rotvec(omega).as_matrix(), atol=ATOL)


@given(st.floats(-1e-7, 1e-7), unit_vectors())
def test_exp_of_tiny_vectors_is_accurate(scale: float, u: FloatArray) -> None:
    omega = scale * u
    R = so3_exp(omega)
    assert_rotation(R)
    np.testing.assert_allclose(R, Rotation.from_rotvec(omega).as_matrix(), atol=1e-15)


def test_exp_of_zero_is_identity() -> None:
    np.testing.assert_array_equal(so3_exp(np.zeros(3)), np.eye(3))
    np.testing.assert_allclose(so3_log(np.eye(3)), np.zeros(3), atol=0)


# --- axis-angle, rotation angle -------------------------------------------------------------


@given(vec3, angle)
def test_axis_angle_agrees_with_scipy_rotvec(axis: FloatArray, theta: float) -> None:
    assume(np.linalg.norm(axis) > 1e-3)
    u = axis / np.linalg.norm(axis)
    expected = Rotation.from_rotvec(u * theta).as_matrix()
    np.testing.assert_allclose(axis_angle_to_matrix(axis, theta), expected, atol=ATOL)


@given(unit_vectors(), angle)
def test_axis_angle_fixes_its_axis(u: FloatArray, theta: float) -> None:
    np.testing.assert_allclose(axis_angle_to_matrix(u, theta) @ u, u, atol=ATOL)


def test_axis_angle_right_hand_rule() -> None:
    R = axis_angle_to_matrix([0.0, 0.0, 2.0], math.pi / 2)
    np.testing.assert_allclose(R @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)


@given(unit_vectors(), magnitude)
def test_rotation_angle_recovers_the_angle(u: FloatArray, theta: float) -> None:
    assert rotation_angle(axis_angle_to_matrix(u, theta)) == pytest.approx(theta, abs=ATOL)


# --- quaternions (wxyz) ---------------------------------------------------------------------


@given(unit_quats())
def test_quat_matrix_round_trip(q: FloatArray) -> None:
    R = quat_to_matrix(q)
    assert_rotation(R)
    q2 = matrix_to_quat(R)
    assert q2[0] >= 0.0
    assert np.linalg.norm(q2) == pytest.approx(1.0, abs=ATOL)
    # q and -q are the same rotation; with w == 0 either sign may come back.
    assert min(np.linalg.norm(q2 - q), np.linalg.norm(q2 + q)) < 1e-9
    np.testing.assert_allclose(quat_to_matrix(q2), R, atol=ATOL)


@given(rotations())
def test_matrix_quat_round_trip(R: FloatArray) -> None:
    np.testing.assert_allclose(quat_to_matrix(matrix_to_quat(R)), R, atol=ATOL)


@given(unit_quats())
def test_quat_to_matrix_agrees_with_mujoco(q: FloatArray) -> None:
    res = np.zeros(9)
    mujoco.mju_quat2Mat(res, q)
    np.testing.assert_allclose(quat_to_matrix(q), res.reshape(3, 3), atol=ATOL)


def test_quat_order_is_wxyz() -> None:
    c = math.cos(math.pi / 4)
    q = np.array([c, 0.0, 0.0, c])  # +90 deg about z, scalar first
    R_expected = axis_angle_to_matrix([0, 0, 1], math.pi / 2)
    np.testing.assert_allclose(quat_to_matrix(q), R_expected, atol=1e-15)
    np.testing.assert_allclose(matrix_to_quat(np.eye(3)), [1.0, 0.0, 0.0, 0.0])


@given(unit_quats(), st.floats(0.1, 10.0))
def test_quat_to_matrix_normalises(q: FloatArray, scale: float) -> None:
    np.testing.assert_allclose(quat_to_matrix(scale * q), quat_to_matrix(q), atol=ATOL)


# --- orthonormal basis ({R} frame) ----------------------------------------------------------


@given(vec3)
def test_orthonormal_basis_is_right_handed_with_z_third(z: FloatArray) -> None:
    assume(np.linalg.norm(z) > 1e-3)
    R = orthonormal_basis(z)
    assert_rotation(R)
    np.testing.assert_allclose(R[:, 2], z / np.linalg.norm(z), atol=ATOL)
    np.testing.assert_allclose(np.cross(R[:, 0], R[:, 1]), R[:, 2], atol=ATOL)


@pytest.mark.parametrize("z", [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, -1], [1, 1, 1]])
def test_orthonormal_basis_on_special_axes(z: list[float]) -> None:
    R = orthonormal_basis(z)
    assert_rotation(R)
    np.testing.assert_allclose(R[:, 2], np.asarray(z) / np.linalg.norm(z), atol=ATOL)


# --- swing-twist ----------------------------------------------------------------------------


@given(unit_vectors(), vec3, angle, magnitude)
def test_swing_twist_recovers_both_angles(
    u: FloatArray, w: FloatArray, twist: float, swing: float
) -> None:
    a = np.cross(u, w)  # a swing axis perpendicular to u
    assume(np.linalg.norm(a) > 0.1)
    R = axis_angle_to_matrix(a, swing) @ axis_angle_to_matrix(u, twist)
    got_twist, got_swing = swing_twist(R, u)
    assert got_twist == pytest.approx(twist, abs=1e-8)
    assert got_swing == pytest.approx(swing, abs=1e-8)


@given(unit_vectors(), angle)
def test_twist_of_a_rotation_about_the_axis_is_its_angle(u: FloatArray, theta: float) -> None:
    got_twist, got_swing = swing_twist(axis_angle_to_matrix(u, theta), u)
    assert got_twist == pytest.approx(theta, abs=ATOL)
    assert got_swing == pytest.approx(0.0, abs=ATOL)


@given(unit_vectors(), angle, st.floats(0.1, 10.0))
def test_swing_twist_accepts_an_unnormalised_axis(u: FloatArray, theta: float, s: float) -> None:
    twist, _ = swing_twist(axis_angle_to_matrix(u, theta), s * u)
    assert twist == pytest.approx(theta, abs=ATOL)


@given(unit_vectors(), angle)
def test_twist_about_the_reversed_axis_flips_sign(u: FloatArray, theta: float) -> None:
    twist, _ = swing_twist(axis_angle_to_matrix(u, theta), -u)
    assert twist == pytest.approx(-theta, abs=ATOL)


@given(rotations(), unit_vectors())
def test_swing_twist_reconstructs_any_rotation(R: FloatArray, u: FloatArray) -> None:
    twist, swing = swing_twist(R, u)
    assert -math.pi < twist <= math.pi
    assert 0.0 <= swing <= math.pi
    R_swing = R @ axis_angle_to_matrix(u, twist).T
    assert rotation_angle(R_swing) == pytest.approx(swing, abs=1e-8)
    if swing < MAX_ANGLE:
        # The swing part has no component about u.
        assert abs(float(np.dot(so3_log(R_swing), u))) < 1e-7


def test_swing_twist_of_a_half_turn_swing() -> None:
    twist, swing = swing_twist(axis_angle_to_matrix([1, 0, 0], math.pi), [0, 0, 1])
    assert twist == pytest.approx(0.0, abs=ATOL)
    assert swing == pytest.approx(math.pi, abs=ATOL)


# --- normalize_axis -------------------------------------------------------------------------


@given(vec3)
def test_normalize_axis_returns_a_unit_vector(v: FloatArray) -> None:
    assume(np.linalg.norm(v) > 1e-6)
    u = normalize_axis(v)
    assert u.shape == (3,)
    assert np.linalg.norm(u) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(u * np.linalg.norm(v), v, atol=1e-12)


@pytest.mark.parametrize(
    ("bad", "shown"),
    [
        ([0.0, 0.0, 0.0], "0.0, 0.0, 0.0"),
        ([float("nan"), 0.0, 1.0], "nan"),
        ([float("inf"), 0.0, 1.0], "inf"),
        ([1.0, 0.0], "1.0, 0.0"),
        ([1.0, 0.0, 0.0, 0.0], "1.0, 0.0, 0.0, 0.0"),
        ([], "[]"),
    ],
)
def test_normalize_axis_rejects_bad_axes_naming_them(bad: list[float], shown: str) -> None:
    with pytest.raises(ConfigError) as excinfo:
        normalize_axis(bad, name="rotation_axis")
    message = str(excinfo.value)
    assert "rotation_axis" in message
    assert shown in message


@pytest.mark.parametrize("bad", ["x", None, [[1.0, 0.0], [1.0]], [1.0, "y", 0.0]])
def test_normalize_axis_rejects_non_numeric_input_with_config_error(bad: object) -> None:
    with pytest.raises(ConfigError, match="axis"):
        normalize_axis(bad)  # type: ignore[arg-type]


def test_callers_see_the_bad_axis_name() -> None:
    with pytest.raises(ConfigError, match="z_axis"):
        orthonormal_basis([0.0, 0.0, 0.0])


@given(unit_vectors(), unit_vectors(), st.floats(math.radians(150), MAX_ANGLE))
def test_swing_twist_agrees_with_the_quaternion_form_on_both_sides_of_its_fast_path(
    a: FloatArray, u: FloatArray, theta: float
) -> None:
    """Near 168 deg swing_twist switches from reading R directly to its quaternion."""
    R = axis_angle_to_matrix(a, theta)
    w, *v = Rotation.from_rotvec(a * theta).as_quat(scalar_first=True)
    expected = 2.0 * math.atan2(float(np.dot(v, u)), w)  # w = cos(theta / 2) > 0
    assert swing_twist(R, u)[0] == pytest.approx(expected, abs=1e-9)
