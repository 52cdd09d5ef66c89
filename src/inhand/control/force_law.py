"""The s1 fingertip force adjustment law, shared by the grasp and reorientation controllers."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from inhand.kinematics.chain import point_jacobian_floats
from inhand.kinematics.hand import FingerKinematics, HandKinematics

__all__ = ["fingertip_stiffness", "force_gain", "push_distance"]


def push_distance(
    force_n: float, f_desired_n: float, lambda_m_per_n: float, max_push_m: float
) -> float:
    """Signed displacement delta (m) of the fingertip point along the contact normal z_c.

    s1 Sec. II.B and III: with e = f - f_d, delta = +lambda |e| if e <= 0 (push in) and
    -lambda |e| if e > 0 (back off); p_f* = p_f + delta z_c. Applied to the commanded point carried
    over between ticks, this is an integral force controller whose loop gain is about lambda times
    the fingertip stiffness (servo in series with contact), so lambda must follow the servo gains.

    ``max_push_m`` bounds |delta| per tick (beyond the paper): without it a finger that lost
    contact (e = -f_d) would jump lambda * f_d at once.
    """
    e = force_n - f_desired_n
    delta = lambda_m_per_n * abs(e) if e <= 0.0 else -lambda_m_per_n * abs(e)
    return max(-max_push_m, min(max_push_m, delta))


def fingertip_stiffness(
    J_W: NDArray[np.float64],
    n_W: NDArray[np.float64],
    servo_stiffness_nm_per_rad: float,
    tip_compliance_m_per_n: float,
) -> float:
    """Stiffness of a position-servoed fingertip along the unit direction n, N/m.

    The servos' joint stiffness K = kp I maps to the Cartesian compliance J K^-1 J^T; along n
    it is n^T J J^T n / kp, in series with the pad's own compliance. The s1 law's loop gain is
    lambda times this stiffness, so ``lambda = loop_gain / stiffness`` keeps the loop equally
    damped in every finger configuration.
    """
    Jt_n = J_W.T @ n_W
    compliance = float(Jt_n @ Jt_n) / servo_stiffness_nm_per_rad + tip_compliance_m_per_n
    return 1.0 / compliance


def force_gain(
    hand: HandKinematics,
    finger: FingerKinematics,
    q_finger: NDArray[np.float64],
    n_W: NDArray[np.float64],
    lambda_m_per_n: float,
    loop_gain: float | None,
) -> float:
    """lambda for one finger: fixed, or ``loop_gain / fingertip_stiffness`` along n_W."""
    if loop_gain is None:
        return lambda_m_per_n
    cx, cy, cz = finger.tip_center_L.tolist()
    nx, ny, nz = np.asarray(n_W, dtype=float).tolist()
    # fingertip_stiffness in floats: n^T J J^T n = sum over joints of (J_i . n)^2
    reach = 0.0
    for jx, jy, jz in point_jacobian_floats(finger.chain, q_finger, (cx, cy, cz)):
        a = jx * nx + jy * ny + jz * nz
        reach += a * a
    compliance = reach / hand.servo_stiffness_nm_per_rad + hand.tip_compliance_m_per_n
    return loop_gain * compliance
