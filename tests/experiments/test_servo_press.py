"""The servo-torque force estimate and the stiffness fit against MuJoCo's contact force: the
Allegro's index (kp 10 N m/rad) pressed by position targets into a fixed box.

Tolerances come from the measurement (sensor seeds 0, 1, 2; index, middle, thumb):
- without current noise the estimate missed the box's force by <= 0.017 N on the index
  (0.61-3.2 N; the contact point's shift by the 0.13-0.5 mm penetration and what friction
  remains) and <= 0.047 N on the thumb, which carries 0.5-1.2 N of friction;
- with the default 5 mA current noise averaged over 10 readings (0.8 mN m per joint, about
  0.03 N through the Jacobian) it missed by <= 0.073 N, at most 7 % (at the smallest force);
- k fitted on the 1-3 mm presses predicted the 4 and 5 mm presses' normal force 0.6-3.2 % low
  (the contact stiffens with depth).
The bounds below sit about 1.5x above those figures.
"""

from __future__ import annotations

import numpy as np
import pytest

from inhand.estimation.tip_stiffness import fit_tip_stiffness
from inhand.experiments.sensing.servo_press import (
    PressRig,
    PressRow,
    ServoPressConfig,
    build_press_rig,
    press,
)
from inhand.kinematics.chain import point_jacobian
from inhand.models.registry import get_hand
from inhand.spatial.rotations import orthonormal_basis

ROBOT = get_hand("allegro")


def _run(**kw: object) -> tuple[PressRig, tuple[PressRow, ...]]:
    cfg = ServoPressConfig(**kw)  # type: ignore[arg-type]
    rig = build_press_rig(ROBOT, cfg, np.random.default_rng(0))
    return rig, press(rig, cfg)


@pytest.fixture(scope="module")
def index_noisy() -> tuple[PressRig, tuple[PressRow, ...]]:
    return _run(finger="index")


def _errors(rows: tuple[PressRow, ...]) -> tuple[np.ndarray, np.ndarray]:
    err = np.array([np.linalg.norm(r.push_est_W - r.push_true_W) for r in rows])
    return err, np.array([np.linalg.norm(r.push_true_W) for r in rows])


def test_without_current_noise_the_estimate_is_the_contact_force_within_its_model_error() -> None:
    _, rows = _run(finger="index", current_noise_std_a=0.0)
    err, mag = _errors(rows)
    assert mag[0] > 0.5 and mag[-1] > 3.0  # presses of 1-5 mm make 0.6-3.2 N
    assert np.all(err <= 0.025 + 0.01 * mag), err
    assert not any(r.saturated for r in rows)


def test_with_the_default_current_noise_the_estimate_stays_within_0p05_n_plus_3_percent(
    index_noisy: tuple[PressRig, tuple[PressRow, ...]],
) -> None:
    _, rows = index_noisy
    err, mag = _errors(rows)
    assert np.all(err <= 0.05 + 0.03 * mag), err
    assert np.all(np.diff(mag) > 0.3)  # deeper targets push harder


def test_the_thumb_with_friction_on_its_pad_is_estimated_at_its_contact_point() -> None:
    _, rows = _run(finger="thumb", current_noise_std_a=0.0)
    err, mag = _errors(rows)
    assert np.all(err <= 0.07 + 0.01 * mag), err


def test_k_from_the_shallow_presses_predicts_the_deeper_ones_and_is_servo_plus_contact(
    index_noisy: tuple[PressRig, tuple[PressRow, ...]],
) -> None:
    rig, rows = index_noisy
    R = orthonormal_basis(rig.n_W)  # the press frame: z along the face's inward normal
    d = np.array([R.T @ (r.depth_m * rig.n_W) for r in rows])
    f = np.array([R.T @ r.push_est_W for r in rows])
    fit = fit_tip_stiffness(d[:3], f[:3])
    assert fit.identified.tolist() == [False, False, True] and fit.r_squared > 0.999
    k = float(fit.k_m_per_n[2])
    for i in (3, 4):
        predicted, true = fit.force_n(d[i])[2], float(rows[i].push_true_W @ rig.n_W)
        assert abs(predicted - true) <= 0.05 * true, (rows[i].depth_m, predicted, true)
    # FACTS: the servo's compliance in series with the contact's. The servo part along n is
    # n^T J J^T n / kp; the contact part is the tip's real penetration per newton.
    f_ = rig.finger
    J = point_jacobian(f_.chain, rig.q_touch[list(f_.joint_indices)], f_.tip_center_L)
    servo = float(rig.n_W @ J @ J.T @ rig.n_W) / rig.hand.servo_stiffness_nm_per_rad
    contact = rows[-1].penetration_m / float(rows[-1].push_true_W @ rig.n_W)
    assert 0.7 * k < servo < k  # measured: 1.41 of 1.60 mm/N
    assert k == pytest.approx(servo + contact, rel=0.05)  # measured 2 %
