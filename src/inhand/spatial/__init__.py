"""Pure numpy spatial math: rotations, SE(3)/SE(2) transforms, wrenches. No MuJoCo here."""

from __future__ import annotations

from inhand.spatial import rotations, se2, transforms, wrench

__all__ = ["rotations", "se2", "transforms", "wrench"]
