"""The s2 trial on the simulated KUKA pair: a rotation settles; a push too large drops cleanly."""

from __future__ import annotations

import dataclasses

import pytest

from inhand.errors import ConfigError
from inhand.experiments.visuotactile.config import VisuotactileRunConfig, random_s2_object
from inhand.experiments.visuotactile.metrics import trial_metrics
from inhand.experiments.visuotactile.run import PUSH_HOLD, run_trial, targets_for


def test_a_30_deg_turn_about_z_settles_within_a_third_of_a_degree() -> None:
    trial = run_trial(VisuotactileRunConfig(phase="rotate-z", target_s=5.0))
    m = trial_metrics(trial)
    assert not m["dropped"] and m["targets_completed"] == 2
    turn = m["per_target"][1]
    assert turn["target"] == "rotate z"
    assert turn["orientation_error_deg"] < 0.3
    assert turn["position_error_mm"] < 1.5
    assert turn["settling_time_s"] < 5.0
    assert m["force_rms_error_n"] < 1.5 and m["max_slip_mm"] < 2.0


def test_a_push_beyond_the_grip_ends_as_dropped_not_as_an_exception() -> None:
    trial = run_trial(VisuotactileRunConfig(phase="grasp", push_n=80.0, target_s=4.0))
    m = trial_metrics(trial)
    assert m["dropped"] and m["recovery_time_s"] is None
    assert trial.failure.startswith("dropped")


def test_the_push_is_held_in_the_air_after_the_first_goal() -> None:
    names = [t.name for t in targets_for(VisuotactileRunConfig(phase="translate", push_n=10.0))]
    assert names == ["lift z", PUSH_HOLD, "move x", "move x, y"]
    assert [t.name for t in targets_for(VisuotactileRunConfig(phase="grasp"))] == []


def test_random_objects_are_seeded_and_inside_their_ranges() -> None:
    import numpy as np

    a = random_s2_object(np.random.default_rng(5))
    assert a == random_s2_object(np.random.default_rng(5))
    assert 0.05 <= a.size[0] <= 0.09 and 0.1 <= a.mass <= 0.3 and 0.7 <= a.friction <= 1.2


def test_bad_settings_name_the_value() -> None:
    with pytest.raises(ConfigError, match="phase"):
        VisuotactileRunConfig(phase="spin")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="unknown object 'ball'"):
        VisuotactileRunConfig(object_name="ball")
    with pytest.raises(ConfigError, match=r"egg.*ellipsoid"):
        VisuotactileRunConfig(object_name="egg")
    with pytest.raises(ConfigError, match="camera_rate_hz 1000"):
        VisuotactileRunConfig(camera_rate_hz=1000.0)
    with pytest.raises(ConfigError, match="vision_loss_s"):
        dataclasses.replace(VisuotactileRunConfig(), vision_loss_s=10.0)


def test_settling_is_infinite_when_the_error_never_stays_in_its_band() -> None:
    import math

    import numpy as np

    from inhand.experiments.visuotactile.metrics import _settle_time

    t = np.linspace(0.0, 1.0, 11)
    assert _settle_time(t, np.array([5.0] * 5 + [0.1] * 6), 1.0) == pytest.approx(0.5)
    assert _settle_time(t, np.array([0.1] * 10 + [5.0]), 1.0) == math.inf
    from inhand.experiments.visuotactile.metrics import trial_metrics
    from inhand.experiments.visuotactile.run import Trial

    trial = Trial(VisuotactileRunConfig(target_s=1.0), grasped_at_s=0.0)
    trial.target_starts = [(0.0, "lift z"), (1.0, "move x")]
    for k in range(200):  # the first target settles at once, the second never
        t = 0.01 * k
        trial.rows.record({"t": t, "e_mm": 0.1 if t < 1.0 else 5.0 + (k % 2),
                           "erot_deg": 0.01})  # fmt: skip
    m = trial_metrics(trial)
    assert m["max_settling_time_s"] == math.inf  # not hidden behind the settled first target


def test_slip_is_the_objects_drift_on_the_pad_and_the_integrated_speed() -> None:
    from inhand.experiments.visuotactile.metrics import _columns, _slip_mm
    from inhand.experiments.visuotactile.run import Trial

    trial = Trial(VisuotactileRunConfig(), grasped_at_s=0.0)
    for k in range(11):  # 1 s: the object drifts 3 mm along the pad's x; slides at 2 mm/s
        trial.rows.record({"t": 0.1 * k, "pad1_x_mm": 0.3 * k, "pad1_y_mm": 0.0,
                           "slip1_mm_s": 2.0})  # fmt: skip
    net, path = _slip_mm(trial, _columns(trial))
    assert net == pytest.approx(3.0) and path == pytest.approx(2.0)
