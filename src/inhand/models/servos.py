"""Joint position servos as MuJoCo actuators: tau = kp (q_ref - q) - kv qdot, optionally clamped."""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["add_position_servo"]


def add_position_servo(
    spec: mujoco.MjSpec,
    joint: str,
    *,
    kp_nm_per_rad: float,
    kv_nms_per_rad: float = 0.0,
    torque_limit_nm: float | None = None,
) -> mujoco.MjsActuator:
    """Add a position servo named after ``joint`` on it (affine bias: -kp q - kv qdot)."""
    act = spec.add_actuator(name=joint, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
    act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
    gain = np.zeros(len(act.gainprm))
    gain[0] = kp_nm_per_rad
    bias = np.zeros(len(act.biasprm))
    bias[1], bias[2] = -kp_nm_per_rad, -kv_nms_per_rad
    act.gainprm, act.biasprm = gain, bias
    if torque_limit_nm is not None:
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-torque_limit_nm, torque_limit_nm]
    return act
