"""read_fingertips on either fingertip sensor: a force dome and a taxel dome seeing the same
normal contact give the same contact point, normal and force in the palm frame; with shear
the taxel dome gives the force dome's friction-tilted contact too."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from inhand.control.fingertips import (
    _near_capsules,
    _point_segment_distance,
    _segment_distance,
    hand_contact_taxels,
    read_fingertips,
)
from inhand.control.interface import Observation
from inhand.kinematics.chain import forward_kinematics, link_pose_floats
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


def _touching_index_pose() -> np.ndarray:
    """The pregrasp pose with the index abducted until its dome presses 0.5 mm into the
    middle finger's (their centres 2 r - 0.5 mm apart)."""
    from scipy.optimize import brentq

    index, middle = HAND.finger("index"), HAND.finger("middle")

    def gap(a: float) -> float:
        q = Q.copy()
        q[index.joint_indices[0]] = a
        c_i = forward_kinematics(index.chain, q[list(index.joint_indices)])
        c_m = forward_kinematics(middle.chain, q[list(middle.joint_indices)])
        d = (c_i[:3, :3] @ index.tip_center_L + c_i[:3, 3]) - (
            c_m[:3, :3] @ middle.tip_center_L + c_m[:3, 3]
        )
        return float(np.linalg.norm(d)) - (2 * index.tip_radius - 0.0005)

    q = Q.copy()
    q[index.joint_indices[0]] = brentq(gap, index.lower[0], 0.0)
    return q


def _two_patch_image(
    r: float, toward_hand_L: np.ndarray, toward_object_L: np.ndarray
) -> TactileImage:
    """A 3 x 7 dome image: a 3 x 3 patch about each direction (columns 0-2 and 4-6), every taxel
    of the hand's patch pressed (0.5 N each), only the centre of the object's (3 N)."""
    p = np.zeros((3, 7, 3))
    for col0, d in ((0, toward_hand_L), (4, toward_object_L)):
        a = np.cross(d, [0.0, 0.0, 1.0])
        a /= np.linalg.norm(a)
        b = np.cross(d, a)
        for i in range(3):
            for j in range(3):
                v = d + 0.15 * (i - 1) * a + 0.15 * (j - 1) * b
                p[i, col0 + j] = r * v / np.linalg.norm(v)
    p[:, 3] = r * toward_object_L  # the gap column, unloaded
    f = np.zeros((3, 7))
    f[:, 0:3] = 0.5
    f[1, 5] = 3.0
    return TactileImage(t=0.0, force_n=f, pitch_m=0.003, taxel_p_P=p, taxel_n_P=p / r)


def test_a_dome_pressed_by_another_finger_leaves_that_load_out() -> None:
    """The index dome touching the middle finger carries two loads: the hand's (a larger
    region) and the object's. The taxels within the margin of the middle finger's distal
    capsule are the hand's: the contact is the object's patch, and the hand's load is
    reported apart; with the check off, the larger region (the finger) wins."""
    q = _touching_index_pose()
    index, middle = HAND.finger("index"), HAND.finger("middle")
    X_i = forward_kinematics(index.chain, q[list(index.joint_indices)])
    X_m = forward_kinematics(middle.chain, q[list(middle.joint_indices)])
    c_i = X_i[:3, :3] @ index.tip_center_L + X_i[:3, 3]
    c_m = X_m[:3, :3] @ middle.tip_center_L + X_m[:3, 3]
    to_hand_L = X_i[:3, :3].T @ (c_m - c_i) / np.linalg.norm(c_m - c_i)
    to_object_L = X_i[:3, :3].T @ np.array([0.0, 0.0, -1.0])  # down, away from the middle
    obs = Observation(
        t=0.0, joints=JointState(t=0.0, q=q), q_command=q,
        readings={index.sensor: _two_patch_image(index.tip_radius, to_hand_L, to_object_L)},
    )  # fmt: skip
    tip = read_fingertips(HAND, obs, min_force_n=0.3)["index"]
    assert tip.contact.valid
    assert tip.contact.force_n == pytest.approx(3.0)
    np.testing.assert_allclose(tip.contact.normal_L, to_object_L, atol=1e-9)
    assert tip.hand_contact_n == pytest.approx(4.5)
    fooled = read_fingertips(HAND, obs, min_force_n=0.3, hand_contact_margin_m=None)["index"]
    assert fooled.contact.force_n == pytest.approx(4.5)
    assert fooled.hand_contact_n == 0.0
    assert float(fooled.contact.normal_L @ to_hand_L) > 0.95
    # apart (the pregrasp pose) nothing is the hand's: the larger region is taken as it is
    apart = read_fingertips(
        HAND, dataclasses.replace(obs, joints=JointState(t=0.0, q=Q), q_command=Q),
        min_force_n=0.3,
    )["index"]  # fmt: skip
    assert apart.hand_contact_n == 0.0
    assert apart.contact.force_n == pytest.approx(4.5)


def test_the_hand_capsule_covers_the_distal_link_not_only_the_dome() -> None:
    """A point beside the middle finger's distal link (half way from its last axis to its dome
    centre) within the margin counts; one just beyond it does not; and a dome with no other
    finger within reach is not searched at all."""
    middle = HAND.finger("middle")
    R, o = link_pose_floats(middle.chain, Q[list(middle.joint_indices)])
    R_m, o_m = np.reshape(R, (3, 3)), np.array(o)
    capsule = (o_m, o_m + R_m @ middle.tip_center_L, middle.tip_radius)
    mid = o_m + R_m @ (0.5 * middle.tip_center_L)
    side = R_m @ np.array([0.0, 1.0, 0.0])  # perpendicular to the capsule's axis (L's z)
    points = np.array([mid + (middle.tip_radius + d) * side for d in (0.0015, 0.0025)])
    np.testing.assert_array_equal(_near_capsules(points, [capsule], 0.002), [True, False])
    index = HAND.finger("index")
    poses = [link_pose_floats(f.chain, Q[list(f.joint_indices)]) for f in HAND.fingers]
    image = _image(index.tip_radius, 4.0)
    assert hand_contact_taxels(HAND, index, poses, image, 0.002) is None  # pregrasp: apart


def test_the_reach_test_in_floats_is_the_array_distance() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        p, a, b = rng.normal(size=(3, 3)) * 0.05
        b = a if rng.random() < 0.1 else b  # a degenerate segment too
        ref = float(_segment_distance(p, a, b))
        assert _point_segment_distance(p.tolist(), a.tolist(), b.tolist()) == pytest.approx(
            ref, abs=1e-15
        )
