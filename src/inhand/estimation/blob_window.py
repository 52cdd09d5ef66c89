"""A tactile pad's contact, smoothed over a window of frames (s2 Sec. IV: 20 frames at 30 Hz).

Each new tactile image gives a contact blob (s2 Eq. 1, :func:`estimate_contact_blob`); the
window averages the blobs' forces (an image without contact counts as 0 N) and the centroids of
those with contact. ``in_contact`` follows the newest frame alone, so a lost contact is seen at
once, not after the window has drained.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields, check_int
from inhand.estimation.contact_blob import estimate_contact_blob
from inhand.sensors.readings import TactileImage

__all__ = ["BlobWindow", "BlobWindowConfig", "SmoothedContact"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class BlobWindowConfig:
    """The window and the blob threshold.

    Attributes:
        window: frames averaged (s2 Sec. IV: 20).
        threshold_n: per-taxel binarisation threshold of the blob, N.
        contact_force_n: total blob force above which the pad counts as touching, N.
    """

    window: int = 20
    threshold_n: float = 0.005
    contact_force_n: float = 0.3

    def __post_init__(self) -> None:
        check_int(self, "window", minimum=1)
        check_fields(self, non_negative=("threshold_n",), positive=("contact_force_n",))


@dataclass(frozen=True)
class SmoothedContact:
    """One pad's smoothed contact.

    Attributes:
        in_contact: the newest frame's blob force exceeds ``contact_force_n``.
        force_n: mean blob force over the window, N.
        centroid_P: mean centroid over the frames with contact, m: (x, y) on a flat pad's face,
            (x, y, z) on a curved array (a dome) whose image carries taxel positions.
        frames: frames in the window.
    """

    in_contact: bool
    force_n: float
    centroid_P: FloatArray
    frames: int


class BlobWindow:
    """Sliding-window contact of one pad."""

    def __init__(self, config: BlobWindowConfig) -> None:
        self.config = config
        self._frames: deque[tuple[float, FloatArray | None]] = deque(maxlen=config.window)
        self._t_last = -float("inf")
        self._touching = False

    def add(self, image: TactileImage) -> bool:
        """Add a tactile image if it is valid and newer than the last; True if it was added."""
        if not image.valid or image.t <= self._t_last:
            return False
        self._t_last = image.t
        blob = estimate_contact_blob(image, threshold_n=self.config.threshold_n)
        force = blob.force_n if blob.valid else 0.0
        self._touching = force > self.config.contact_force_n
        self._frames.append((force, np.asarray(blob.centroid_P) if blob.valid else None))
        return True

    def contact(self) -> SmoothedContact:
        """The window's mean force and centroid."""
        if not self._frames:
            return SmoothedContact(False, 0.0, np.zeros(3), 0)
        forces = [f for f, _ in self._frames]
        cogs = [c for _, c in self._frames if c is not None]
        cog = np.mean(cogs, axis=0) if cogs else np.zeros(3)
        return SmoothedContact(self._touching, float(np.mean(forces)), cog, len(self._frames))
