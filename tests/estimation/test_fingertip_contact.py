"""Fingertip contact from a 3-axis force (exact for normal forces, invalid below threshold) and
from a taxel dome's image (blob force, centroid projected radially onto the dome; with a shear
channel the total force, and the point from its direction or the centroid)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from inhand.errors import ConfigError
from inhand.estimation.fingertip_contact import (
    estimate_fingertip_contact,
    estimate_fingertip_contact_tactile,
)
from inhand.sensors.readings import Force3, TactileImage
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


# -- taxel domes ------------------------------------------------------------------------------

R_DOME = 0.012


_K = np.radians(85.0)  # polar angle per unit grid radius


def _grid(n: int) -> tuple[np.ndarray, np.ndarray]:
    u, v = np.meshgrid(np.linspace(-1.0, 1.0, n), np.linspace(-1.0, 1.0, n))
    return np.hypot(u, v), np.arctan2(v, u)


def _dome_layout(n: int, radius: float = R_DOME) -> np.ndarray:
    """Taxel positions on a sphere about +z, (n, n, 3): polar angle 85 deg x the grid radius
    (85 deg at the edge midpoints; the corners lie beyond the equator, unused)."""
    rho, phi = _grid(n)
    theta = _K * rho
    return radius * np.stack(
        [np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1
    )


def _taxel_area(n: int) -> np.ndarray:
    """Solid angle of each taxel of :func:`_dome_layout` up to a constant: sin(theta) dtheta dphi
    = sin(K rho) K / rho du dv."""
    rho, _ = _grid(n)
    return np.where(rho > 1e-12, np.sin(_K * rho) * _K / np.maximum(rho, 1e-12), _K * _K)


def _dome_image(f: np.ndarray, p_P: np.ndarray, **kw: object) -> TactileImage:
    n_P = p_P / np.linalg.norm(p_P, axis=-1, keepdims=True)
    return TactileImage(
        t=0.1, force_n=f, pitch_m=0.004, frame="tip", taxel_p_P=p_P, taxel_n_P=n_P, **kw
    )  # type: ignore[arg-type]


def test_tactile_single_taxel_gives_its_point_normal_and_force() -> None:
    p_P = _dome_layout(9)
    f = np.zeros((9, 9))
    f[2, 6] = 4.0
    X_LP = make(axis_angle_to_matrix([1.0, -0.5, 0.2], 0.7), C_L)
    c = estimate_fingertip_contact_tactile(
        _dome_image(f, p_P), center_L=C_L, radius=R_DOME, X_LP=X_LP, threshold_n=0.01
    )
    n_true = X_LP[:3, :3] @ (p_P[2, 6] / R_DOME)
    assert c.valid and c.force_n == pytest.approx(4.0)
    np.testing.assert_allclose(c.normal_L, n_true, atol=1e-12)
    np.testing.assert_allclose(c.p_L, C_L + R_DOME * n_true, atol=1e-12)
    np.testing.assert_allclose(c.force_L, -4.0 * n_true, atol=1e-12)


def test_tactile_ignored_taxels_leave_their_load_and_shear_out() -> None:
    """Two regions: the larger is masked as not the object's, so the blob is the other, its
    force and shear alone; a mask of another shape or dtype is a ConfigError naming it."""
    p_P = _dome_layout(9)
    f, shear = np.zeros((9, 9)), np.zeros((9, 9, 3))
    f[1:4, 1:4] = 1.0  # the larger region (9 taxels, 9 N)
    shear[1:4, 1:4] = (0.3, 0.0, 0.0)
    f[7, 7], shear[7, 7] = 2.0, (0.0, 0.0, 0.0)
    image = _dome_image(f, p_P, shear_P=shear)
    kw = {"center_L": C_L, "radius": R_DOME, "X_LP": make(p=C_L), "threshold_n": 0.01}
    ignore = np.zeros((9, 9), dtype=bool)
    ignore[0:5, 0:5] = True
    c = estimate_fingertip_contact_tactile(image, **kw, ignore=ignore)  # type: ignore[arg-type]
    assert c.valid and c.force_n == pytest.approx(2.0)
    np.testing.assert_allclose(c.normal_L, p_P[7, 7] / R_DOME, atol=1e-12)
    whole = estimate_fingertip_contact_tactile(image, **kw)  # type: ignore[arg-type]
    assert whole.force_n > 9.0  # unmasked: the larger region with its shear
    for bad in (np.zeros((9, 8), dtype=bool), np.zeros((9, 9))):
        with pytest.raises(ConfigError, match="ignore must be a boolean mask"):
            estimate_fingertip_contact_tactile(image, **kw, ignore=bad)  # type: ignore[arg-type]


def test_tactile_centroid_is_projected_radially_onto_the_dome() -> None:
    """Two taxels, forces 3 and 1: the point is the normalised weighted mean, on the dome."""
    p_P = _dome_layout(9)
    f = np.zeros((9, 9))
    f[4, 4], f[4, 5] = 3.0, 1.0
    c = estimate_fingertip_contact_tactile(
        _dome_image(f, p_P), center_L=C_L, radius=R_DOME, X_LP=make(p=C_L), threshold_n=0.01
    )
    mean = (3.0 * p_P[4, 4] + 1.0 * p_P[4, 5]) / 4.0
    assert np.linalg.norm(mean) < R_DOME  # the plain centroid lies inside the dome
    n_true = mean / np.linalg.norm(mean)
    np.testing.assert_allclose(c.normal_L, n_true, atol=1e-12)
    assert np.linalg.norm(c.p_L - C_L) == pytest.approx(R_DOME, rel=1e-12)
    assert c.force_n == pytest.approx(4.0)
    # a tactile array sees no shear: the force is along the normal only
    np.testing.assert_allclose(np.cross(c.force_L, c.normal_L), 0.0, atol=1e-12)


@given(st.floats(0.0, np.radians(60.0)), st.floats(-np.pi, np.pi), st.floats(0.5, 20.0))
def test_tactile_symmetric_footprint_is_found_within_a_fraction_of_a_taxel(
    theta: float, phi: float, total: float
) -> None:
    """A footprint symmetric about the true contact direction (Hertz-like pressure, each taxel
    reporting pressure x its area): the point is within 0.1 mm (taxels 1.8 mm apart), the force
    is the image sum."""
    p_P = _dome_layout(21)
    n0 = np.array([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)])
    gap = R_DOME * np.arccos(np.clip(p_P @ n0 / R_DOME, -1.0, 1.0))  # along the surface, m
    pressure = np.clip(1.0 - (gap / 0.004) ** 2, 0.0, None) ** 1.5  # footprint radius 4 mm
    load = pressure * _taxel_area(21)
    f = total * load / load.sum()
    c = estimate_fingertip_contact_tactile(
        _dome_image(f, p_P), center_L=C_L, radius=R_DOME, X_LP=make(p=C_L), threshold_n=0.0
    )
    assert c.valid
    assert c.force_n == pytest.approx(total, rel=1e-9)
    assert np.linalg.norm(c.p_L - (C_L + R_DOME * n0)) < 1e-4


def test_tactile_keeps_the_largest_region_and_its_force_only() -> None:
    p_P = _dome_layout(9)
    f = np.zeros((9, 9))
    f[3:6, 3:6] = 0.5  # 9 taxels around the pole: 4.5 N
    f[0, 0] = 2.0  # one spurious taxel at the rim
    c = estimate_fingertip_contact_tactile(
        _dome_image(f, p_P), center_L=C_L, radius=R_DOME, X_LP=make(p=C_L), threshold_n=0.01
    )
    assert c.force_n == pytest.approx(4.5)
    np.testing.assert_allclose(c.normal_L, [0.0, 0.0, 1.0], atol=1e-12)


def test_tactile_no_contact_is_invalid_never_nan() -> None:
    p_P = _dome_layout(9)
    kw = {"center_L": C_L, "radius": R_DOME, "X_LP": make(p=C_L), "threshold_n": 0.01}
    weak = np.zeros((9, 9))
    weak[4, 4] = 0.2  # below min_force_n = 0.3 N
    empty = np.zeros((9, 9))
    nan = np.full((9, 9), np.nan)
    strong = np.zeros((9, 9))
    strong[4, 4] = 5.0
    for image in (
        _dome_image(weak, p_P),
        _dome_image(empty, p_P),
        _dome_image(nan, p_P),
        _dome_image(strong, p_P, valid=False),
    ):
        c = estimate_fingertip_contact_tactile(image, **kw)  # type: ignore[arg-type]
        assert not c.valid
        np.testing.assert_array_equal(c.p_L, C_L)
        np.testing.assert_array_equal(c.normal_L, np.zeros(3))
        for a in (c.p_L, c.normal_L, c.force_L):
            assert np.all(np.isfinite(a))
    weak_c = estimate_fingertip_contact_tactile(_dome_image(weak, p_P), **kw)  # type: ignore[arg-type]
    assert weak_c.force_n == pytest.approx(0.2)
    low = estimate_fingertip_contact_tactile(_dome_image(weak, p_P), **kw, min_force_n=0.1)  # type: ignore[arg-type]
    assert low.valid


def test_tactile_bad_arguments_raise() -> None:
    p_P = _dome_layout(5)
    f = np.ones((5, 5))
    image = _dome_image(f, p_P)
    with pytest.raises(ConfigError, match=r"radius.*0\.0"):
        estimate_fingertip_contact_tactile(image, center_L=C_L, radius=0.0, threshold_n=0.01)
    with pytest.raises(ConfigError, match="X_LP"):
        estimate_fingertip_contact_tactile(
            image, center_L=C_L, radius=R_DOME, X_LP=np.eye(3), threshold_n=0.01
        )
    with pytest.raises(ConfigError, match="threshold_n"):
        estimate_fingertip_contact_tactile(image, center_L=C_L, radius=R_DOME, threshold_n=-1.0)
    flat = TactileImage(t=0.0, force_n=f, pitch_m=0.005, frame="pad")
    with pytest.raises(ConfigError, match=r"'pad'.*taxel_p_P"):
        estimate_fingertip_contact_tactile(flat, center_L=C_L, radius=R_DOME, threshold_n=0.01)


# -- taxel domes with shear (a three-axis skin) ------------------------------------------------


def _sheared(n: int = 9) -> tuple[TactileImage, np.ndarray, np.ndarray]:
    """A two-taxel contact (3 N + 1 N) with 1.2 N of friction shared 3:1, plus a spurious
    rim taxel carrying its own shear; returns the image, the contact's normal part's direction
    (the projected centroid) and its friction, in P."""
    p_P = _dome_layout(n)
    f = np.zeros((n, n))
    s = np.zeros((n, n, 3))
    f[4, 4], f[4, 5] = 3.0, 1.0
    friction = np.array([0.0, 1.2, 0.0])
    s[4, 4], s[4, 5] = 0.75 * friction, 0.25 * friction
    f[0, 0], s[0, 0] = 0.5, [0.4, 0.0, 0.0]  # another region: ignored
    mean = (3.0 * p_P[4, 4] + 1.0 * p_P[4, 5]) / 4.0
    return _dome_image(f, p_P, shear_P=s), mean / np.linalg.norm(mean), friction


def test_tactile_with_shear_gives_the_3axis_estimate_of_normal_plus_shear() -> None:
    image, n_P, friction = _sheared()
    R_LP = axis_angle_to_matrix([0.3, 1.0, -0.2], 0.9)
    X_LP = make(R_LP, C_L)
    f_L = R_LP @ (-4.0 * n_P + friction)  # the total force on the tip
    c = estimate_fingertip_contact_tactile(
        image, center_L=C_L, radius=R_DOME, X_LP=X_LP, threshold_n=0.01
    )
    ref = estimate_fingertip_contact(Force3(t=0.0, force_S=f_L), center_L=C_L, radius=R_DOME)
    assert c.valid
    assert c.force_n == pytest.approx(np.hypot(4.0, 1.2), rel=1e-12)  # friction included
    for a, b in ((c.force_L, ref.force_L), (c.p_L, ref.p_L), (c.normal_L, ref.normal_L)):
        np.testing.assert_allclose(a, b, atol=1e-12)
    # tilted off the blob by the friction angle, as the force sensor's estimate is
    tilt = np.degrees(np.arccos(c.normal_L @ (R_LP @ n_P)))
    assert tilt == pytest.approx(np.degrees(np.arctan2(1.2, 4.0)), abs=1e-9)
    # the surface normal stays the blob's: the contact geometry, which friction does not tilt
    np.testing.assert_allclose(c.surface_normal_L, R_LP @ n_P, atol=1e-12)
    assert not ref.surface_normal_L.any()  # a three-axis force sensor cannot tell it


def test_tactile_centroid_option_keeps_the_blob_point_with_the_total_force() -> None:
    image, n_P, friction = _sheared()
    c = estimate_fingertip_contact_tactile(
        image, center_L=C_L, radius=R_DOME, X_LP=make(p=C_L), threshold_n=0.01, point="centroid"
    )
    np.testing.assert_allclose(c.normal_L, n_P, atol=1e-12)
    np.testing.assert_allclose(c.surface_normal_L, n_P, atol=1e-12)
    np.testing.assert_allclose(c.p_L, C_L + R_DOME * n_P, atol=1e-12)
    np.testing.assert_allclose(c.force_L, -4.0 * n_P + friction, atol=1e-12)
    assert c.force_n == pytest.approx(np.hypot(4.0, 1.2), rel=1e-12)
    with pytest.raises(ConfigError, match="'force' or 'centroid'"):
        estimate_fingertip_contact_tactile(
            image,
            center_L=C_L,
            radius=R_DOME,
            threshold_n=0.01,
            point="peak",  # type: ignore[arg-type]
        )


def test_tactile_image_without_shear_is_the_pressure_estimate_in_either_mode() -> None:
    image, n_P, _ = _sheared()
    plain = replace(image, shear_P=None)
    kw = {"center_L": C_L, "radius": R_DOME, "X_LP": make(p=C_L), "threshold_n": 0.01}
    for point in ("force", "centroid"):
        c = estimate_fingertip_contact_tactile(plain, **kw, point=point)  # type: ignore[arg-type]
        assert c.valid and c.force_n == pytest.approx(4.0)
        np.testing.assert_allclose(c.normal_L, n_P, atol=1e-12)
        np.testing.assert_allclose(c.force_L, -4.0 * n_P, atol=1e-12)
    bad = np.array(image.shear_P)
    bad[4, 4, 1] = np.inf
    c = estimate_fingertip_contact_tactile(replace(image, shear_P=bad), **kw)  # type: ignore[arg-type]
    assert not c.valid and np.all(np.isfinite(c.force_L))
