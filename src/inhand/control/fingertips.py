"""Fingertip contacts in the palm frame from the fingertip sensor readings and the encoders.

Each finger's reading (key ``finger.sensor``) is either a three-axis force (:class:`Force3`,
``estimate_fingertip_contact``) or a taxel dome's image (:class:`TactileImage`,
``estimate_fingertip_contact_tactile``, both in :mod:`inhand.estimation.fingertip_contact`),
so the controllers run unchanged on either sensor. A dome image with a shear channel (a
three-axis skin) gives the total force on the tip, friction included, as the force sensor does;
its contact point and normal come from that force's direction by default
(:data:`TACTILE_POINT`). Both sensor frames sit at the dome centre
``finger.tip_center_L`` with the distal link's orientation (the hand's kinematic model; the taxel
layout is the array's calibration data, carried in its image).

Shared by the hand controllers (they do not import each other).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inhand.control.interface import Observation
from inhand.estimation.fingertip_contact import (
    FingertipContact,
    TactilePoint,
    contact_from_force_floats,
    estimate_fingertip_contact,
    estimate_fingertip_contact_tactile,
)
from inhand.kinematics.chain import link_pose_floats
from inhand.kinematics.float_chain import transform_point
from inhand.kinematics.hand import FingerKinematics, HandKinematics
from inhand.sensors.readings import Force3, TactileImage
from inhand.spatial.transforms import make

__all__ = [
    "HAND_CONTACT_MARGIN_M",
    "TACTILE_GROW_THRESHOLD_N",
    "TACTILE_POINT",
    "TACTILE_THRESHOLD_N",
    "FingertipState",
    "finger_q",
    "hand_contact_taxels",
    "read_fingertips",
    "set_finger_q",
    "surface_normals_W",
]

FloatArray = NDArray[np.float64]

TACTILE_THRESHOLD_N = 0.01
"""Per-taxel blob threshold for taxel-dome readings, N (5x the arrays' 2 mN noise std)."""

TACTILE_GROW_THRESHOLD_N = 0.004
"""The blob's low (hysteresis) threshold, N: the region above :data:`TACTILE_THRESHOLD_N` is
grown to the connected taxels above it (2x the noise std, under the arrays' 5 mN reporting
threshold: every reported taxel of the contact; the threshold alone dropped 2-4 % of the force
in the s1 grasp, docs/sensing.md)."""

TACTILE_POINT: TactilePoint = "force"
"""Where a shear-sensing dome's contact point and normal come from: the total force's direction,
as from the three-axis force sensor the s1 controller was tuned with (docs/sensing.md,
"Tactile fingertips on the s1 experiment", has the measurements behind the choice)."""


HAND_CONTACT_MARGIN_M = 0.002
"""A taxel within this distance of another finger's distal link (:func:`hand_contact_taxels`)
carries that finger's load, not the object's, m. Set before any run and not tuned: above the
deepest the index pressed into the middle finger in s1's z case (1.6 mm, docs/sensing.md), so
every loaded taxel of such a contact counts."""


@dataclass(frozen=True)
class FingertipState:
    """One fingertip at one tick, in the palm frame {W}.

    Attributes:
        contact: the contact estimate in the distal link frame L.
        X_WL: measured pose of the distal link (encoders + FK), 4x4.
        p_W: estimated contact point in {W}, m (tip centre when no contact).
        normal_W: outward fingertip normal at the contact in {W} (the s1 z_c axis).
        hand_contact_n: normal force on the taxels the hand's own links press (another
            finger's distal link, :func:`hand_contact_taxels`), N, left out of ``contact``;
            0 for a three-axis force sensor, which senses only the sum.
    """

    contact: FingertipContact
    X_WL: FloatArray
    p_W: FloatArray
    normal_W: FloatArray
    hand_contact_n: float = 0.0


def _finite3(a: FloatArray) -> tuple[float, float, float] | None:
    """The three values of a finite 3-vector, None for any other shape or a non-finite one."""
    if isinstance(a, np.ndarray) and a.shape == (3,) and a.dtype == np.float64:
        x = a.tolist()  # the per-tick case: a reading's own float array
    else:
        x = np.asarray(a, dtype=float).reshape(-1).tolist()
    if len(x) != 3 or not math.isfinite(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]):
        return None
    return x[0], x[1], x[2]


def _pose(R: tuple[float, ...], o: tuple[float, float, float]) -> FloatArray:
    return np.array(
        [[R[0], R[1], R[2], o[0]], [R[3], R[4], R[5], o[1]], [R[6], R[7], R[8], o[2]],
         [0.0, 0.0, 0.0, 1.0]]
    )  # fmt: skip


def _force_tip(
    finger: FingerKinematics,
    R: tuple[float, ...],
    o: tuple[float, float, float],
    f_S: tuple[float, float, float],
    valid: bool,
    min_force_n: float,
) -> FingertipState:
    """A finite three-axis reading's fingertip state in floats (the per-tick path).

    The sensor frame is L moved to the dome centre, so f_L = f_S; the estimate is
    :func:`~inhand.estimation.fingertip_contact.estimate_fingertip_contact`'s (a test holds
    them equal), without re-validating the hand's geometry every tick.
    """
    ok, magnitude, (x, y, z), (nx, ny, nz) = contact_from_force_floats(
        f_S, valid, finger.tip_center_L.tolist(), finger.tip_radius, min_force_n
    )
    p_W = np.array(
        [R[0] * x + R[1] * y + R[2] * z + o[0], R[3] * x + R[4] * y + R[5] * z + o[1],
         R[6] * x + R[7] * y + R[8] * z + o[2]]
    )  # fmt: skip
    if ok:
        normal_W = np.array(
            [R[0] * nx + R[1] * ny + R[2] * nz, R[3] * nx + R[4] * ny + R[5] * nz,
             R[6] * nx + R[7] * ny + R[8] * nz]
        )  # fmt: skip
        contact = FingertipContact(
            True, magnitude, np.array([x, y, z]), np.array([nx, ny, nz]), np.array(f_S)
        )
    else:
        normal_W = np.zeros(3)
        contact = FingertipContact(
            False, magnitude, finger.tip_center_L.copy(), np.zeros(3), np.array(f_S)
        )
    return FingertipState(contact=contact, X_WL=_pose(R, o), p_W=p_W, normal_W=normal_W)


def finger_q(finger: FingerKinematics, q: FloatArray) -> FloatArray:
    """The finger's joints out of the hand's joint vector."""
    span = _span(finger.joint_indices)
    if span is not None:  # contiguous: a slice, no index array
        return np.array(q[span], dtype=float)
    return np.asarray(q, dtype=float)[list(finger.joint_indices)]


def set_finger_q(finger: FingerKinematics, q: FloatArray, q_finger: FloatArray) -> None:
    """Write the finger's joints ``q_finger`` into the hand's joint vector ``q`` (in place)."""
    span = _span(finger.joint_indices)
    if span is not None:
        q[span] = q_finger
    else:
        q[list(finger.joint_indices)] = q_finger


@functools.cache
def _span(idx: tuple[int, ...]) -> slice | None:
    """The slice of a contiguous run of joint indices (None otherwise), found once per run."""
    if idx and idx == tuple(range(idx[0], idx[0] + len(idx))):
        return slice(idx[0], idx[0] + len(idx))
    return None


def read_fingertips(
    hand: HandKinematics,
    observation: Observation,
    *,
    min_force_n: float,
    tactile_threshold_n: float = TACTILE_THRESHOLD_N,
    tactile_point: TactilePoint = TACTILE_POINT,
    tactile_grow_threshold_n: float | None = TACTILE_GROW_THRESHOLD_N,
    hand_contact_margin_m: float | None = HAND_CONTACT_MARGIN_M,
) -> dict[str, FingertipState]:
    """Contact point, normal and force of every finger from its reading and the encoders.

    Args:
        hand: the hand's kinematic model.
        observation: readings (a :class:`Force3` or a :class:`TactileImage` per finger; any
            other or a missing one counts as no contact) and joint encoders.
        min_force_n: contact force below which a finger has no contact, N.
        tactile_threshold_n: per-taxel blob threshold for tactile images, N.
        tactile_point: with a shear channel, the contact point and normal from the force
            direction (``"force"``) or the blob centroid (``"centroid"``)
            (:func:`~inhand.estimation.fingertip_contact.estimate_fingertip_contact_tactile`).
        tactile_grow_threshold_n: the blob's low (hysteresis) threshold for tactile images, N;
            None: the blob is the region above ``tactile_threshold_n`` alone.
        hand_contact_margin_m: a tactile image's taxels within this distance of another
            finger's distal link are that finger's contact and left out of the object's
            (:func:`hand_contact_taxels`), m; None: every taxel is the object's.
    """
    q = observation.joints.q
    out: dict[str, FingertipState] = {}
    poses = [link_pose_floats(finger.chain, finger_q(finger, q)) for finger in hand.fingers]
    for finger, (R, o) in zip(hand.fingers, poses, strict=True):
        reading = observation.readings.get(finger.sensor)
        if isinstance(reading, Force3):
            f_S = _finite3(reading.force_S)
            if f_S is not None:
                out[finger.name] = _force_tip(finger, R, o, f_S, reading.valid, min_force_n)
                continue
        X_WL = _pose(R, o)
        hand_n = 0.0
        if isinstance(reading, TactileImage):
            ignore = None
            if hand_contact_margin_m is not None and reading.taxel_p_P is not None:
                ignore = hand_contact_taxels(hand, finger, poses, reading, hand_contact_margin_m)
                if ignore is not None:
                    hand_n = float(np.sum(reading.force_n, where=ignore))
            contact = estimate_fingertip_contact_tactile(
                reading,
                center_L=finger.tip_center_L,
                radius=finger.tip_radius,
                X_LP=make(p=finger.tip_center_L),
                threshold_n=tactile_threshold_n,
                min_force_n=min_force_n,
                point=tactile_point,
                grow_threshold_n=tactile_grow_threshold_n,
                ignore=ignore,
            )
        else:  # no reading, another kind, or a non-finite force: no contact
            contact = estimate_fingertip_contact(
                Force3(t=observation.t, valid=False, force_S=np.zeros(3)),
                center_L=finger.tip_center_L,
                radius=finger.tip_radius,
                X_LS=make(p=finger.tip_center_L),
                min_force_n=min_force_n,
            )
        R_WL = X_WL[:3, :3]
        p_L = contact.p_L if contact.valid else finger.tip_center_L
        out[finger.name] = FingertipState(
            contact=contact,
            X_WL=X_WL,
            p_W=R_WL @ p_L + X_WL[:3, 3],
            normal_W=R_WL @ contact.normal_L if contact.valid else np.zeros(3),
            hand_contact_n=hand_n,
        )
    return out


def hand_contact_taxels(
    hand: HandKinematics,
    finger: FingerKinematics,
    poses: list[tuple[tuple[float, ...], tuple[float, float, float]]],
    image: TactileImage,
    margin_m: float,
) -> NDArray[np.bool_] | None:
    """The taxels of ``finger``'s dome image that another finger's distal link presses.

    Each finger's distal link with its dome is taken as a capsule: the segment from its link
    frame L's origin (the last flexion axis) to the dome centre, of the dome's radius (the
    hand's kinematic model; on the Allegro it covers the link's own capsule and the dome). A
    taxel within ``margin_m`` of another finger's capsule carries that finger's load: the hand
    touching itself (in s1's z case the index fingertip runs into the middle finger), which a
    three-axis force sensor adds to the object's force and a taxel dome can leave out.

    Args:
        hand: the hand's kinematic model.
        finger: the finger whose image it is.
        poses: every finger's distal link pose (R_WL row-major, o_WL, m), in ``hand.fingers``'
            order.
        image: the finger's dome image, with its taxels' positions (in the dome frame, whose
            origin is ``finger.tip_center_L`` with L's axes).
        margin_m: distance from another capsule's surface below which a taxel counts, m.

    Returns:
        The mask of the image's grid, or None when no other capsule comes within reach of the
        dome (the usual tick: a distance test per finger, no per-taxel work).
    """
    R, o = next(p for f, p in zip(hand.fingers, poses, strict=True) if f is finger)
    c = transform_point(R, o, finger.tip_center_L.tolist())
    capsules = []
    for other, (R_g, o_g) in zip(hand.fingers, poses, strict=True):
        if other is finger:
            continue
        b = transform_point(R_g, o_g, other.tip_center_L.tolist())
        if _point_segment_distance(c, o_g, b) <= finger.tip_radius + other.tip_radius + margin_m:
            capsules.append((np.array(o_g), np.array(b), other.tip_radius))
    if not capsules:
        return None
    p_L = np.asarray(image.taxel_p_P, dtype=float) + finger.tip_center_L
    near = _near_capsules(p_L @ np.reshape(R, (3, 3)).T + np.array(o), capsules, margin_m)
    return near if near.any() else None


def _near_capsules(
    points_W: FloatArray, capsules: list[tuple[FloatArray, FloatArray, float]], margin_m: float
) -> NDArray[np.bool_]:
    """Which points (..., 3) lie within ``margin_m`` of a capsule (a, b, radius), m."""
    near = np.zeros(points_W.shape[:-1], dtype=bool)
    for a, b, radius in capsules:
        near |= _segment_distance(points_W, a, b) < radius + margin_m
    return near


def _point_segment_distance(p: Sequence[float], a: Sequence[float], b: Sequence[float]) -> float:
    """:func:`_segment_distance` of one point in floats (the per-tick reach test), m."""
    ab = [b[0] - a[0], b[1] - a[1], b[2] - a[2]]
    ap = [p[0] - a[0], p[1] - a[1], p[2] - a[2]]
    length2 = max(ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2], 1e-18)
    t = min(max((ap[0] * ab[0] + ap[1] * ab[1] + ap[2] * ab[2]) / length2, 0.0), 1.0)
    return math.dist(ap, [t * ab[0], t * ab[1], t * ab[2]])


def _segment_distance(points: FloatArray, a: FloatArray, b: FloatArray) -> Any:
    """Distance of each point (..., 3) to the segment from a to b, m."""
    ab = b - a
    t = np.clip((points - a) @ ab / max(float(ab @ ab), 1e-18), 0.0, 1.0)
    return np.linalg.norm(points - (a + t[..., None] * ab), axis=-1)


def surface_normals_W(tips: Mapping[str, FingertipState]) -> dict[str, FloatArray | None]:
    """Each finger's sensed surface normal in {W} (the taxel blob's, ``contact.
    surface_normal_L`` through the encoders); None where nothing senses one (no contact, or a
    three-axis force sensor)."""
    out: dict[str, FloatArray | None] = {}
    for name, tip in tips.items():
        n_L = tip.contact.surface_normal_L
        sensed = tip.contact.valid and bool(n_L.any())
        out[name] = tip.X_WL[:3, :3] @ n_L if sensed else None
    return out
