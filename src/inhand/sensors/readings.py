"""Hardware-agnostic, timestamped sensor readings.

A reading carries what a real device would report and nothing more, so estimators run unchanged
on recorded data from a real robot. Every reading has the time it was sampled (s, on the robot's
clock) and a validity flag: a dropped, saturated-out or not-yet-available sample is ``valid=False``
rather than a stale or NaN value.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["Force3", "JointState", "Reading"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class Reading:
    """Base of every reading.

    Attributes:
        t: time the sample was taken, s.
        valid: False when the device had no usable sample (no data yet, dropout, fault).
    """

    t: float
    valid: bool = True


@dataclass(frozen=True, kw_only=True)
class JointState(Reading):
    """Joint encoder positions.

    Attributes:
        q: joint positions, rad, shape (n,).
        names: joint names, in the order of ``q``.
    """

    q: FloatArray
    names: tuple[str, ...] = field(default=())


@dataclass(frozen=True, kw_only=True)
class Force3(Reading):
    """A three-axis force sensor sample (e.g. an OptoForce fingertip dome).

    Attributes:
        force_S: force the environment exerts on the sensor, N, expressed in the sensor frame S,
            shape (3,).
        frame: name of the sensor frame S.
        saturated: True when an axis was clipped at the measuring range (the value is then the
            range limit on that axis, still ``valid``).
    """

    force_S: FloatArray
    frame: str = ""
    saturated: bool = False
