"""Serial kinematic chains of revolute joints as data, with forward kinematics and Jacobians.

A chain is structure only; functions take ``(chain, q)`` and keep no hidden state (as
Pinocchio's ``forward_kinematics(model, data, q)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inhand.errors import ConfigError
from inhand.kinematics.float_chain import (
    FloatChain,
    float_chain,
    jacobian_columns,
    transform_point,
)
from inhand.spatial.rotations import normalize_axis, skew

__all__ = [
    "RevoluteJoint",
    "SerialChain",
    "forward_kinematics",
    "holding_torques",
    "joint_frames",
    "link_pose_floats",
    "point_jacobian",
    "point_jacobian_floats",
]

FloatArray = NDArray[np.float64]
_EYE3 = np.eye(3)


@dataclass(frozen=True, kw_only=True)
class RevoluteJoint:
    """One revolute joint.

    Attributes:
        name: joint name (as in the MuJoCo model).
        X_PJ: 4x4 pose of the joint's frame J in its parent link frame P at q = 0.
        axis_J: unit rotation axis in J.
        lower: lower limit, rad.
        upper: upper limit, rad.
    """

    name: str
    X_PJ: FloatArray
    axis_J: FloatArray
    lower: float
    upper: float

    def __post_init__(self) -> None:
        if not self.lower < self.upper:
            raise ConfigError(f"joint {self.name}: lower limit {self.lower} >= upper {self.upper}")
        a = normalize_axis(self.axis_J, name=f"joint {self.name} axis")
        K = skew(a)
        object.__setattr__(self, "axis_J", a)
        object.__setattr__(self, "X_PJ", np.asarray(self.X_PJ, dtype=float))
        object.__setattr__(self, "_K", K)
        object.__setattr__(self, "_K2", K @ K)

    def rotation(self, q: float) -> FloatArray:
        """R_J(q) = I + sin q K + (1 - cos q) K^2 (Rodrigues, K = [axis]x precomputed)."""
        K, K2 = self._K, self._K2  # type: ignore[attr-defined]
        return np.asarray(_EYE3 + math.sin(q) * K + (1.0 - math.cos(q)) * K2)


@dataclass(frozen=True, kw_only=True)
class SerialChain:
    """A chain from a base frame B (e.g. the palm frame {W}) to the last link frame L.

    The link frame after joint i is J_i rotated by q_i about axis_J; the last link frame L is
    the last joint's frame rotated by its q (there is no fixed offset after the last joint: put
    tool points in L).

    Attributes:
        name: chain name (e.g. ``"index"``).
        joints: the joints from base to tip.
    """

    name: str
    joints: tuple[RevoluteJoint, ...]

    @property
    def dof(self) -> int:
        """Number of joints."""
        return len(self.joints)

    @property
    def lower(self) -> FloatArray:
        """Lower joint limits, rad, shape (dof,)."""
        return np.array([j.lower for j in self.joints])

    @property
    def upper(self) -> FloatArray:
        """Upper joint limits, rad, shape (dof,)."""
        return np.array([j.upper for j in self.joints])


def _check_q(chain: SerialChain, q: NDArray[np.float64]) -> FloatArray:
    q = np.asarray(q, dtype=float)
    if q.shape != (chain.dof,):
        raise ConfigError(f"chain {chain.name} has {chain.dof} joints, got q of shape {q.shape}")
    return q


def joint_frames(chain: SerialChain, q: NDArray[np.float64]) -> list[FloatArray]:
    """Poses X_BLi (4x4) of every link frame after its joint rotation, base to tip.

    The chain keeps its last result (a control tick asks several times for one finger at the
    same joints: its contact, its odometry, its force gain); callers always get copies.
    """
    q = _check_q(chain, q)
    key = q.tobytes()
    last = getattr(chain, "_last_frames", None)
    if last is not None and last[0] == key:
        return [X.copy() for X in last[1]]
    X = np.eye(4)
    frames = []
    for joint, qi in zip(chain.joints, q.tolist(), strict=True):
        T = joint.X_PJ.copy()
        T[:3, :3] = joint.X_PJ[:3, :3] @ joint.rotation(qi)
        X = X @ T
        frames.append(X)
    object.__setattr__(chain, "_last_frames", (key, [X.copy() for X in frames]))
    return frames


def _float_chain(chain: SerialChain) -> FloatChain:
    """The chain's constants as floats, made once per chain (the FK and Jacobian hot path)."""
    fc = getattr(chain, "_float_chain", None)
    if fc is None:
        fc = float_chain(chain, (0.0, 0.0, 0.0))
        object.__setattr__(chain, "_float_chain", fc)
    return fc


def _link_frame(chain: SerialChain, q: NDArray[np.float64]) -> Any:
    """:meth:`FloatChain.link_frame` at q, remembering the chain's last two answers (a tick
    asks for the same finger at its encoders and at its command several times)."""
    q = _check_q(chain, q)
    key = q.tobytes()
    recent = getattr(chain, "_recent_links", ())
    for k, frame in recent:
        if k == key:
            return frame
    frame = _float_chain(chain).link_frame(q.tolist())
    object.__setattr__(chain, "_recent_links", ((key, frame), *recent[:1]))
    return frame


def link_pose_floats(
    chain: SerialChain, q: NDArray[np.float64]
) -> tuple[tuple[float, ...], tuple[float, float, float]]:
    """X_BL as floats: (R_BL row-major, 9 values; o_BL, m), the hot-path form of
    :func:`forward_kinematics` (the same numbers)."""
    R, o, _, _ = _link_frame(chain, q)
    return R, o


def forward_kinematics(chain: SerialChain, q: NDArray[np.float64]) -> FloatArray:
    """X_BL: pose (4x4) of the last link frame L in the base frame B.

    Computed in plain floats (:meth:`FloatChain.link_frame`): equal to the product of the
    4x4 frames of :func:`joint_frames` to rounding (a test holds it), at a third of the cost.
    """
    if chain.dof == 0:
        return np.eye(4)
    R, o, _, _ = _link_frame(chain, q)
    return np.array(
        [
            [R[0], R[1], R[2], o[0]],
            [R[3], R[4], R[5], o[1]],
            [R[6], R[7], R[8], o[2]],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def point_jacobian_floats(
    chain: SerialChain, q: NDArray[np.float64], p_L: tuple[float, float, float]
) -> list[tuple[float, float, float]]:
    """:func:`point_jacobian` as its columns in floats (the same numbers), per joint."""
    R, o, axes, origins = _link_frame(chain, q)
    return jacobian_columns(axes, origins, transform_point(R, o, p_L))


def point_jacobian(
    chain: SerialChain, q: NDArray[np.float64], p_L: NDArray[np.float64]
) -> FloatArray:
    """Translational Jacobian (3, dof) of the point p_L fixed in the last link, expressed in B.

    v_B = J qdot, with column i = a_i x (p - o_i) for joint axis a_i through origin o_i (in
    plain floats, as :func:`forward_kinematics`).
    """
    R, o, axes, origins = _link_frame(chain, q)
    x, y, z = np.asarray(p_L, dtype=float).reshape(3).tolist()
    cols = jacobian_columns(axes, origins, transform_point(R, o, (x, y, z)))
    return np.array([[c[0] for c in cols], [c[1] for c in cols], [c[2] for c in cols]])


def holding_torques(
    chain: SerialChain,
    q: NDArray[np.float64],
    masses_kg: NDArray[np.float64],
    coms_L: NDArray[np.float64],
    g_B: NDArray[np.float64],
) -> FloatArray:
    """The joint torques that hold the chain still against gravity, N m, shape (dof,).

    tau_i = -a_i . sum_{k >= i} (c_k - o_i) x m_k g: link k of mass m_k with its centre of mass
    c_k (``coms_L[k]`` in its link frame), joint i's axis a_i through o_i, all in B. This is
    MuJoCo's ``qfrc_bias`` at zero velocity for the same chain.

    Args:
        chain: the chain.
        q: joint angles, rad, (dof,).
        masses_kg: each link's mass, kg, (dof,) (link i is the body moved by joint i).
        coms_L: each link's centre of mass in its own frame, m, (dof, 3).
        g_B: gravity in B, m/s^2, (3,).
    """
    q = _check_q(chain, q)
    links: list[tuple[Any, Any]] = []
    _, _, axes, _ = _float_chain(chain).link_frame(q.tolist(), links)
    gx, gy, gz = (float(v) for v in np.asarray(g_B, dtype=float))
    masses = np.asarray(masses_kg, dtype=float).tolist()
    coms = [(x, y, z) for x, y, z in np.asarray(coms_L, dtype=float).reshape(-1, 3).tolist()]
    tau = [0.0] * chain.dof
    # plain floats: numpy's cross on 3-vectors cost 0.7 ms per finger (half an s3 tick), and
    # the 4x4 frames another 0.1 ms
    mx = my = mz = 0.0  # sum over the links beyond joint i of c_k x w_k ...
    wx = wy = wz = 0.0  # ... and of their weights w_k
    for i in range(chain.dof - 1, -1, -1):
        R, o = links[i]
        cx, cy, cz = transform_point(R, o, coms[i])
        m = masses[i]
        ax_, ay_, az_ = m * gx, m * gy, m * gz
        mx += cy * az_ - cz * ay_
        my += cz * ax_ - cx * az_
        mz += cx * ay_ - cy * ax_
        wx, wy, wz = wx + ax_, wy + ay_, wz + az_
        a0, a1, a2 = axes[i]
        ox, oy, oz = o
        rx = mx - (oy * wz - oz * wy)
        ry = my - (oz * wx - ox * wz)
        rz = mz - (ox * wy - oy * wx)
        tau[i] = -(a0 * rx + a1 * ry + a2 * rz)
    return np.array(tau)
