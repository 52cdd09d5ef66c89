"""Where a hand's palm frame sits in a scene: a pose with the usual orientations as constants.

Every hand of ``inhand.models.hands`` uses the same palm-frame convention (x the palm normal,
y across the fingers, z along the fingers), so one mount type serves them all; each builder
takes a mount and places its palm body there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from inhand.errors import ConfigError

__all__ = ["HandMount"]


@dataclass(frozen=True, kw_only=True)
class HandMount:
    """Where the palm frame {W} sits in its parent frame (the scene's world).

    Attributes:
        pos_W: palm origin in the parent frame, m.
        quat_wxyz: palm orientation in the parent frame (normalised on construction).
    """

    pos_W: tuple[float, float, float]
    quat_wxyz: tuple[float, float, float, float]

    PALM_UP: ClassVar[HandMount]
    """Palm normal (palm x) to world +z, fingers along world +x; palm at 0.1 m (Menagerie)."""
    PALM_DOWN: ClassVar[HandMount]
    """Palm normal to world -z, fingers along world +x; palm at 0.2 m."""
    SIDEWAYS: ClassVar[HandMount]
    """Palm normal to world +y, fingers along world +x, index up; palm at 0.15 m."""
    IDENTITY: ClassVar[HandMount]
    """The palm frame is the parent frame."""

    def __post_init__(self) -> None:
        pos = np.asarray(self.pos_W, dtype=float).reshape(-1)
        if pos.shape != (3,) or not np.all(np.isfinite(pos)):
            raise ConfigError(f"HandMount.pos_W must be 3 finite numbers (m), got {self.pos_W!r}")
        quat = np.asarray(self.quat_wxyz, dtype=float).reshape(-1)
        if quat.shape != (4,) or not np.all(np.isfinite(quat)):
            raise ConfigError(
                f"HandMount.quat_wxyz must be 4 finite numbers (wxyz), got {self.quat_wxyz!r}"
            )
        norm = float(np.linalg.norm(quat))
        if norm < 1e-9:
            raise ConfigError(f"HandMount.quat_wxyz must be non-zero, got {self.quat_wxyz!r}")
        object.__setattr__(self, "pos_W", tuple(float(v) for v in pos))
        object.__setattr__(self, "quat_wxyz", tuple(float(v) for v in quat / norm))


_S2 = math.sqrt(0.5)
HandMount.PALM_UP = HandMount(pos_W=(0.0, 0.0, 0.1), quat_wxyz=(0.0, _S2, 0.0, _S2))
HandMount.PALM_DOWN = HandMount(pos_W=(0.0, 0.0, 0.2), quat_wxyz=(_S2, 0.0, _S2, 0.0))
HandMount.SIDEWAYS = HandMount(pos_W=(0.0, 0.0, 0.15), quat_wxyz=(0.5, 0.5, 0.5, 0.5))
HandMount.IDENTITY = HandMount(pos_W=(0.0, 0.0, 0.0), quat_wxyz=(1.0, 0.0, 0.0, 0.0))
