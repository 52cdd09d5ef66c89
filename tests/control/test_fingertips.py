"""read_fingertips on either fingertip sensor: a force dome and a taxel dome seeing the same
normal contact give the same contact point, normal and force in the palm frame; with shear
the taxel dome gives the force dome's friction-tilted contact too."""

from __future__ import annotations

import numpy as np
import pytest

from inhand.control.fingertips import read_fingertips
from inhand.control.interface import Observation
from inhand.kinematics.chain import forward_kinematics
from inhand.models.hands.allegro import PREGRASP_POSE, allegro_kinematics
from inhand.sensors.readings import Force3, JointState, TactileImage, Wrench

HAND = allegro_kinematics()
Q = PREGRASP_POSE.copy()
N_P = np.array([0.6, 0.0, 0.8])  # outward contact normal in the sensor frame (= L's axes)


def _image(
    finger_radius: float,
    force_n: float,
    *,
    valid: bool = True,
    shear_P: np.ndarray | None = None,
) -> TactileImage:
    """A 3 x 3 dome patch around N_P; only the centre taxel (at N_P) is pressed (and, given
    ``shear_P``, carries that shear, N, in P)."""
    tangent_a = np.array([0.0, 1.0, 0.0])
    tangent_b = np.cross(N_P, tangent_a)
    p = np.zeros((3, 3, 3))
    for i in range(3):
        for j in range(3):
            d = N_P + 0.3 * (i - 1) * tangent_a + 0.3 * (j - 1) * tangent_b
            p[i, j] = finger_radius * d / np.linalg.norm(d)
    f = np.zeros((3, 3))
    f[1, 1] = force_n
    shear = None
    if shear_P is not None:
        shear = np.zeros((3, 3, 3))
        shear[1, 1] = shear_P
    return TactileImage(
        t=0.0,
        valid=valid,
        force_n=f,
        pitch_m=0.004,
        taxel_p_P=p,
        taxel_n_P=p / finger_radius,
        shear_P=shear,
    )


def _observation(readings: dict[str, object]) -> Observation:
    return Observation(
        t=0.0,
        joints=JointState(t=0.0, q=Q),
        q_command=Q,
        readings=readings,  # type: ignore[arg-type]
    )


def test_force_and_tactile_readings_give_the_same_contact() -> None:
    index, thumb = HAND.finger("index"), HAND.finger("thumb")
    readings = {
        index.sensor: Force3(t=0.0, force_S=-4.0 * N_P),
        thumb.sensor: _image(thumb.tip_radius, 4.0),
    }
    tips = read_fingertips(HAND, _observation(readings), min_force_n=0.3)
    for finger in (index, thumb):
        s = tips[finger.name]
        X_WL = forward_kinematics(finger.chain, Q[list(finger.joint_indices)])
        n_W = X_WL[:3, :3] @ N_P
        p_W = X_WL[:3, :3] @ (finger.tip_center_L + finger.tip_radius * N_P) + X_WL[:3, 3]
        assert s.contact.valid, finger.name
        assert s.contact.force_n == pytest.approx(4.0)
        np.testing.assert_allclose(s.normal_W, n_W, atol=1e-12)
        np.testing.assert_allclose(s.p_W, p_W, atol=1e-12)
        np.testing.assert_allclose(s.contact.force_L, -4.0 * N_P, atol=1e-12)
    # middle and ring have no reading: no contact, the point is the tip centre
    for name in ("middle", "ring"):
        assert not tips[name].contact.valid
        np.testing.assert_array_equal(tips[name].normal_W, np.zeros(3))


def test_weak_invalid_or_foreign_readings_are_no_contact() -> None:
    index, middle, ring = HAND.finger("index"), HAND.finger("middle"), HAND.finger("ring")
    readings = {
        index.sensor: _image(index.tip_radius, 0.2),  # below min_force_n
        middle.sensor: _image(middle.tip_radius, 5.0, valid=False),
        ring.sensor: Wrench(t=0.0, force_S=-5.0 * N_P, torque_S=np.zeros(3)),
    }
    tips = read_fingertips(HAND, _observation(readings), min_force_n=0.3)
    assert not any(tips[f].contact.valid for f in ("index", "middle", "ring", "thumb"))
    # a threshold above the only taxel's force leaves no blob either
    strong = {index.sensor: _image(index.tip_radius, 5.0)}
    tips = read_fingertips(HAND, _observation(strong), min_force_n=0.3, tactile_threshold_n=6.0)
    assert not tips["index"].contact.valid
    assert read_fingertips(HAND, _observation(strong), min_force_n=0.3)["index"].contact.valid


def test_a_shear_sensing_dome_gives_the_force_domes_friction_tilted_contact() -> None:
    index, thumb = HAND.finger("index"), HAND.finger("thumb")
    friction = np.array([0.0, 1.5, 0.0])  # tangential at N_P
    f_L = -4.0 * N_P + friction
    readings = {
        index.sensor: Force3(t=0.0, force_S=f_L),
        thumb.sensor: _image(thumb.tip_radius, 4.0, shear_P=friction),
    }
    tips = read_fingertips(HAND, _observation(readings), min_force_n=0.3)
    n_L = -f_L / np.linalg.norm(f_L)
    for finger in (index, thumb):
        s = tips[finger.name]
        X_WL = forward_kinematics(finger.chain, Q[list(finger.joint_indices)])
        p_W = X_WL[:3, :3] @ (finger.tip_center_L + finger.tip_radius * n_L) + X_WL[:3, 3]
        assert s.contact.force_n == pytest.approx(np.hypot(4.0, 1.5))
        np.testing.assert_allclose(s.contact.force_L, f_L, atol=1e-12)
        np.testing.assert_allclose(s.normal_W, X_WL[:3, :3] @ n_L, atol=1e-12)
        np.testing.assert_allclose(s.p_W, p_W, atol=1e-12)
    centroid = read_fingertips(
        HAND, _observation(readings), min_force_n=0.3, tactile_point="centroid"
    )["thumb"]
    np.testing.assert_allclose(centroid.contact.normal_L, N_P, atol=1e-12)
    np.testing.assert_allclose(centroid.contact.force_L, f_L, atol=1e-12)
