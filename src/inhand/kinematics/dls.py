"""Damped least-squares steps of a chain point: small, continuous Cartesian moves in joints."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from inhand.kinematics.chain import SerialChain, forward_kinematics, point_jacobian

__all__ = ["dls_step"]

FloatArray = NDArray[np.float64]


def dls_step(
    chain: SerialChain,
    q: FloatArray,
    p_L: FloatArray,
    p_B_target: FloatArray,
    *,
    damping_m: float = 0.01,
    iterations: int = 2,
    held: tuple[int, ...] = (),
) -> FloatArray:
    """Joint angles moving the link point p_L towards p_B_target, clipped to the joint limits.

    dq = J^T (J J^T + mu^2 I)^-1 (p_target - p(q)) (Levenberg-Marquardt damping ``mu`` in m,
    Wampler 1986), iterated a few times; continuous in the target, so a finger never jumps.
    Joints listed in ``held`` keep their value (their Jacobian columns are dropped).
    """
    q = np.asarray(q, dtype=float).copy()
    lo, hi = chain.lower, chain.upper
    p_L = np.asarray(p_L, dtype=float)
    for _ in range(iterations):
        X = forward_kinematics(chain, q)
        err = np.asarray(p_B_target, dtype=float) - (X[:3, :3] @ p_L + X[:3, 3])
        J = point_jacobian(chain, q, p_L)
        J[:, list(held)] = 0.0
        dq = J.T @ np.linalg.solve(J @ J.T + damping_m**2 * np.eye(3), err)
        q = np.clip(q + dq, lo, hi)
    return q
