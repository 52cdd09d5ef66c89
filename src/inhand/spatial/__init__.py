"""Pure numpy spatial math: rotations, SE(3)/SE(2) transforms, wrenches, the rigid contact
framework (s3). No MuJoCo here."""

from __future__ import annotations

from inhand.spatial import rigidity, rotations, se2, transforms, wrench

__all__ = ["rigidity", "rotations", "se2", "transforms", "wrench"]
