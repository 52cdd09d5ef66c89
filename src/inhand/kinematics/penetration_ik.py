"""Penetration-based execution (s3 Sec. II.C): the joints that put each fingertip on its virtual
target, by SLSQP with analytic gradients (Sec. III.A).

s3 turns each planned contact force f_ci into a virtual target for its fingertip, pushed into the
object by D_i = diag(k) f_ci (the caller computes the targets), and optimises the joint angles to
track them under forward kinematics and the joint limits. With the tip centre p_i(q) from FK,
finger i's target t_i and the previous solution q_prev, the cost is

    c(q) = sum_i ||p_i(q) - t_i||^2 / s^2 + (rho / s)^2 ||q - q_prev||^2,   lower <= q <= upper,
    grad c = 2 J^T (p - t) / s^2 + 2 (rho / s)^2 (q - q_prev),

J_i the point Jacobian of the tip centre (analytic, :class:`~inhand.kinematics.float_chain.
FloatChain`) and s a length scale, so SLSQP's absolute tolerance reads in s^2. The fingers share
no joint, so the cost is a sum of independent per-finger problems; they are solved as one SLSQP
call over the targeted fingers' joints, which pays SLSQP's ~0.3 ms set-up once, not per finger.

The regularisation pulls the redundant joint (4 joints, 3 position coordinates) towards q_prev
and keeps the hand on its branch; it leaves a residual of about rho^2 |q - q_prev| / sigma_min(J)
(1 um for the default rho, a 0.3 rad step and sigma 0.009 m, the Allegro thumb at its pregrasp).

SLSQP's quasi-Newton Hessian starts at the identity; in joint angles the cost's Hessian spans
2 (rho / s)^2 to 2 sigma_max^2 / s^2 (1e-2 to 1e4 here), which took 10-50 iterations. So the
solve runs in z with q = q_prev + P z, P the inverse transposed Cholesky factor of the
Gauss-Newton Hessian 2 (J^T J + rho_p^2 I) / s^2 at q_prev (block-diagonal by finger), with a
damping rho_p >= rho (``preconditioner_damping_m_per_rad``): in z the Hessian starts near the
identity and a 0.1-1 mm step converges in 5-7 iterations. The joint limits stay exact, as the
linear inequalities lower <= q_prev + P z <= upper.

An unreachable target gives the nearest point SLSQP finds (a local minimum from q_prev), flagged
unreachable; no exception.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError
from inhand.kinematics.chain import SerialChain
from inhand.kinematics.hand import HandKinematics
from inhand.kinematics.slsqp_tracking import (
    PenetrationIkConfig,
    TrackedPoint,
    TrackingCost,
    solve_tracking,
    tracked_point,
)
from inhand.kinematics.tip_chain import IkResult

__all__ = [
    "FingerTargetSolution",
    "PenetrationIkConfig",
    "PenetrationIkResult",
    "SlsqpIk",
    "solve_chain_target",
    "solve_penetration_ik",
    "tracking_cost",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class FingerTargetSolution:
    """One finger's (one chain's) part of a solve.

    Attributes:
        q: the chain's joints, rad, shape (dof,), inside the limits.
        residual_m: distance from the tip centre at ``q`` to the target, m.
        reachable: residual_m < the config's reach_tol_m.
    """

    q: FloatArray
    residual_m: float
    reachable: bool


@dataclass(frozen=True, kw_only=True)
class PenetrationIkResult:
    """The hand's solve.

    Attributes:
        q: the hand's joint vector, rad, shape (n_joints,); fingers without a target keep
            q_prev.
        fingers: per finger with a target, its part.
        converged: SLSQP reported success (a converged solve may still leave a finger
            unreachable: the nearest point of its workspace).
        iterations: SLSQP iterations used.
    """

    q: FloatArray
    fingers: Mapping[str, FingerTargetSolution]
    converged: bool
    iterations: int

    @property
    def reachable(self) -> bool:
        """True when every finger reached its target."""
        return all(s.reachable for s in self.fingers.values())

    @property
    def residual_m(self) -> dict[str, float]:
        """Per finger, the tip's distance to its target, m."""
        return {name: s.residual_m for name, s in self.fingers.items()}


def _solution(part: TrackedPoint, q: FloatArray, cfg: PenetrationIkConfig) -> FingerTargetSolution:
    qc = q[part.start : part.stop].copy()
    residual = math.dist(part.chain.point(qc.tolist()), part.target)
    return FingerTargetSolution(q=qc, residual_m=residual, reachable=residual < cfg.reach_tol_m)


def solve_chain_target(
    chain: SerialChain,
    p_L: ArrayLike,
    target_B: ArrayLike,
    q_prev: ArrayLike,
    config: PenetrationIkConfig | None = None,
) -> tuple[FingerTargetSolution, bool, int]:
    """Joints placing the point p_L (m, in the last link) nearest target_B (m, in the base B),
    by SLSQP from q_prev (rad), regularised towards it: (solution, converged, iterations).

    Raises:
        ConfigError: a malformed point, target or start (never for an unreachable target).
    """
    cfg = config or PenetrationIkConfig()
    q0 = _angles(q_prev, chain.dof, f"chain {chain.name}: q_prev")
    part = tracked_point(chain, p_L, target_B, 0)
    q, converged, nit = solve_tracking((part,), q0, chain.lower, chain.upper, cfg)
    return _solution(part, q, cfg), converged, nit


def solve_penetration_ik(
    hand: HandKinematics,
    targets_W: Mapping[str, ArrayLike],
    q_prev: ArrayLike,
    config: PenetrationIkConfig | None = None,
) -> PenetrationIkResult:
    """The hand's joints tracking each finger's virtual target (s3 Sec. II.C).

    Args:
        hand: the hand's kinematic model.
        targets_W: per finger name, the target of its tip centre (``tip_center_L``), m, in the
            palm frame {W} (the caller's D_i = diag(k) f_ci already applied).
        q_prev: the previous solution (warm start and regularisation), rad, (n_joints,).
        config: solver settings.

    Raises:
        ModelError: an unknown finger. ConfigError: a malformed target or q_prev.
    """
    cfg = config or PenetrationIkConfig()
    q_all = _angles(q_prev, hand.n_joints, "q_prev")
    parts, idx = _parts(hand, targets_W)
    out = q_all.copy()
    if not parts:
        return PenetrationIkResult(q=out, fingers={}, converged=True, iterations=0)
    fingers = [hand.finger(name) for name in targets_W]
    lo = np.concatenate([f.lower for f in fingers])
    hi = np.concatenate([f.upper for f in fingers])
    q, converged, nit = solve_tracking(parts, q_all[idx], lo, hi, cfg)
    out[idx] = q
    return PenetrationIkResult(
        q=out,
        fingers={f.name: _solution(p, q, cfg) for f, p in zip(fingers, parts, strict=True)},
        converged=converged,
        iterations=nit,
    )


def _parts(
    hand: HandKinematics, targets_W: Mapping[str, ArrayLike]
) -> tuple[list[TrackedPoint], list[int]]:
    """The targeted fingers as problem parts, and their joints' indices in the hand's vector."""
    parts: list[TrackedPoint] = []
    idx: list[int] = []
    start = 0
    for name, target in targets_W.items():
        f = hand.finger(name)
        parts.append(tracked_point(f.chain, f.tip_center_L, target, start))
        idx.extend(f.joint_indices)
        start += f.chain.dof
    return parts, idx


def tracking_cost(
    hand: HandKinematics,
    targets_W: Mapping[str, ArrayLike],
    q: ArrayLike,
    q_prev: ArrayLike,
    config: PenetrationIkConfig | None = None,
) -> tuple[float, FloatArray]:
    """The cost :func:`solve_penetration_ik` minimises, at the hand's joints q, and its analytic
    gradient, in the order of the targeted fingers' joints (``targets_W``'s order), rad^-1.

    q_prev is used as given (the solver clips it to the limits first).
    """
    cfg = config or PenetrationIkConfig()
    parts, idx = _parts(hand, targets_W)
    q_all = _angles(q, hand.n_joints, "q")
    q_ref = _angles(q_prev, hand.n_joints, "q_prev")
    return TrackingCost(parts, q_ref[idx], cfg).value_and_grad_q(q_all[idx])


@dataclass(frozen=True, kw_only=True)
class SlsqpIk:
    """:func:`solve_chain_target` as a :class:`~inhand.kinematics.tip_chain.ChainIkSolver`
    (a finger's ``ik_solver``), regularised towards the start q0.

    Attributes:
        config: the solver settings.
    """

    config: PenetrationIkConfig = field(default_factory=PenetrationIkConfig)

    def __call__(
        self, chain: SerialChain, p_L: FloatArray, p_B_target: FloatArray, q0: FloatArray
    ) -> IkResult:
        """Joint angles placing p_L (m, in L) at p_B_target (m, in B), from q0 (rad)."""
        s, _, _ = solve_chain_target(chain, p_L, p_B_target, q0, self.config)
        return IkResult(q=s.q, reachable=s.reachable, position_error_m=s.residual_m)


def _angles(value: ArrayLike, n: int, name: str) -> FloatArray:
    q = np.asarray(value, dtype=float)
    if q.shape != (n,) or not np.all(np.isfinite(q)):
        raise ConfigError(f"{name} must be {n} finite angles (rad), got {value!r}")
    return q
