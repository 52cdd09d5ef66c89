"""Grasp keeping shared by the hand controllers: the s1 force law, balanced targets, centroid hold.

Every tick, each fingertip i whose sensor reports contact moves its commanded point along its
push axis z_i by the s1 force law (Sec. II.B with the functions of Sec. III; s1 numbers no
equations):

    e_i = f_i - f_d,i                                           (force error, f_i = |f| sensed)
    delta_i = +lambda_i |e_i| if e_i <= 0,  -lambda_i |e_i| if e_i > 0
    p_f,i* = p_f,i + delta_i z_i                                (s1: z_i = z_c of {C})

with p_f,i the commanded point carried over between ticks (:func:`force_law.push_distance`).
Which axis stands in for z_c is the controller's choice (the approach direction while grasping,
the carried contact normal while rotating); the law is the same. Beyond s1:

- |delta_i| <= ``max_push_m`` per tick.
- lambda_i = loop_gain / k_i with k_i the fingertip's stiffness along z_i
  (:func:`force_law.force_gain`), or the fixed ``lambda_m_per_n``.
- The targets f_d,i are balanced over the touching fingers' contact normals n_i (the measured
  ones while grasping, the push axes while rotating; :func:`force_balance.balanced_forces`):
  f = (I + w G)^-1 f_d 1, G_ij = n_i . n_j, clipped to [f_min, f_max], so that the resultant
  sum_i f_i n_i is small; without balancing every finger has f_d (s1).
- Centroid hold: once every finger touches, every commanded point also moves by
  a = -g (c - c_ref), with c the centroid of the measured dome centres, c_ref the controller's
  reference for it and g = ``centroid_gain`` in [0, 1): force control alone leaves the object's
  position unregulated.

So p_f,i* = p_f,i + delta_i z_i + a. The functions here are pure; the controllers keep the
commanded points and the centroid reference.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields
from inhand.control.fingertips import FingertipState, finger_q
from inhand.control.force_balance import balanced_forces
from inhand.control.force_law import force_gain, push_distance
from inhand.errors import ConfigError
from inhand.kinematics.hand import HandKinematics

__all__ = [
    "ForceKeepingConfig",
    "GraspKeepingStep",
    "centroid_hold",
    "force_targets",
    "keep_grasp",
    "tip_centroid",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class ForceKeepingConfig:
    """Parameters of the grasp keeping (see the module docstring).

    Attributes:
        f_desired_n: the nominal force f_d per fingertip, N (s1 Sec. III: 5 N).
        lambda_m_per_n: the fixed force-law gain lambda, m/N per tick (s1 Sec. III: 0.001; this
            hand's servo and contact stiffness need 0.0001). Used when ``loop_gain`` is None.
        loop_gain: when set, lambda = loop_gain / k per finger and tick, k the fingertip's
            stiffness along the push axis, N/m (dimensionless loop gain); None: fixed lambda.
        max_push_m: bound on |delta| per tick, m.
        balance_forces: per-finger targets from :func:`balanced_forces` instead of f_d for all.
        f_min_n: lowest balanced target, N.
        f_max_n: highest balanced target, N.
        centroid_gain: g, the fraction per tick by which every commanded fingertip moves back
            against the drift of the measured fingertip centroid, in [0, 1) (0: off).
    """

    f_desired_n: float = 5.0
    lambda_m_per_n: float = 0.0001
    loop_gain: float | None = 0.05
    max_push_m: float = 0.001
    balance_forces: bool = True
    f_min_n: float = 2.5
    f_max_n: float = 8.0
    centroid_gain: float = 0.05

    def __post_init__(self) -> None:
        name = type(self).__name__
        check_fields(
            self,
            positive=("f_desired_n", "lambda_m_per_n", "max_push_m", "f_min_n", "f_max_n",
                      "loop_gain"),
        )  # fmt: skip
        if not self.f_min_n <= self.f_desired_n <= self.f_max_n:
            raise ConfigError(
                f"{name}: need f_min_n <= f_desired_n <= f_max_n, got {self.f_min_n}, "
                f"{self.f_desired_n}, {self.f_max_n}"
            )
        if not 0 <= self.centroid_gain < 1:
            raise ConfigError(f"{name}: centroid_gain must be in [0, 1), got {self.centroid_gain}")


@dataclass(frozen=True)
class GraspKeepingStep:
    """One tick of grasp keeping: p_f,i* = p_f,i + delta_i z_i + a for each touching finger i.

    Attributes:
        targets_n: force target f_d,i of every touching finger, N.
        push_m: delta_i of every touching finger, m (along the push axis z_i it was given).
        anchor_W: a, the centroid hold's move of every touching finger, {W}, m (zero when off).
    """

    targets_n: Mapping[str, float]
    push_m: Mapping[str, float]
    anchor_W: FloatArray


def force_targets(
    config: ForceKeepingConfig, normals_W: Mapping[str, FloatArray]
) -> dict[str, float]:
    """f_d,i for the touching fingers given by their contact normals (any one frame).

    Balanced (:func:`balanced_forces`) when ``balance_forces`` is on and at least two fingers
    touch; f_d for each otherwise (s1 Sec. III).
    """
    names = list(normals_W)
    if not config.balance_forces or len(names) < 2:
        return dict.fromkeys(names, config.f_desired_n)
    normals = np.array([normals_W[n] for n in names])
    f = balanced_forces(normals, config.f_desired_n, config.f_min_n, config.f_max_n)
    return dict(zip(names, f.tolist(), strict=True))


def tip_centroid(hand: HandKinematics, tips: Mapping[str, FingertipState]) -> FloatArray:
    """c: centroid of the measured fingertip-dome centres of every finger, {W}, m."""
    sx = sy = sz = 0.0  # plain floats: this runs on every tick
    for f in hand.fingers:
        (r0, r1, r2, ox), (r3, r4, r5, oy), (r6, r7, r8, oz), _ = tips[f.name].X_WL.tolist()
        x, y, z = f.tip_center_L.tolist()
        sx += r0 * x + r1 * y + r2 * z + ox
        sy += r3 * x + r4 * y + r5 * z + oy
        sz += r6 * x + r7 * y + r8 * z + oz
    k = len(hand.fingers)
    return np.array([sx / k, sy / k, sz / k])


def centroid_hold(centroid_W: FloatArray, reference_W: FloatArray, gain: float) -> FloatArray:
    """a = -g (c - c_ref): the common move of every commanded fingertip, {W}, m."""
    cx, cy, cz = np.asarray(centroid_W, dtype=float).tolist()  # floats: this runs every tick
    rx, ry, rz = np.asarray(reference_W, dtype=float).tolist()
    return np.array([-gain * (cx - rx), -gain * (cy - ry), -gain * (cz - rz)])


def keep_grasp(
    config: ForceKeepingConfig,
    hand: HandKinematics,
    q_command: FloatArray,
    tips: Mapping[str, FingertipState],
    push_W: Mapping[str, FloatArray],
    *,
    normals_W: Mapping[str, FloatArray] | None = None,
    centroid_ref_W: FloatArray | None = None,
) -> GraspKeepingStep:
    """Targets f_d,i, pushes delta_i and the centroid hold a of the touching fingers.

    Args:
        config: the grasp keeping parameters.
        hand: the hand's kinematic model (fingertip stiffness, dome centres).
        q_command: the hand's commanded joints, rad (the stiffness is taken there).
        tips: this tick's fingertip states, every finger.
        push_W: unit push axis z_i of (at least) every touching finger, {W}.
        normals_W: contact normals the targets are balanced over, per touching finger
            (default: the push axes).
        centroid_ref_W: c_ref, m; None: no centroid hold this tick. The hold also needs every
            finger touching and ``centroid_gain`` > 0.
    """
    touching = [f for f in hand.fingers if tips[f.name].contact.valid]
    normals = push_W if normals_W is None else normals_W
    targets = force_targets(config, {f.name: normals[f.name] for f in touching})
    anchor = np.zeros(3)
    if (
        config.centroid_gain > 0
        and centroid_ref_W is not None
        and len(touching) == len(hand.fingers)
    ):
        anchor = centroid_hold(tip_centroid(hand, tips), centroid_ref_W, config.centroid_gain)
    push_m = {}
    for f in touching:
        lam = force_gain(hand, f, finger_q(f, q_command), push_W[f.name], config.lambda_m_per_n,
                         config.loop_gain)  # fmt: skip
        f_n = tips[f.name].contact.force_n
        push_m[f.name] = push_distance(f_n, targets[f.name], lam, config.max_push_m)
    return GraspKeepingStep(targets_n=targets, push_m=push_m, anchor_W=anchor)
