"""Fingertip force from the servos' torques through the finger Jacobian (no touch sensor).

What a LEAP hand has instead of tactile sensing (s3 assumes none): each joint servo's torque
tau (its present current, :class:`~inhand.sensors.readings.JointEffort`). In static equilibrium
a finger whose tip is pushed by the force f (the environment's force on the fingertip) holds
with tau = tau_0 - J^T f, J the translational Jacobian of the tip (3 x dof) and tau_0 the torque
the servos need at the same posture without contact (gravity, cable and spring offsets: the
no-contact bias, measured by the caller at that posture; zero on a gravity-compensated hand).
The least-squares force is

    f = -pinv(J^T) (tau - tau_0) = -U S^-1 V^T (tau - tau_0),   J = U S V^T,

and the finger pushes on what it touches with -f (s3's f_ci). J is taken at the tip centre
(``tip_center_L``): on a spherical tip, a contact's normal force passes through the centre, so
only the friction force's moment about the centre (radius x |f_t|) is missed. A 4-joint finger
has one more torque than the force has components: the part of tau - tau_0 outside J's row
space, which no tip force explains, is reported as the residual (a contact elsewhere on the
finger, a joint at its limit, friction or noise). A direction with a small singular value of J
(the finger stretched out) is poorly observed: the torque noise divides by it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError, SensorError
from inhand.kinematics.chain import forward_kinematics, point_jacobian
from inhand.kinematics.hand import FingerKinematics, HandKinematics
from inhand.sensors.readings import JointEffort, JointState

__all__ = ["ServoTipForce", "estimate_servo_tip_force", "estimate_servo_tip_forces"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class ServoTipForce:
    """One finger's fingertip force from its servo torques.

    Attributes:
        f_W: force the environment exerts on the fingertip, N, in the palm frame {W} (the sign
            of a fingertip force sensor's reading and of Truth); the finger pushes with -f_W.
        residual_nm: norm of the torque no tip force explains, N m.
        sigma_min_m: smallest singular value of the tip Jacobian, m/rad: a torque error e
            gives a force error up to e / sigma_min along its direction.
        valid: False when the readings were invalid (the force is then zero).
        t: time of the torque reading, s.
    """

    f_W: FloatArray
    residual_nm: float
    sigma_min_m: float
    valid: bool = True
    t: float = 0.0

    @property
    def push_W(self) -> FloatArray:
        """The force the fingertip applies to what it touches, N, in {W}: -f_W."""
        return -self.f_W


def estimate_servo_tip_force(
    finger: FingerKinematics,
    q: ArrayLike,
    tau: ArrayLike,
    tau_0: ArrayLike | None = None,
    *,
    contact_dir_W: ArrayLike | None = None,
    t: float = 0.0,
) -> ServoTipForce:
    """The fingertip force f = -pinv(J^T)(tau - tau_0) of one finger (module docstring).

    Args:
        finger: the finger's kinematics.
        q: its joint angles, rad, shape (dof,).
        tau: its servo torques, N m, shape (dof,).
        tau_0: the no-contact torques at the same posture, N m; None: zero.
        contact_dir_W: where on the tip the contact is, when the caller knows it (a planned
            contact normal): the direction from the tip centre to the contact point, in {W};
            J is then taken at that point of the dome, which also accounts for friction's
            moment. None: J at the tip centre.
        t: time stamp to carry, s.
    """
    dof = finger.chain.dof
    q_, tau_ = _finite(q, dof, "q"), _finite(tau, dof, "tau")
    if tau_0 is not None:
        tau_ = tau_ - _finite(tau_0, dof, "tau_0")
    p_L = np.asarray(finger.tip_center_L, dtype=float)
    if contact_dir_W is not None:
        u = _finite(contact_dir_W, 3, "contact_dir_W")
        norm = float(np.linalg.norm(u))
        if norm == 0.0:
            raise ConfigError("contact_dir_W must be a non-zero direction")
        R_WL = forward_kinematics(finger.chain, q_)[:3, :3]
        p_L = p_L + finger.tip_radius * (R_WL.T @ u) / norm
    J = point_jacobian(finger.chain, q_, p_L)  # (3, dof)
    U, S, Vt = np.linalg.svd(J, full_matrices=False)  # J = U diag(S) Vt, Vt (3, dof)
    a = Vt @ tau_  # tau's coordinates in J's row space
    f_W = -(U @ (a / S))
    residual = float(np.linalg.norm(tau_ - Vt.T @ a))
    return ServoTipForce(f_W=f_W, residual_nm=residual, sigma_min_m=float(S[-1]), t=t)


def estimate_servo_tip_forces(
    hand: HandKinematics,
    joints: JointState,
    effort: JointEffort,
    tau_0: ArrayLike | None = None,
) -> dict[str, ServoTipForce]:
    """Every finger's fingertip force from the encoder and servo-torque readings.

    Both readings must list the hand's joints in its joint-vector order (``hand.joint_names``);
    an invalid reading gives invalid estimates (zero force). ``tau_0`` is the no-contact bias
    in that order, N m.

    Raises:
        SensorError: readings whose joint names are not the hand's.
    """
    for what, names in (("joint state", joints.names), ("joint effort", effort.names)):
        if tuple(names) != tuple(hand.joint_names):
            raise SensorError(
                f"the {what} lists joints {tuple(names)}; the hand {hand.name} needs "
                f"{hand.joint_names}"
            )
    bias = None if tau_0 is None else _finite(tau_0, hand.n_joints, "tau_0")
    out = {}
    for f in hand.fingers:
        idx = list(f.joint_indices)
        if not (joints.valid and effort.valid):
            out[f.name] = ServoTipForce(
                f_W=np.zeros(3), residual_nm=0.0, sigma_min_m=math.nan, valid=False, t=effort.t
            )
            continue
        out[f.name] = estimate_servo_tip_force(
            f, joints.q[idx], effort.tau[idx], None if bias is None else bias[idx], t=effort.t
        )
    return out


def _finite(value: ArrayLike, n: int, name: str) -> FloatArray:
    a = np.asarray(value, dtype=float)
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} must be {n} finite numbers, got {value!r}")
    return a
