"""Contact events from an optical dome reading: s4's STOP / EVADE thresholds and slip.

s4 (Sec. V.A, Figs. 9-10, Table 2) raises STOP when any sensing element's normal force exceeds
F1 = 0.5 N, EVADE when any exceeds F2 = 1.8 N, and reads slip when an element's contact-image
centroid changes by more than dr = 0.004 mm between samples (Sec. VI). The thresholds there apply
to **each element's** normal force. A soft dome spreads one contact over many elements, so the
fingertip's total force can be several times the largest element's (4-25x measured here, FACTS,
"The s4 method in MuJoCo"): per-element thresholds then fire at 3-13 N total and crush a paper
box. So this estimator also applies thresholds to the fingertip's **total** normal force
(the sum of the element normal forces), and reports both; :attr:`DomeContactState.stop` and
:attr:`DomeContactState.evade` trip when either does.

Slip is a change, not a level: a steady creep (constant shear) does not move the centroids and is
not seen (FACTS); the weight of a 0.5 g box is below any such threshold.

The estimator is pure: ``update_dome_contact(state, reading) -> state`` with a frozen state. It
processes each camera frame once (a reading whose time equals the last processed one, or an
invalid reading, leaves the state as it was).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError, SensorError
from inhand.sensors.dome_layout import DomeLayout, direction_cosines_W
from inhand.sensors.readings import OpticalDomeReading

__all__ = [
    "DomeContactConfig",
    "DomeContactState",
    "evade_velocity_W",
    "initial_dome_contact",
    "update_dome_contact",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True, kw_only=True)
class DomeContactConfig:
    """Thresholds of the dome contact estimator (s4 Table 2 defaults).

    Attributes:
        stop_element_n: F1 on each element's normal force, N (s4: 0.5).
        evade_element_n: F2 on each element's normal force, N (s4: 1.8).
        stop_total_n: F1 on the fingertip's total normal force (sum over elements), N.
            Default 0.5: the paper's figure moved to the total (FACTS: held a 0.5 g box).
        evade_total_n: F2 on the total normal force, N (default 1.8).
        slip_centroid_change_m: dr, the centroid change between samples that reads as slip, m
            (s4: 0.004 mm).
        contact_element_n: an element is "in contact" above this normal force, N (for slip and
            the contact location; default 0.02 N, above the sensor's dark threshold).
    """

    stop_element_n: float = 0.5
    evade_element_n: float = 1.8
    stop_total_n: float = 0.5
    evade_total_n: float = 1.8
    slip_centroid_change_m: float = 0.004e-3
    contact_element_n: float = 0.02

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=(
                "stop_element_n",
                "evade_element_n",
                "stop_total_n",
                "evade_total_n",
                "slip_centroid_change_m",
                "contact_element_n",
            ),
        )
        if not self.stop_element_n < self.evade_element_n:
            raise ConfigError(
                f"stop_element_n {self.stop_element_n} must be below evade_element_n "
                f"{self.evade_element_n} (F1 < F2)"
            )
        if not self.stop_total_n < self.evade_total_n:
            raise ConfigError(
                f"stop_total_n {self.stop_total_n} must be below evade_total_n "
                f"{self.evade_total_n} (F1 < F2)"
            )


def _zeros(n: int, k: int = 0) -> FloatArray:
    return np.zeros((n, k)) if k else np.zeros(n)


@dataclass(frozen=True, kw_only=True)
class DomeContactState:
    """What the dome says now, and what the next update needs. Every field is finite.

    Attributes:
        config: the thresholds.
        layout: the dome's elements.
        t: time of the last processed frame, s (None before the first).
        n_frames: frames processed.
        element_normal_n: (n,) each element's normal force in the last frame, N.
        centroid_displacement: (n, 2) the last frame's centroids, m (for the next change).
        total_force_S: sum of the element force vectors, N, in S.
        total_normal_n: sum of the element normal forces, N (the total that the *_total
            thresholds apply to).
        in_contact: some element is above ``contact_element_n``.
        contact_p_S: contact location on the dome, m, in S: the radius along the normal-force
            weighted mean of the loaded elements' normals (the dome centre when not in contact).
        contact_normal_S: outward unit normal there (zero when not in contact).
        max_element: index of the element with the largest normal force (-1: none in contact).
        stop_elements / evade_elements: (n,) elements above F1 / F2 (per-element thresholds).
        stop_element / evade_element: any element above F1 / F2 (the paper's flags).
        stop_total / evade_total: the total normal force above its F1 / F2.
        centroid_change_m: (n,) |u(t) - u(t_prev)| per element, m (0 where not in contact in
            both frames).
        slip_elements: (n,) elements whose centroid changed by more than dr.
        slipping: any element slipping.
    """

    config: DomeContactConfig
    layout: DomeLayout
    t: float | None = None
    n_frames: int = 0
    element_normal_n: FloatArray = field(default_factory=lambda: _zeros(0))
    centroid_displacement: FloatArray = field(default_factory=lambda: _zeros(0, 2))
    total_force_S: FloatArray = field(default_factory=lambda: np.zeros(3))
    total_normal_n: float = 0.0
    in_contact: bool = False
    contact_p_S: FloatArray = field(default_factory=lambda: np.zeros(3))
    contact_normal_S: FloatArray = field(default_factory=lambda: np.zeros(3))
    max_element: int = -1
    stop_elements: BoolArray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    evade_elements: BoolArray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    stop_element: bool = False
    evade_element: bool = False
    stop_total: bool = False
    evade_total: bool = False
    centroid_change_m: FloatArray = field(default_factory=lambda: _zeros(0))
    slip_elements: BoolArray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    slipping: bool = False

    @property
    def stop(self) -> bool:
        """STOP: an element above F1 or the total normal force above its F1."""
        return self.stop_element or self.stop_total

    @property
    def evade(self) -> bool:
        """EVADE: an element above F2 or the total normal force above its F2."""
        return self.evade_element or self.evade_total


def initial_dome_contact(
    config: DomeContactConfig | None = None, layout: DomeLayout | None = None
) -> DomeContactState:
    """The state before any frame: no contact, no flags."""
    lay = layout or DomeLayout()
    n = lay.n_elements
    none = np.zeros(n, dtype=bool)
    return DomeContactState(
        config=config or DomeContactConfig(),
        layout=lay,
        element_normal_n=_zeros(n),
        centroid_displacement=_zeros(n, 2),
        stop_elements=none,
        evade_elements=none.copy(),
        centroid_change_m=_zeros(n),
        slip_elements=none.copy(),
    )


def update_dome_contact(state: DomeContactState, reading: OpticalDomeReading) -> DomeContactState:
    """Fold one dome reading into the state (s4 pin-status analysis plus slip by dr).

    Raises:
        ConfigError: the reading's element count differs from the layout's.
    """
    lay, cfg = state.layout, state.config
    n = lay.n_elements
    fn = np.asarray(reading.normal_force_n, dtype=float)
    if fn.shape != (n,):
        raise SensorError(f"reading has {fn.shape} element forces, the layout has {n} elements")
    if not reading.valid or (state.t is not None and reading.t == state.t):
        return state
    f_S = np.asarray(reading.element_force_S, dtype=float)
    u = np.asarray(reading.centroid_displacement, dtype=float)
    if not (np.all(np.isfinite(fn)) and np.all(np.isfinite(f_S)) and np.all(np.isfinite(u))):
        raise SensorError(
            f"dome reading {reading.frame!r} at t={reading.t} is marked valid but holds "
            "non-finite element forces or centroid shifts"
        )
    loaded = fn > cfg.contact_element_n
    in_contact = bool(np.any(loaded))
    total_normal = float(fn.sum())
    if in_contact:
        m = lay.n_S[loaded].T @ fn[loaded]
        normal = m / np.linalg.norm(m)
        max_el = int(np.argmax(fn))
    else:
        normal, max_el = np.zeros(3), -1
    was_loaded = state.element_normal_n > cfg.contact_element_n
    both = loaded & was_loaded if state.n_frames > 0 else np.zeros(n, dtype=bool)
    change = np.where(both, np.linalg.norm(u - state.centroid_displacement, axis=1), 0.0)
    slip = change > cfg.slip_centroid_change_m
    stop_el = fn > cfg.stop_element_n
    evade_el = fn > cfg.evade_element_n
    return replace(
        state,
        t=float(reading.t),
        n_frames=state.n_frames + 1,
        element_normal_n=fn.copy(),
        centroid_displacement=u.copy(),
        total_force_S=f_S.sum(axis=0),
        total_normal_n=total_normal,
        in_contact=in_contact,
        contact_p_S=lay.radius_m * normal,
        contact_normal_S=normal,
        max_element=max_el,
        stop_elements=stop_el,
        evade_elements=evade_el,
        stop_element=bool(np.any(stop_el)),
        evade_element=bool(np.any(evade_el)),
        stop_total=total_normal > cfg.stop_total_n,
        evade_total=total_normal > cfg.evade_total_n,
        centroid_change_m=change,
        slip_elements=slip,
        slipping=bool(np.any(slip)),
    )


def evade_velocity_W(state: DomeContactState, R_WS: ArrayLike, speed: float) -> FloatArray:
    """s4 Eq. 19: V_r = -|V_re| (alpha_Gk, beta_Gk, gamma_Gk), away from the most loaded element.

    Args:
        state: the estimator state (its ``max_element`` is k).
        R_WS: orientation of the sensor frame S in the workspace W, 3x3 (Eq. 18).
        speed: |V_re|, m/s, >= 0.

    Returns:
        The fingertip velocity in W, m/s (zero when no element is in contact).
    """
    if not (math.isfinite(speed) and speed >= 0):
        raise ConfigError(f"speed must be finite and >= 0 m/s, got {speed!r}")
    if state.max_element < 0:
        return np.zeros(3)
    return -speed * direction_cosines_W(state.layout, R_WS)[state.max_element]
