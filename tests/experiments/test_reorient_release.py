"""The hand-over is let go at the grasp time limit only when every finger touches."""

from __future__ import annotations

import dataclasses

import pytest

from inhand.control.grasp_acquisition import GraspConfig
from inhand.experiments.handover import HandoverConfig
from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.reorient.run import run_trial

#: A grasp that touches with every finger by about 1.2 s but can never meet a 1 uN tolerance.
NEVER_SETTLES = ReorientExperimentConfig(
    angle_deg=3.0,
    handover=HandoverConfig(grasp_time_limit_s=2.5),
    grasp=GraspConfig(force_tolerance_n=1e-6),
)


def test_an_unsettled_grasp_touching_everywhere_is_let_go_and_judged_by_the_release():
    outcome = run_trial(NEVER_SETTLES)
    phases = outcome.recorder.strings("phase")
    assert phases.count("grasp") == pytest.approx(250, abs=1)  # ran to the limit, no HOLDING
    assert "holding" not in [s for s, p in zip(outcome.recorder.strings("status"), phases,
                                                strict=True) if p == "grasp"]  # fmt: skip
    assert {"settle", "rotate", "hold"} <= set(phases)
    m = outcome.result.metrics
    assert m["grasp_settled"] is False
    assert m["dropped"] is False
    # the released grasp holds and turns the object (small rotations undershoot: 2.3 of 3 deg)
    assert 0.5 * 3.0 <= m["achieved_angle_deg"] <= 1.2 * 3.0, outcome.result.failure_reason


def test_without_the_fallback_the_same_grasp_fails_naming_the_touching_fingers():
    outcome = run_trial(
        dataclasses.replace(
            NEVER_SETTLES,
            handover=HandoverConfig(grasp_time_limit_s=2.5, release_at_time_limit=False),
        )
    )
    assert outcome.result.status == "failed"
    assert "no settled grasp within 2.5 s (4 of 4 fingers touching" in (
        outcome.result.failure_reason
    )
    assert set(outcome.recorder.strings("phase")) == {"grasp"}


def test_a_grasp_that_has_not_touched_everywhere_is_never_let_go():
    outcome = run_trial(
        dataclasses.replace(NEVER_SETTLES, handover=HandoverConfig(grasp_time_limit_s=0.3))
    )
    assert outcome.result.status == "failed"
    assert "no settled grasp within 0.3 s (0 of 4 fingers touching" in (
        outcome.result.failure_reason
    )
    assert set(outcome.recorder.strings("phase")) == {"grasp"}
