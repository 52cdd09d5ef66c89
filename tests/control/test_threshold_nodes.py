"""The s4 sensor and finger controllers on hand-made dome frames: which force each threshold
reads, slip by centroid change and by creep speed, Eq. 19's evade direction, the grip's dF per
progress time."""

from __future__ import annotations

import numpy as np
import pytest

from inhand.control.threshold_config import ThresholdConfig
from inhand.control.threshold_nodes import (
    FingerController,
    NormalForceRequest,
    PinStatusRequest,
    TactileSensorController,
)
from inhand.models.arms.s4_arm_robot import OPEN_POSE, s4_kinematics
from inhand.sensors.dome_layout import DomeLayout
from inhand.sensors.readings import OpticalDomeReading

LAYOUT = DomeLayout()
N = LAYOUT.n_elements


def frame(
    t: float,
    loads: dict[int, float],
    *,
    centroid_m: float = 0.0,
    slip_speed: float = 0.0,
) -> OpticalDomeReading:
    """A frame with normal loads (N) on the given elements, pressing along -n_k."""
    fn = np.zeros(N)
    for k, v in loads.items():
        fn[k] = v
    f_S = -fn[:, None] * LAYOUT.n_S
    u = np.zeros((N, 2))
    u[fn > 0, 0] = centroid_m
    speed = np.where(fn > 0, slip_speed, 0.0)
    return OpticalDomeReading(
        t=t,
        element_force_S=f_S,
        normal_force_n=fn,
        shear_force_K=np.zeros((N, 2)),
        grey_value=fn * 1000,
        centroid_displacement=u,
        saturated=np.zeros(N, dtype=bool),
        slip_speed_m_s=speed,
    )


SPREAD = {0: 0.2, 1: 0.15, 2: 0.15, 3: 0.15, 4: 0.15}  # 0.8 N over five elements


@pytest.mark.parametrize(("mode", "stop"), [("total", True), ("element", False)])
def test_stop_reads_the_total_or_the_largest_element(mode: str, stop: bool) -> None:
    """0.8 N spread over five elements (largest 0.2 N): above F1 = 0.5 N on the total, not on
    any element."""
    sc = TactileSensorController(("f1",), LAYOUT, ThresholdConfig(threshold_on=mode))  # type: ignore[arg-type]
    sc.ingest("f1", frame(0.0, SPREAD))
    fb = sc.pin_status(PinStatusRequest("f1"))
    assert bool(np.any(fb.status >= 1)) is stop
    total = sc.normal_forces(NormalForceRequest("f1")).total_normal_n
    # the resultant along the contact normal: the tilted rim elements count less than 0.8 N
    assert 0.7 < total <= 0.8


def test_evade_above_f2_and_the_most_loaded_element() -> None:
    sc = TactileSensorController(("f1",), LAYOUT, ThresholdConfig())
    sc.ingest("f1", frame(0.0, {5: 1.0, 6: 1.2}))
    fb = sc.pin_status(PinStatusRequest("f1"))
    forces = sc.normal_forces(NormalForceRequest("f1"))
    assert np.all(fb.status == 2)
    assert forces.max_element == 6
    np.testing.assert_allclose(forces.direction_S, LAYOUT.n_S[6])


def test_slip_by_centroid_change_and_by_creep_speed() -> None:
    cfg = ThresholdConfig()
    sc = TactileSensorController(("f1",), LAYOUT, cfg)
    sc.ingest("f1", frame(0.0, SPREAD))
    sc.ingest("f1", frame(0.025, SPREAD, centroid_m=0.003e-3))  # below dr
    assert not sc.pin_status(PinStatusRequest("f1")).slipping
    sc.ingest("f1", frame(0.05, SPREAD, centroid_m=0.009e-3))  # a 6 um change > dr = 4 um
    assert sc.pin_status(PinStatusRequest("f1")).slipping
    sc.ingest("f1", frame(0.075, SPREAD, centroid_m=0.009e-3))  # steady: no change ...
    assert not sc.pin_status(PinStatusRequest("f1")).slipping
    sc.ingest("f1", frame(0.1, SPREAD, centroid_m=0.009e-3, slip_speed=2e-3))  # ... but creep
    fb = sc.pin_status(PinStatusRequest("f1"))
    assert fb.slipping and fb.max_slip_speed_m_s == pytest.approx(2e-3)


def _finger(cfg: ThresholdConfig) -> tuple[TactileSensorController, FingerController]:
    sc = TactileSensorController(("f1", "f2"), LAYOUT, cfg)
    fc = FingerController("f1", s4_kinematics(), sc, cfg)
    q = np.array(OPEN_POSE, dtype=float)
    fc.set_posture(q)
    return sc, fc


def test_eq19_evades_away_from_the_most_loaded_element() -> None:
    cfg = ThresholdConfig()
    sc, fc = _finger(cfg)
    sc.ingest("f1", frame(0.0, {0: 2.0}))  # the pole: the dome's axis z_S
    fc.analyze_pins()
    assert fc.motion.evade
    v = fc.touch_velocity(np.array([1.0, 0.0, 0.0]))
    R_BS = fc.kin.R_BS("f1", np.array(OPEN_POSE, dtype=float))
    np.testing.assert_allclose(v, -cfg.evade_speed_m_s * R_BS[:, 2], atol=1e-15)
    # finger 1's dome points along +x_B at the open pose: evading moves it back along -x_B
    assert v[0] == pytest.approx(-cfg.evade_speed_m_s)


def test_grip_rises_by_df_once_per_progress_time_and_repushes() -> None:
    cfg = ThresholdConfig()
    sc, fc = _finger(cfg)
    grip = cfg.hard
    fc.motion.grip_n = grip.grip_n
    fc.contact_stiffness_n_per_m = 2000.0
    inward = np.array([1.0, 0.0, 0.0])
    raised = []
    for i in range(12):  # slip in every 25 ms frame for 0.3 s
        t = 0.025 * i
        sc.ingest("f1", frame(t, {0: 0.5}, centroid_m=(i % 2) * 0.01e-3))
        fc.analyze_pins()
        v = fc.grip_velocity(inward, grip, t, slip_raises=True)
        raised.append(fc.motion.grip_n)
    steps = np.flatnonzero(np.diff(raised) > 0)
    assert np.allclose(np.diff(raised)[steps], grip.increment_n)
    assert np.all(np.diff(steps) * 0.025 >= cfg.progress_time_s - 1e-9)
    assert v[0] > 0  # below the raised target: re-push inward, at most v_p
    assert float(np.linalg.norm(v)) <= grip.repush_speed_m_s + 1e-12
