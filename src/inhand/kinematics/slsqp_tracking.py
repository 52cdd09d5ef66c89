"""The SLSQP core of s3's penetration-based execution: points of serial chains tracking targets.

The cost, its analytic gradient, the preconditioning and the joint limits are described in
:mod:`~inhand.kinematics.penetration_ik`, which states the problem for a hand; here it is for any
set of chains whose joints are disjoint slices of one joint vector.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize

from inhand.checks import check_fields, check_int
from inhand.errors import ConfigError
from inhand.kinematics.chain import SerialChain
from inhand.kinematics.float_chain import FloatChain, float_chain

__all__ = [
    "PenetrationIkConfig",
    "TrackedPoint",
    "TrackingCost",
    "solve_tracking",
    "tracked_point",
    "vector3",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class PenetrationIkConfig:
    """Settings of the SLSQP problem.

    Attributes:
        regularization_m_per_rad: rho, m/rad: 1 rad of joint change costs as much as a tip
            error of rho (> 0; it fixes the redundant joint).
        length_scale_m: s, m: the cost is in units of s^2 (> 0).
        ftol: SLSQP's precision goal on the cost, in s^2 (> 0): it stops when an iteration
            changes the cost by less (1e-8 left residuals of 0.1-0.3 um).
        max_iterations: SLSQP iterations at most (>= 1).
        reach_tol_m: residual below which a target counts as reached, m (> 0).
        preconditioner_damping_m_per_rad: the damping the preconditioner assumes in place of
            rho, m/rad (>= rho): the redundant direction's curvature grows as J turns away from
            q_prev, and a preconditioner built with rho alone made SLSQP overshoot along it
            (20-50 iterations for a 1 mm step instead of 5-7).
    """

    regularization_m_per_rad: float = 1e-4
    length_scale_m: float = 1e-3
    ftol: float = 1e-8
    max_iterations: int = 100
    reach_tol_m: float = 1e-5
    preconditioner_damping_m_per_rad: float = 5e-3

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=(
                "regularization_m_per_rad",
                "length_scale_m",
                "ftol",
                "reach_tol_m",
                "preconditioner_damping_m_per_rad",
            ),
        )
        check_int(self, "max_iterations", minimum=1)
        if self.preconditioner_damping_m_per_rad < self.regularization_m_per_rad:
            raise ConfigError(
                "PenetrationIkConfig.preconditioner_damping_m_per_rad must be >= "
                f"regularization_m_per_rad ({self.regularization_m_per_rad}), got "
                f"{self.preconditioner_damping_m_per_rad}"
            )


@dataclass(frozen=True)
class TrackedPoint:
    """One chain's point and its target in a tracking problem.

    Attributes:
        chain: the chain with its point, as floats.
        target: the point's target in the chain's base frame, m.
        start: index of the chain's first joint in the problem's joint vector.
        stop: one past its last joint.
    """

    chain: FloatChain
    target: tuple[float, float, float]
    start: int
    stop: int


class TrackingCost:
    """The cost of :mod:`~inhand.kinematics.penetration_ik` in z (q = q0 + P z) and its analytic
    gradient, evaluated together (SLSQP's ``jac=True``).

    Args:
        parts: the tracked points (their joint slices cover the problem's joint vector).
        q0: the regularisation reference and the origin of z, rad.
        cfg: the weights and the preconditioner's damping.
    """

    def __init__(
        self, parts: Sequence[TrackedPoint], q0: FloatArray, cfg: PenetrationIkConfig
    ) -> None:
        self.parts = parts
        self.q0 = q0
        self.w = (cfg.regularization_m_per_rad / cfg.length_scale_m) ** 2
        self.inv_s2 = 1.0 / cfg.length_scale_m**2
        self.P = self._preconditioner(
            (cfg.preconditioner_damping_m_per_rad / cfg.length_scale_m) ** 2
        )

    def _preconditioner(self, damping: float) -> FloatArray:
        n = self.q0.size
        P = np.zeros((n, n))
        q = self.q0.tolist()
        for part in self.parts:
            _, cols = part.chain.point_and_jacobian(q[part.start : part.stop])
            J = np.array(cols).T  # (3, dof)
            H = 2.0 * (self.inv_s2 * J.T @ J + damping * np.eye(part.stop - part.start))
            L = np.linalg.cholesky(H)  # positive definite: damping > 0
            P[part.start : part.stop, part.start : part.stop] = np.linalg.inv(L).T
        return P

    def q(self, z: FloatArray) -> FloatArray:
        """The joints at z, rad."""
        return np.asarray(self.q0 + self.P @ z)

    def value_and_grad_q(self, q: FloatArray) -> tuple[float, FloatArray]:
        """The cost at joints q (rad) and its gradient in q (analytic, module docstring)."""
        dq = q - self.q0
        ql = q.tolist()
        k = 2.0 * self.inv_s2
        grad = 2.0 * self.w * dq
        cost = 0.0
        for part in self.parts:
            (px, py, pz), cols = part.chain.point_and_jacobian(ql[part.start : part.stop])
            tx, ty, tz = part.target
            ex, ey, ez = px - tx, py - ty, pz - tz
            cost += ex * ex + ey * ey + ez * ez
            for i, (jx, jy, jz) in enumerate(cols, start=part.start):
                grad[i] += k * (jx * ex + jy * ey + jz * ez)
        return cost * self.inv_s2 + self.w * float(dq @ dq), grad

    def __call__(self, z: FloatArray) -> tuple[float, FloatArray]:
        """The cost at z and its gradient in z (P^T times the gradient in q)."""
        cost, grad = self.value_and_grad_q(self.q0 + self.P @ z)
        return cost, self.P.T @ grad


def solve_tracking(
    parts: Sequence[TrackedPoint],
    q_prev: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    cfg: PenetrationIkConfig,
) -> tuple[FloatArray, bool, int]:
    """(q, converged, iterations): the preconditioned SLSQP from q_prev (rad, clipped to the
    limits lo, hi), regularised towards it; q stays inside the limits."""
    q0 = np.clip(q_prev, lo, hi)
    cost = TrackingCost(parts, q0, cfg)
    P = cost.P
    A = np.vstack([P, -P])
    b = np.concatenate([q0 - lo, hi - q0])
    limits = {"type": "ineq", "fun": lambda z: A @ z + b, "jac": lambda z: A}
    res = minimize(
        cost,
        np.zeros(q0.size),
        jac=True,
        method="SLSQP",
        constraints=(limits,),
        options={"ftol": cfg.ftol, "maxiter": cfg.max_iterations},
    )
    q = np.clip(cost.q(np.asarray(res.x, dtype=float)), lo, hi)
    if not np.all(np.isfinite(q)):  # never expected; keep the start rather than a NaN
        q = q0
    return q, bool(res.success), int(res.nit)


_FLOAT_CHAINS: dict[int, tuple[SerialChain, tuple[float, ...], FloatChain]] = {}
"""Converted chains by id (~40 us each to build; a hand's fingers are built once)."""


def _floats(chain: SerialChain, p_L: FloatArray) -> FloatChain:
    """The chain as floats, cached by identity (a hand's fingers are built once)."""
    key = tuple(p_L.tolist())
    hit = _FLOAT_CHAINS.get(id(chain))
    if hit is not None and hit[0] is chain and hit[1] == key:
        return hit[2]
    if len(_FLOAT_CHAINS) > 64:
        _FLOAT_CHAINS.clear()
    fc = float_chain(chain, p_L)
    _FLOAT_CHAINS[id(chain)] = (chain, key, fc)
    return fc


def tracked_point(
    chain: SerialChain, p_L: ArrayLike, target: ArrayLike, start: int
) -> TrackedPoint:
    """The point p_L (m, in the chain's last link) of ``chain`` tracking ``target`` (m, in its
    base), its joints from ``start`` in the problem's joint vector."""
    x, y, z = vector3(target, f"the target of {chain.name}").tolist()
    fc = _floats(chain, vector3(p_L, f"the tip point of {chain.name}"))
    return TrackedPoint(chain=fc, target=(x, y, z), start=start, stop=start + chain.dof)


def vector3(value: ArrayLike, name: str) -> FloatArray:
    """``value`` as 3 finite floats (m); ConfigError naming ``name`` otherwise."""
    a = np.asarray(value, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} must be 3 finite numbers (m), got {value!r}")
    return a
