"""Pure numpy spatial math: rotations, SE(3)/SE(2) transforms, wrenches, the rigid contact
framework (s3); plain-float forms for per-tick use. No MuJoCo here."""

from __future__ import annotations

from inhand.spatial import (
    float_rotations,
    rigidity,
    rotations,
    se2,
    transforms,
    twist_fit,
    wrench,
)

__all__ = [
    "float_rotations",
    "rigidity",
    "rotations",
    "se2",
    "transforms",
    "twist_fit",
    "wrench",
]
