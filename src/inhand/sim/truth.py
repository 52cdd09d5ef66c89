"""Ground truth of a simulated trial: read by metrics and plots only, never by a controller."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["Truth"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class Truth:
    """What the simulator knows at one instant.

    Attributes:
        t: simulation time, s.
        X_WP: pose of the palm frame P (= the controller's {W}) in the simulator's world, 4x4.
        X_PO: pose of the object frame O in the palm frame, 4x4.
        finger_force_P: per finger, the contact force the object exerts on the fingertip
            sensor, N, in the palm frame.
        finger_slip_speed: per finger, tangential sliding speed between fingertip and object at
            their contact, m/s (0 without contact).
        finger_in_contact: per finger, whether the fingertip touches the object.
        hand_object_normal_force: sum of normal forces between hand and object, N.
        object_broken: True once the object's crush force was exceeded.
        peak_contact_force_n: the largest normal force one hand body (a fingertip, a link)
            has exerted on the object so far, N, over every physics step; tracked for objects
            with a crush force only (0 otherwise).
    """

    t: float
    X_WP: FloatArray
    X_PO: FloatArray
    finger_force_P: Mapping[str, FloatArray] = field(default_factory=dict)
    finger_slip_speed: Mapping[str, float] = field(default_factory=dict)
    finger_in_contact: Mapping[str, bool] = field(default_factory=dict)
    hand_object_normal_force: float = 0.0
    object_broken: bool = False
    peak_contact_force_n: float = 0.0
