"""Per-tick differential pose IK of several tip chains, in plain numpy (no MuJoCo, no mink).

The "inverse hand kinematics module" of s2 (Sec. III-B, Fig. 6) that turns tip motions into
joint velocities, here for tip poses, on the robot's :class:`~inhand.kinematics.tip_chain.TipChain`
data: what a controller may hold. It plays the role of
:class:`~inhand.kinematics.pose_diff_ik.PoseDiffIk` (mink's QP on the robot's MuJoCo model) with
the same weights and limits, solved in closed form, each chain on its own joints:

    e = [p_BT* - p_BT, w log(R_BT* R_BT^T)]                 (the pose error, spatial, in B)
    J_w = diag(1, 1, 1, w, w, w) J                            (J: tip_jacobian, 6 x dof)
    dq = z + J_w^T (J_w J_w^T + lambda^2 I)^-1 (e - J_w z),  z = k_p (q_nom - q)

the damped least-squares step (dead-beat on the error) plus the posture pull z projected on
the Jacobian's (damped) null space. lambda rises from ``damping`` toward ``singular_damping``
as the smallest singular value of J_w falls below ``singularity_margin``. qdot = dq / dt is then
scaled down as a whole when a joint exceeds the speed cap (the tip keeps its direction) and
clipped joint by joint to mink's configuration-limit box: a joint moves toward its limit at
most limit_gain (distance to limit - margin) / dt, and a joint inside the margin band is sent
back (every bound within the speed cap).

Where the two differ: mink's error is the SE(3) log in T (its first step agrees in direction
to a cosine of 0.999 here); at the speed cap mink's QP reshapes the step inside the joint box,
this one slows it as a whole. The stacked kinematics and LAPACK calls keep a call near 140 us
for two 7-DOF arms (numpy's cost on arrays this small is per operation).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import lapack

from inhand.checks import check_fields
from inhand.errors import ConfigError, ModelError
from inhand.kinematics.tip_chain import TipChain
from inhand.kinematics.tip_chain_stack import TipChainStack, tip_jacobian
from inhand.spatial.rotations import so3_log

__all__ = ["ChainPoseIk", "ChainPoseIkConfig", "tip_jacobian"]

FloatArray = NDArray[np.float64]

_ROTATION_TOL = 1e-6
"""Largest entry of R^T R - I accepted in a target's 3 x 3 block."""
_EYE6 = np.eye(6)


@dataclass(frozen=True, kw_only=True)
class ChainPoseIkConfig:
    """Weights and limits of :class:`ChainPoseIk`.

    Attributes:
        orientation_weight: weight w of the orientation error beside the position error,
            m/rad (PoseDiffIk's orientation_cost / position_cost).
        damping: the damped least-squares lambda away from singularities, m/rad (the weighted
            Jacobian's unit), > 0.
        singularity_margin: smallest singular value of a chain's weighted Jacobian below which
            the damping rises, m/rad; 0 keeps it constant.
        singular_damping: the extra lambda reached at a zero singular value, m/rad: lambda^2 =
            damping^2 + singular_damping^2 (1 - (sigma / margin)^2)^2 for sigma < margin.
        joint_margin_rad: distance kept from each joint's limits, rad.
        limit_gain: fraction of the distance to (limit - margin) a joint may cover per call,
            in (0, 1] (mink's ConfigurationLimit gain).
        max_joint_speed_rad_s: the cap on every joint's speed, rad/s.
        posture_gain: fraction of the posture error q_nom - q the null-space pull closes per
            call, in [0, 1] (time constant dt / posture_gain).
    """

    orientation_weight: float = 0.5
    damping: float = 1e-4
    singularity_margin: float = 0.05
    singular_damping: float = 1e-2
    joint_margin_rad: float = 0.05
    limit_gain: float = 0.5
    max_joint_speed_rad_s: float = 1.0
    posture_gain: float = 0.02

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=("orientation_weight", "damping", "limit_gain", "max_joint_speed_rad_s"),
            non_negative=(
                "singularity_margin",
                "singular_damping",
                "joint_margin_rad",
                "posture_gain",
            ),
        )
        for name in ("limit_gain", "posture_gain"):
            if getattr(self, name) > 1.0:
                raise ConfigError(
                    f"ChainPoseIkConfig.{name} must be <= 1, got {getattr(self, name)!r}"
                )


class ChainPoseIk:
    """Joint velocities that move the tips of several chains toward target poses, per tick.

    Holds the chains' kinematics as stacked arrays (no MuJoCo) and no state between calls (one
    scratch vector, overwritten on every call: one instance per thread).

    Attributes:
        chains: the chains, in the order targets are given.
        n_joints: length of the robot's joint vector.
    """

    def __init__(
        self,
        chains: Sequence[TipChain],
        *,
        n_joints: int,
        nominal_q: ArrayLike,
        config: ChainPoseIkConfig,
    ) -> None:
        """Check the chains against the joint vector and stack their kinematics and bands.

        Args:
            chains: the robot's tip chains, on disjoint joints of its joint vector.
            n_joints: length of the robot's joint vector (joints in no chain get 0 velocity).
            nominal_q: the posture the null-space pull moves toward, rad, shape (n_joints,),
                inside the chains' joint limits.
            config: weights and limits.

        Raises:
            ConfigError: no chains, a bad ``n_joints`` or ``nominal_q``.
            ModelError: joint indices outside the joint vector or shared by two chains, a joint
                range narrower than twice the margin.
        """
        if isinstance(n_joints, bool) or not isinstance(n_joints, int | np.integer) or n_joints < 1:
            raise ConfigError(f"n_joints must be an integer >= 1, got {n_joints!r}")
        if isinstance(chains, TipChain) or len(chains) == 0:
            raise ConfigError(f"chains must be a non-empty sequence of TipChain, got {chains!r}")
        self.chains: tuple[TipChain, ...] = tuple(chains)
        self._names = tuple(c.name for c in self.chains)
        self.n_joints = int(n_joints)
        self._config = config
        q_nom = self._joint_vector(nominal_q, "nominal_q")
        used = [i for c in self.chains for i in c.joint_indices]
        if len(set(used)) != len(used) or not all(0 <= i < n_joints for i in used):
            raise ModelError(
                f"chains' joint indices must be distinct and in [0, {n_joints}), got "
                f"{ {c.name: c.joint_indices for c in self.chains} }"
            )
        margin = config.joint_margin_rad
        for c in self.chains:
            narrow = [j.name for j in c.chain.joints if j.upper - j.lower <= 2 * margin]
            if narrow:
                raise ModelError(f"joints {narrow} have a range <= 2 x joint_margin_rad ({margin})")
            q_c = q_nom[list(c.joint_indices)]
            if np.any(q_c < c.lower) or np.any(q_c > c.upper):
                raise ConfigError(
                    f"nominal_q must lie inside the joint limits of {c.name}, got {nominal_q!r}"
                )
        self._stack = TipChainStack(self.chains)
        # (n, d) gathers from [q, 0]: padded joints read and write the extra slot, with a zero
        # posture error and a zero-width box, so they stay at 0
        d = self._stack.d
        self._gather = np.full((len(self.chains), d), self.n_joints, dtype=np.intp)
        low, high = np.zeros(self._gather.shape), np.zeros(self._gather.shape)
        for k, c in enumerate(self.chains):
            self._gather[k, : c.chain.dof] = c.joint_indices
            low[k, : c.chain.dof] = c.lower + margin
            high[k, : c.chain.dof] = c.upper - margin
        self._bands = np.stack([low, high])  # (2, n, d): limits inside the margin, rad
        self._q_ext = np.zeros(self.n_joints + 1)  # scratch: q and the padded joints' 0
        self._q_nom = np.append(q_nom, 0.0)[self._gather]  # (n, d), rad

    def velocities(self, q: ArrayLike, targets_X_BT: Sequence[ArrayLike], dt: float) -> FloatArray:
        """One damped least-squares step per chain (equations in the module docstring).

        Args:
            q: the measured joint positions, rad, shape (n_joints,).
            targets_X_BT: one target pose of each chain's tip frame T (in ``chains`` order),
                4 x 4 rigid transforms in B, m.
            dt: the control period the velocity is integrated over, s.

        Returns:
            qdot, rad/s, shape (n_joints,), finite, every joint within the speed cap and the
            limit box; a far target gives a capped velocity toward it, not an exception.

        Raises:
            ConfigError: malformed ``q``, targets or ``dt``.
        """
        q_s = self._stacked(q)
        if isinstance(dt, bool) or not (isinstance(dt, numbers.Real) and 0 < dt < math.inf):
            raise ConfigError(f"dt must be finite and > 0 (s), got {dt!r}")
        X_target = self._targets(targets_X_BT)
        qdot = np.zeros(self.n_joints + 1)
        qdot[self._gather] = self._stacked_velocities(q_s, X_target, float(dt))
        return qdot[:-1]

    def tip_poses(self, q: ArrayLike) -> list[FloatArray]:
        """Forward kinematics: X_BT of every chain's tip at ``q`` (rad), 4 x 4, m."""
        return list(self._stack.poses_and_jacobians(self._stacked(q))[0])

    def _stacked_velocities(self, q: FloatArray, X_target: FloatArray, dt: float) -> FloatArray:
        """qdot (n, d), rad/s, of every chain at its joints q (n, d) toward X_target (n, 4, 4)."""
        cfg = self._config
        X_BT, Jw = self._stack.poses_and_jacobians(q, cfg.orientation_weight)  # Jw (n, 6, d)
        e = np.empty((q.shape[0], 6, 1))  # weighted pose errors, m
        e[:, :3, 0] = X_target[:, :3, 3] - X_BT[:, :3, 3]
        R_err = X_target[:, :3, :3] @ X_BT[:, :3, :3].transpose(0, 2, 1)  # R_BT* R_BT^T
        for k, R in enumerate(R_err):
            e[k, 3:, 0] = cfg.orientation_weight * so3_log(R)
        z = (cfg.posture_gain * (self._q_nom - q))[:, :, None]  # (n, d, 1), rad
        JwT = Jw.transpose(0, 2, 1)
        A, r = Jw @ JwT, e - Jw @ z  # (n, 6, 6), (n, 6, 1)
        x = np.empty_like(r)
        for k in range(len(A)):
            x[k] = _damped_solve(A[k], r[k], cfg)
        dq = (z + JwT @ x)[:, :, 0]  # (n, d), rad; bounded as a step, so any dt > 0 is finite
        step = cfg.max_joint_speed_rad_s * dt
        for k, top in enumerate(np.maximum.reduce(np.abs(dq), axis=1).tolist()):
            if top > step:  # the whole chain slowed: its tip keeps its direction
                dq[k] *= step / top
        box = np.minimum(np.maximum(cfg.limit_gain * (self._bands - q), -step), step)
        return np.minimum(np.maximum(dq, box[0]), box[1]) / dt

    def _stacked(self, q: ArrayLike) -> FloatArray:
        """The chains' joints of q (n, d), rad (a padded joint reads the slot after q, 0)."""
        self._q_ext[:-1] = self._joint_vector(q, "q")
        return self._q_ext[self._gather]

    def _joint_vector(self, q: ArrayLike, name: str) -> FloatArray:
        v = np.asarray(q, dtype=float)
        if v.shape != (self.n_joints,) or not np.isfinite(v).all():
            raise ConfigError(f"{name} must be {self.n_joints} finite numbers (rad), got {q!r}")
        return v

    def _targets(self, targets_X_BT: Sequence[ArrayLike]) -> FloatArray:
        """The targets as an (n, 4, 4) array; ConfigError naming the chain of a bad one."""
        try:
            X = np.asarray(targets_X_BT, dtype=float)
        except (TypeError, ValueError):
            X = np.zeros(0)
        if X.shape != (len(self.chains), 4, 4):
            raise ConfigError(
                f"need one finite 4 x 4 target pose per chain {self._names}, got {targets_X_BT!r}"
            )
        for bad, rows in enumerate(X.tolist()):
            if _rigid(rows):
                continue
            raise ConfigError(
                f"target of {self._names[bad]} must be a finite rigid transform (rotation, "
                f"last row 0 0 0 1), got {X[bad].tolist()}"
            )
        return X


def _damped_solve(A: FloatArray, r: FloatArray, config: ChainPoseIkConfig) -> FloatArray:
    """x = (A + lambda^2 I)^-1 r for A = Jw Jw^T (6 x 6), lambda^2 from A's smallest eigenvalue
    (sigma_min^2 of Jw). LAPACK directly (dsyev for the eigenvalues, dposv for the Cholesky
    solve): a third of numpy's call overhead on a 6 x 6."""
    w, _, info = lapack.dsyev(A, compute_v=0)
    if info != 0:  # no convergence: numpy's driver instead
        w = np.linalg.eigvalsh(A)
    A_damped = A + _damping2(max(float(w[0]), 0.0), config) * _EYE6
    _, x, info = lapack.dposv(A_damped, r)
    if info != 0:  # not positive definite (a damping below the round-off of A)
        x = np.linalg.lstsq(A_damped, r, rcond=None)[0]
    return x


def _rigid(rows: list[list[float]]) -> bool:
    """Whether a 4 x 4 (as rows of floats) is finite with last row 0 0 0 1 and a rotation block
    (columns orthonormal to _ROTATION_TOL, right-handed); in floats, a per-tick check."""
    (a, b, c, x), (d, e, f, y), (g, h, i, z), last = rows
    if last != [0.0, 0.0, 0.0, 1.0] or not all(map(math.isfinite, (a, b, c, d, e, f, g, h, i))):
        return False
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        return False
    off = max(
        abs(a * a + d * d + g * g - 1.0),
        abs(b * b + e * e + h * h - 1.0),
        abs(c * c + f * f + i * i - 1.0),
        abs(a * b + d * e + g * h),
        abs(a * c + d * f + g * i),
        abs(b * c + e * f + h * i),
    )
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    return off <= _ROTATION_TOL and det > 0.0


def _damping2(sigma2_min: float, config: ChainPoseIkConfig) -> float:
    """lambda^2 at the squared smallest singular value sigma^2 of a weighted Jacobian:
    damping^2, plus singular_damping^2 (1 - sigma^2 / margin^2)^2 below the margin (continuous
    with its slope at the margin)."""
    base = config.damping**2
    margin2 = config.singularity_margin**2
    if sigma2_min >= margin2:
        return base
    ramp = 1.0 - sigma2_min / margin2
    return base + config.singular_damping**2 * ramp * ramp
