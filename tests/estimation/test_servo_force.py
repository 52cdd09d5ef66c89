"""Fingertip force from servo torques through the finger Jacobian, on synthetic torques."""

from __future__ import annotations

import numpy as np
import pytest

from inhand.errors import ConfigError, SensorError
from inhand.estimation.servo_force import estimate_servo_tip_force, estimate_servo_tip_forces
from inhand.kinematics.chain import forward_kinematics, point_jacobian
from inhand.models.registry import get_hand
from inhand.sensors.readings import JointEffort, JointState

ROBOT = get_hand("allegro")
HAND = ROBOT.kinematics()


def _posture(rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(HAND.lower + 0.15, HAND.upper - 0.15)


def test_a_tip_force_is_recovered_exactly_from_tau_equal_minus_j_transpose_f() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = _posture(rng)
        for f in HAND.fingers:
            qf = q[list(f.joint_indices)]
            J = point_jacobian(f.chain, qf, f.tip_center_L)
            force = rng.normal(0.0, 2.0, 3)
            tau_0 = rng.normal(0.0, 0.05, 4)  # a no-contact bias (gravity, offsets)
            est = estimate_servo_tip_force(f, qf, tau_0 - J.T @ force, tau_0)
            np.testing.assert_allclose(est.f_W, force, atol=1e-9)
            np.testing.assert_allclose(est.push_W, -force, atol=1e-9)
            assert est.residual_nm < 1e-12 and est.valid
            assert est.sigma_min_m == pytest.approx(np.linalg.svd(J)[1][-1])


def test_a_torque_no_tip_force_explains_is_the_residual_not_a_force() -> None:
    f = HAND.finger("ring")
    q = np.array([0.1, 0.6, 0.7, 0.5])
    J = point_jacobian(f.chain, q, f.tip_center_L)
    null = np.linalg.svd(J)[2][-1]  # J null = 0: a torque pattern with no tip force
    est = estimate_servo_tip_force(f, q, 0.02 * null)
    assert np.linalg.norm(est.f_W) < 1e-9
    assert est.residual_nm == pytest.approx(0.02)


def test_friction_is_exact_with_the_contact_direction_and_missed_by_the_centre_jacobian() -> None:
    """A force at the dome's surface point r u (u: centre to contact): its moment about the
    centre is r u x f, which the centre Jacobian cannot see; J at the contact point can."""
    f = HAND.finger("thumb")
    q = np.array([1.0, 0.5, 0.6, 0.5])
    R_WL = forward_kinematics(f.chain, q)[:3, :3]
    u = R_WL @ np.array([1.0, 0.0, 0.3])
    u /= np.linalg.norm(u)
    p_contact_L = f.tip_center_L + f.tip_radius * R_WL.T @ u
    normal = -1.5 * u  # the object pushes the tip inwards ...
    friction = 0.8 * np.cross(u, [0.0, 0.0, 1.0])  # ... and along the surface
    force = normal + friction
    tau = -point_jacobian(f.chain, q, p_contact_L).T @ force
    exact = estimate_servo_tip_force(f, q, tau, contact_dir_W=3.0 * u)
    np.testing.assert_allclose(exact.f_W, force, atol=1e-9)
    centre = estimate_servo_tip_force(f, q, tau)
    assert np.linalg.norm(centre.f_W - force) > 0.05  # the friction moment, 12 mm x 0.8 N
    pure_normal = -point_jacobian(f.chain, q, p_contact_L).T @ normal
    np.testing.assert_allclose(estimate_servo_tip_force(f, q, pure_normal).f_W, normal, atol=1e-9)


def test_readings_give_every_finger_and_invalid_readings_give_invalid_estimates() -> None:
    rng = np.random.default_rng(1)
    q = _posture(rng)
    forces = {f.name: rng.normal(0.0, 1.0, 3) for f in HAND.fingers}
    tau = np.zeros(HAND.n_joints)
    for f in HAND.fingers:
        idx = list(f.joint_indices)
        tau[idx] = -point_jacobian(f.chain, q[idx], f.tip_center_L).T @ forces[f.name]
    names = HAND.joint_names
    joints = JointState(t=1.0, q=q, names=names)
    out = estimate_servo_tip_forces(HAND, joints, JointEffort(t=0.99, tau=tau, names=names))
    assert set(out) == set(HAND.finger_names)
    for name, est in out.items():
        np.testing.assert_allclose(est.f_W, forces[name], atol=1e-9)
        assert est.t == 0.99
    stale = JointEffort(t=0.0, valid=False, tau=np.zeros(HAND.n_joints), names=names)
    assert not any(e.valid for e in estimate_servo_tip_forces(HAND, joints, stale).values())
    with pytest.raises(SensorError, match="needs"):
        estimate_servo_tip_forces(HAND, joints, JointEffort(t=0.0, tau=tau, names=names[::-1]))
    with pytest.raises(ConfigError, match="tau"):
        estimate_servo_tip_force(HAND.finger("index"), q[:4], np.zeros(3))
    with pytest.raises(ConfigError, match="contact_dir_W"):
        estimate_servo_tip_force(HAND.finger("index"), q[:4], np.zeros(4), contact_dir_W=[0, 0, 0])
