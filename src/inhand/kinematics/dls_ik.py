"""Damped least-squares position IK of a chain point: the solver for chains without a closed form.

Iterates dq = J^T (J J^T + mu^2 I)^-1 (p_target - p(q)) (Levenberg-Marquardt damping mu in m,
Wampler 1986) from the start q0, each step at most ``max_step_rad`` per joint and clipped to
the joint limits, and keeps the best q seen. It finds the solution nearest q0 along the
descent, not the global one: a target behind a joint limit from q0 may be missed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields, check_int
from inhand.errors import ConfigError
from inhand.kinematics.chain import SerialChain, forward_kinematics, point_jacobian
from inhand.kinematics.tip_chain import IkResult

__all__ = ["DlsIk"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class DlsIk:
    """A :class:`~inhand.kinematics.tip_chain.ChainIkSolver` by damped least squares.

    Attributes:
        damping_m: damping mu, m (> 0): larger is steadier near singularities, slower to
            converge there.
        max_iterations: iterations at most (>= 1).
        converged_m: error at which the iteration stops, m.
        tol_m: error below which the target counts as reachable, m (>= converged_m).
        max_step_rad: largest change of any joint per iteration, rad.
    """

    damping_m: float = 1e-3
    max_iterations: int = 300
    converged_m: float = 1e-10
    tol_m: float = 1e-6
    max_step_rad: float = 0.2

    def __post_init__(self) -> None:
        check_fields(self, positive=("damping_m", "max_step_rad"))
        check_int(self, "max_iterations", minimum=1)
        if not 0 < self.converged_m <= self.tol_m:
            raise ConfigError(
                f"DlsIk needs 0 < converged_m <= tol_m, got {self.converged_m}, {self.tol_m}"
            )

    def __call__(
        self, chain: SerialChain, p_L: FloatArray, p_B_target: FloatArray, q0: FloatArray
    ) -> IkResult:
        """Joint angles placing p_L (m, in L) at p_B_target (m, in B), from q0 (rad)."""
        target, p = _vector(p_B_target, "p_B_target"), _vector(p_L, "p_L")
        q = np.asarray(q0, dtype=float)
        if q.shape != (chain.dof,) or not np.all(np.isfinite(q)):
            raise ConfigError(
                f"chain {chain.name}: q0 must be {chain.dof} finite angles, got {q0!r}"
            )
        lo, hi = chain.lower, chain.upper
        q = np.clip(q, lo, hi)
        err = target - _point(chain, q, p)
        best_q, best = q, float(np.linalg.norm(err))
        mu2 = self.damping_m**2 * np.eye(3)
        for _ in range(self.max_iterations):
            if best <= self.converged_m:
                break
            J = point_jacobian(chain, q, p)  # (3, dof)
            dq = J.T @ np.linalg.solve(J @ J.T + mu2, err)
            dq *= min(1.0, self.max_step_rad / max(float(np.max(np.abs(dq))), 1e-300))
            q = np.clip(q + dq, lo, hi)
            err = target - _point(chain, q, p)
            e = float(np.linalg.norm(err))
            if e < best:
                best_q, best = q, e
        return IkResult(q=best_q, reachable=best < self.tol_m, position_error_m=best)


def _point(chain: SerialChain, q: FloatArray, p_L: FloatArray) -> FloatArray:
    X = forward_kinematics(chain, q)
    return np.asarray(X[:3, :3] @ p_L + X[:3, 3])


def _vector(value: FloatArray, name: str) -> FloatArray:
    a = np.asarray(value, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} must be 3 finite numbers (m), got {value!r}")
    return a
