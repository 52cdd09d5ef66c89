"""s3 on the LEAP-like hand: the cup is closed on without touch sensing, k is identified, it is
carried through its waypoints without crushing or dropping, and the method squeezes less than
the baseline in the same run."""

from __future__ import annotations

import numpy as np
import pytest

from inhand.experiments.rigidity.config import RigidityRunConfig
from inhand.experiments.rigidity.metrics import trial_metrics
from inhand.experiments.rigidity.run import Trial, run_pair


@pytest.fixture(scope="module")
def cup() -> tuple[Trial, Trial | None]:
    return run_pair(RigidityRunConfig(task="cup", fill="empty", waypoints=2))


def test_the_empty_cup_is_carried_through_its_waypoints(cup: tuple[Trial, Trial | None]) -> None:
    method = trial_metrics(cup[0])
    assert cup[0].failure == ""
    assert not method["crushed"] and not method["dropped"] and method["path_completed"]
    assert method["peak_force_n"] < 1.5  # the cup's crush force
    assert method["max_tracking_error_mm"] < 1.0
    # time between waypoints: 10 mm at 4 mm/s is 2.5 s of reference
    assert all(1.5 < dt < 4.0 for dt in method["time_between_waypoints_s"])


def test_the_press_test_identifies_a_plausible_k(cup: tuple[Trial, Trial | None]) -> None:
    k_mm_per_n = cup[0].k_m_per_n[:, 0] * 1e3
    # servo (kp 3 through the finger Jacobian) in series with the pad: a few mm/N (FACTS s3)
    assert np.all((k_mm_per_n > 1.0) & (k_mm_per_n < 15.0)), k_mm_per_n


def test_the_servo_force_estimate_follows_the_true_forces(cup: tuple[Trial, Trial | None]) -> None:
    rows = cup[0].rows
    est, true = rows.column("ctl_push_n"), rows.column("contact_force_n")
    # along the estimated normals vs the true magnitude: within 0.15 N in the median
    assert float(np.median(np.abs(est - true))) < 0.15


def test_the_method_squeezes_less_than_the_baseline(cup: tuple[Trial, Trial | None]) -> None:
    method, baseline = cup
    assert baseline is not None
    assert method.peak_force_n < baseline.peak_force_n
