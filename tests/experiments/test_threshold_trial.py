"""s4 trials, short: the paper box is gripped below its crush force and twisted, the wood block
lifted and moved; the first touch tells them apart and measures their contact stiffness; the
paper's per-element thresholds crush the box (FACTS, s4)."""

from __future__ import annotations

import numpy as np
import pytest

from inhand.experiments.threshold.config import ThresholdRunConfig
from inhand.experiments.threshold.metrics import trial_metrics
from inhand.experiments.threshold.run import TrialSettings, run_threshold_trial
from inhand.experiments.threshold.world import build_s4_world

SHORT = TrialSettings(lift_m=0.008, forward_m=0.008, twist_deg=8.0, hold_s=0.2)


def _trial(name: str, seed: int = 0, threshold_on: str = "total") -> dict:
    cfg = ThresholdRunConfig(object_name=name, seed=seed, threshold_on=threshold_on)  # type: ignore[arg-type]
    obj = cfg.object()
    world = build_s4_world(obj, cfg.rngs()[1])
    trial = run_threshold_trial(world, cfg.controller_config(), SHORT)
    m = trial_metrics(trial, obj)
    m["failure"] = trial.failure
    return m


def test_paper_box_is_felt_soft_gripped_below_its_crush_force_and_twisted() -> None:
    m = _trial("paper-box")
    assert m["failure"] == ""
    assert m["hardness"] == "soft" and m["hardness_correct"]
    assert m["contact_stiffness_est_n_per_m"] == pytest.approx(
        m["contact_stiffness_true_n_per_m"], rel=0.25
    )
    assert not m["crushed"] and m["peak_force_n"] < m["crush_force_n"]
    assert m["completed"] and not m["dropped"]
    assert m["object_lift_mm"] > 6.0
    assert m["object_rotation_deg"] > 6.0  # twisted (plus the hand's tilt)


def test_wood_block_is_felt_hard_lifted_and_moved() -> None:
    m = _trial("wood-block")
    assert m["failure"] == ""
    assert m["hardness"] == "hard" and m["hardness_correct"]
    assert m["contact_stiffness_est_n_per_m"] == pytest.approx(
        m["contact_stiffness_true_n_per_m"], rel=0.25
    )
    assert m["completed"] and not m["dropped"]
    assert m["object_lift_mm"] > 6.0


def test_per_element_thresholds_crush_the_paper_box() -> None:
    """s4's reading (F1 on each element): the dome spreads the load, the largest element carries
    about a fifth of it, so the total passes the 1.5 N crush force before any element reaches
    0.5 N."""
    m = _trial("paper-box", threshold_on="element")
    assert m["crushed"]
    assert np.isfinite(m["f1_max_element_to_total"]) and m["f1_max_element_to_total"] < 0.35
