"""STOP / EVADE thresholds, slip by centroid change, total force and contact location."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from inhand.errors import ConfigError, SensorError
from inhand.estimation.dome_contact import (
    DomeContactConfig,
    evade_velocity_W,
    initial_dome_contact,
    update_dome_contact,
)
from inhand.sensors.dome_layout import DomeLayout
from inhand.sensors.readings import OpticalDomeReading

LAYOUT = DomeLayout()
N = LAYOUT.n_elements


def reading(
    t: float,
    fn: dict[int, float],
    u: dict[int, tuple[float, float]] | None = None,
    *,
    valid: bool = True,
) -> OpticalDomeReading:
    """A synthetic reading: normal forces per element, centroids (m), shear zero."""
    normal = np.zeros(N)
    for k, v in fn.items():
        normal[k] = v
    cd = np.zeros((N, 2))
    for k, v in (u or {}).items():
        cd[k] = v
    f_K = np.column_stack([np.zeros((N, 2)), -normal])
    return OpticalDomeReading(
        t=t,
        valid=valid,
        element_force_S=LAYOUT.from_element_frames(f_K),
        normal_force_n=normal,
        shear_force_K=np.zeros((N, 2)),
        grey_value=normal * 1e4,
        centroid_displacement=cd,
    )


def test_per_element_thresholds_f1_f2() -> None:
    s0 = initial_dome_contact()
    s = update_dome_contact(s0, reading(0.0, {5: 0.6}))
    assert s.stop_element and not s.evade_element
    assert s.stop_elements.tolist() == [k == 5 for k in range(N)]
    s = update_dome_contact(s0, reading(0.0, {5: 1.9}))
    assert s.stop_element and s.evade_element and s.evade
    s = update_dome_contact(s0, reading(0.0, {5: 0.45}))
    assert not s.stop_element and not s.stop


def test_a_spread_contact_trips_only_the_total_threshold() -> None:
    """Ten elements at 0.3 N: no element reaches F1, the 3 N total passes F2 (FACTS s4)."""
    s = update_dome_contact(initial_dome_contact(), reading(0.0, dict.fromkeys(range(10), 0.3)))
    assert not s.stop_element and not s.evade_element
    assert s.total_normal_n == pytest.approx(3.0)
    assert s.stop_total and s.evade_total and s.stop and s.evade


def test_slip_is_a_centroid_change_above_dr_on_a_loaded_element() -> None:
    s = update_dome_contact(initial_dome_contact(), reading(0.0, {3: 0.3}, {3: (1e-6, 0.0)}))
    assert not s.slipping  # the first frame has nothing to compare with
    moved = update_dome_contact(s, reading(0.04, {3: 0.3}, {3: (1e-6, 5e-6)}))
    assert moved.slipping and moved.slip_elements[3]
    assert moved.centroid_change_m[3] == pytest.approx(5e-6)
    still = update_dome_contact(s, reading(0.04, {3: 0.3}, {3: (1e-6, 3.5e-6)}))
    assert not still.slipping  # 3.5 um < dr = 4 um
    onset = update_dome_contact(
        s, reading(0.04, {3: 0.3, 9: 0.3}, {3: (1e-6, 0.0), 9: (2e-5, 0.0)})
    )
    assert not onset.slipping  # element 9 just touched: its centroid appearing is not slip


def test_repeated_or_invalid_frames_leave_the_state() -> None:
    s = update_dome_contact(initial_dome_contact(), reading(0.0, {3: 0.3}))
    assert update_dome_contact(s, reading(0.0, {3: 2.0})) is s
    assert update_dome_contact(s, reading(0.1, {3: 2.0}, valid=False)) is s
    bad = reading(0.1, {3: 2.0})
    bad.normal_force_n[3] = np.nan
    with pytest.raises(SensorError, match="non-finite"):
        update_dome_contact(s, bad)
    with pytest.raises(SensorError, match="elements"):
        update_dome_contact(s, OpticalDomeReading(
            t=1.0, element_force_S=np.zeros((3, 3)), normal_force_n=np.zeros(3),
            shear_force_K=np.zeros((3, 2)), grey_value=np.zeros(3),
            centroid_displacement=np.zeros((3, 2)),
        ))  # fmt: skip


def test_total_force_and_contact_location() -> None:
    s = update_dome_contact(initial_dome_contact(), reading(0.0, {12: 0.8}))
    np.testing.assert_allclose(s.total_force_S, -0.8 * LAYOUT.n_S[12], atol=1e-12)
    np.testing.assert_allclose(s.contact_p_S, LAYOUT.p_S[12], atol=1e-12)
    assert s.max_element == 12
    # two neighbours on ring 1, loaded 1:1, put the contact on the bisecting meridian
    s = update_dome_contact(initial_dome_contact(), reading(0.0, {1: 0.5, 2: 0.5}))
    mid = LAYOUT.n_S[1] + LAYOUT.n_S[2]
    np.testing.assert_allclose(s.contact_normal_S, mid / np.linalg.norm(mid), atol=1e-12)
    none = update_dome_contact(initial_dome_contact(), reading(0.0, {}))
    assert not none.in_contact and none.max_element == -1
    assert np.all(none.contact_normal_S == 0.0)


def test_evade_velocity_is_eq19() -> None:
    R_WS = Rotation.from_rotvec([0.2, 0.9, -0.4]).as_matrix()
    s = update_dome_contact(initial_dome_contact(), reading(0.0, {7: 0.3, 20: 2.0}))
    v = evade_velocity_W(s, R_WS, 0.002)
    np.testing.assert_allclose(v, -0.002 * R_WS @ LAYOUT.n_S[20], atol=1e-15)
    assert np.all(evade_velocity_W(initial_dome_contact(), R_WS, 0.002) == 0.0)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"stop_element_n": 2.0, "evade_element_n": 1.8},
        {"stop_total_n": 1.8, "evade_total_n": 1.8},
        {"slip_centroid_change_m": 0.0},
        {"contact_element_n": float("nan")},
    ],
)
def test_bad_configs_are_refused(kwargs: dict) -> None:
    with pytest.raises(ConfigError):
        DomeContactConfig(**kwargs)
