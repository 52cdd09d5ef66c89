"""What s4's controllers say to each other over streams (``inhand up threshold``), as plain
float arrays in :class:`~inhand.runtime.messages.StreamSample`'s ``values``.

The finger controller's request / feedback exchange with the sensor controller (Fig. 9) is a
standing request over the network: the sensor node answers it every frame (steps 1 and 6 in one
sample, ``pins/<finger>``), so a finger sample needs no round trip. :class:`StreamSensorLink` is
the finger node's connection module: it serves the latest answer to the finger controller's
requests.

Layouts (n = 41 elements):

- ``pins/<finger>``: frame time (-1: none yet), in contact, slipping, largest centroid change m,
  largest slip speed m/s, fingertip total normal N, most loaded element (-1: none), its
  direction cosines in S (3), status per element (n), normal force per element (n).
- ``cmd/fingers``: time s, joint targets (6) rad, joint rates (6) rad/s (the plant ramps the
  targets at the rates until the next command, as a servo driver does).
- ``cmd/arm``: time s, joint targets (3), joint rates (3).
- ``finger/state``: phase index (:data:`~inhand.control.threshold_grasp.PHASES`), status
  (:data:`STATUS_CODES` index), hardness (-1 unknown, 0 soft, 1 hard), contact stiffness
  N/m (0 unknown).
- ``arm/state``: moving (0/1), done (0/1).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from inhand.control.interface import Status
from inhand.control.threshold_nodes import (
    NormalForceFeedback,
    NormalForceRequest,
    PinStatusFeedback,
    PinStatusRequest,
)
from inhand.errors import TransportError

__all__ = [
    "STATUS_CODES",
    "StreamSensorLink",
    "pack_pins",
    "unpack_pins",
]

FloatArray = NDArray[np.float64]

STATUS_CODES: tuple[Status, ...] = tuple(Status)
"""The controller statuses in ``finger/state``'s order."""
_HEAD = 10


def pack_pins(pins: PinStatusFeedback, forces: NormalForceFeedback) -> FloatArray:
    """One ``pins/<finger>`` sample from the sensor controller's two answers."""
    head = [
        -1.0 if pins.t is None else float(pins.t),
        float(pins.in_contact),
        float(pins.slipping),
        pins.max_centroid_change_m,
        pins.max_slip_speed_m_s,
        forces.total_normal_n,
        float(forces.max_element),
        *forces.direction_S.tolist(),
    ]
    return np.concatenate([np.array(head), pins.status.astype(float), forces.normal_n])


def unpack_pins(
    finger: str, values: FloatArray, n_elements: int
) -> tuple[PinStatusFeedback, NormalForceFeedback]:
    """The two answers back from a ``pins/<finger>`` sample."""
    v = np.asarray(values, dtype=float)
    if v.shape != (_HEAD + 2 * n_elements,):
        raise TransportError(
            f"pins/{finger}: {v.shape} values, expected {_HEAD + 2 * n_elements} for "
            f"{n_elements} elements"
        )
    t = None if v[0] < 0 else float(v[0])
    status = v[_HEAD : _HEAD + n_elements].astype(np.int8)
    pins = PinStatusFeedback(
        finger=finger,
        t=t,
        status=status,
        in_contact=bool(v[1]),
        slipping=bool(v[2]),
        max_centroid_change_m=float(v[3]),
        max_slip_speed_m_s=float(v[4]),
    )
    forces = NormalForceFeedback(
        finger=finger,
        t=t,
        elements=tuple(range(n_elements)),
        normal_n=v[_HEAD + n_elements :].copy(),
        total_normal_n=float(v[5]),
        max_element=int(v[6]),
        direction_S=v[7:10].copy(),
    )
    return pins, forces


class StreamSensorLink:
    """The finger node's connection module: the latest ``pins`` sample per finger."""

    def __init__(self, fingers: tuple[str, ...], n_elements: int) -> None:
        self.n_elements = n_elements
        empty = np.concatenate([[-1.0, 0, 0, 0, 0, 0, -1, 0, 0, 0], np.zeros(2 * n_elements)])
        self._latest = {f: unpack_pins(f, empty, n_elements) for f in fingers}

    def update(self, finger: str, values: FloatArray) -> None:
        """Take a new ``pins/<finger>`` sample."""
        self._latest[finger] = unpack_pins(finger, values, self.n_elements)

    def pin_status(self, request: PinStatusRequest) -> PinStatusFeedback:
        """Fig. 9 step 1 (the last answer)."""
        return self._latest[request.finger][0]

    def normal_forces(self, request: NormalForceRequest) -> NormalForceFeedback:
        """Fig. 9 step 6 (the last answer, all elements)."""
        return self._latest[request.finger][1]
