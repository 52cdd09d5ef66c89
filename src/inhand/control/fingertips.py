"""Fingertip contacts in the palm frame from the fingertip force readings and the encoders.

Shared by the hand controllers (they do not import each other).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inhand.control.interface import Observation
from inhand.estimation.fingertip_contact import FingertipContact, estimate_fingertip_contact
from inhand.kinematics.chain import forward_kinematics
from inhand.kinematics.hand import FingerKinematics, HandKinematics
from inhand.sensors.readings import Force3
from inhand.spatial.transforms import make

__all__ = ["FingertipState", "finger_q", "read_fingertips"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class FingertipState:
    """One fingertip at one tick, in the palm frame {W}.

    Attributes:
        contact: the contact estimate in the distal link frame L.
        X_WL: measured pose of the distal link (encoders + FK), 4x4.
        p_W: estimated contact point in {W}, m (tip centre when no contact).
        normal_W: outward fingertip normal at the contact in {W} (the s1 z_c axis).
    """

    contact: FingertipContact
    X_WL: FloatArray
    p_W: FloatArray
    normal_W: FloatArray


def finger_q(finger: FingerKinematics, q: FloatArray) -> FloatArray:
    """The finger's joints out of the hand's joint vector."""
    return np.asarray(q, dtype=float)[list(finger.joint_indices)]


def read_fingertips(
    hand: HandKinematics, observation: Observation, *, min_force_n: float
) -> dict[str, FingertipState]:
    """Contact point, normal and force of every finger from its force reading and the encoders."""
    q = observation.joints.q
    out: dict[str, FingertipState] = {}
    for finger in hand.fingers:
        reading = observation.readings.get(finger.sensor)
        X_WL = forward_kinematics(finger.chain, finger_q(finger, q))
        if not isinstance(reading, Force3):
            reading = Force3(t=observation.t, valid=False, force_S=np.zeros(3))
        X_LS = make(p=finger.tip_center_L)
        contact = estimate_fingertip_contact(
            reading,
            center_L=finger.tip_center_L,
            radius=finger.tip_radius,
            X_LS=X_LS,
            min_force_n=min_force_n,
        )
        R = X_WL[:3, :3]
        p_L = contact.p_L if contact.valid else finger.tip_center_L
        out[finger.name] = FingertipState(
            contact=contact,
            X_WL=X_WL,
            p_W=R @ p_L + X_WL[:3, 3],
            normal_W=R @ contact.normal_L if contact.valid else np.zeros(3),
        )
    return out
