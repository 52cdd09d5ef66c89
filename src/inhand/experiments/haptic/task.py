"""The scripted pair motion of a haptic trial (s5 Sec. 5's teleoperated demonstration)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from inhand.control.dual_arm_rolling import DualArmRollingTask, PairKeyframe

from .config import HapticConfig

__all__ = ["build_task"]


def build_task(config: HapticConfig) -> DualArmRollingTask:
    """The scripted pair motion of ``config.mode`` (see :class:`~.config.MotionConfig`)."""
    scene, motion = config.scene, config.motion
    x, y, th = scene.object_pose_W
    contact = scene.object_width_m + 2.0 * scene.robot.hand_radius_m
    open_sep = contact + 2.0 * motion.open_gap_m
    squeeze_sep = contact - 0.02  # a lower bound only: the squeeze force sets the separation
    F = motion.squeeze_n
    c0 = (x, y)

    def kf(t: float, **kw: object) -> PairKeyframe:
        base: dict[str, object] = {
            "center_W": c0,
            "angle_rad": th,
            "separation_m": squeeze_sep,
            "squeeze_n": F,
        }
        base.update(kw)
        return PairKeyframe(t_s=t, **base)  # type: ignore[arg-type]

    frames = [
        kf(0.0, separation_m=open_sep, squeeze_n=0.0),
        kf(0.6 * motion.close_s, separation_m=contact + 0.004, squeeze_n=0.3 * F),
        kf(motion.close_s),
        kf(config.t0_s),
    ]
    t = config.t0_s
    if config.mode == "rolling":
        u = np.array([math.cos(th), math.sin(th)])
        h1 = np.array(c0) - 0.5 * contact * u
        for phi_deg in (motion.roll_deg, -motion.roll_deg, 0.0):
            phi = th + math.radians(phi_deg)
            c = h1 + 0.5 * contact * np.array([math.cos(phi), math.sin(phi)])
            t += motion.roll_s
            frames.append(kf(t, center_W=(float(c[0]), float(c[1])), angle_rad=phi, pivot=1))
        t += motion.close_s
        frames.append(kf(t, separation_m=open_sep, squeeze_n=0.0))
    else:
        dx, dy = (v * 1e-3 for v in motion.translate_mm)
        rot, s = math.radians(motion.rotate_deg), motion.shear_mm * 1e-3
        moved = (x + dx, y + dy)
        legs: list[dict[str, object]] = [
            {"center_W": moved},
            {"center_W": moved, "angle_rad": th + rot},
            {"center_W": moved, "angle_rad": th + rot, "shear_m": s},
            {"center_W": moved, "angle_rad": th - 0.5 * rot, "shear_m": -0.5 * s},
            {},
        ]
        for leg in legs:
            t += motion.leg_s
            frames.append(kf(t, **leg))
    frames.append(dataclasses.replace(frames[-1], t_s=config.duration_s))
    return DualArmRollingTask(keyframes=tuple(frames))
