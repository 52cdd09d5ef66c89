"""What rotation.png and forces.png draw, read from the figure data they were made from; the
rows' units and the goal-missed reason."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.reorient.metrics import (
    SUCCESS_OFF_AXIS_DEG,
    ReorientMetrics,
    goal_missed_reason,
)
from inhand.experiments.reorient.outputs import (
    forces_figure,
    rotation_figure,
    success_band_deg,
    write_outputs,
)
from inhand.experiments.reorient.run import TrialOutcome, run_trial
from inhand.viz.plots import plot_rotation

GAMMA_DEG = -3.0
CONFIG = ReorientExperimentConfig(
    axis_W=(1.0, 1.0, 0.0), angle_deg=GAMMA_DEG, rotation_time_limit_s=2.0
)


@pytest.fixture(scope="module")
def negative() -> TrialOutcome:
    """A short trial commanded to turn the negative way about (1, 1, 0)."""
    return run_trial(CONFIG)


def test_rotation_figure_draws_the_signed_command_the_band_and_the_off_axis_limit(
    negative: TrialOutcome, tmp_path: Path
) -> None:
    fig = rotation_figure(negative)
    assert fig is not None
    phase = np.array(negative.recorder.strings("phase"))
    rot = phase == "rotate"
    commanded = fig.series_deg["commanded"][rot]
    # the command follows gamma's sign from 0 to about gamma, never the positive way
    assert np.all(commanded <= 1e-9)
    assert commanded[-1] == pytest.approx(GAMMA_DEG, abs=0.1)
    assert np.all(np.diff(commanded) <= 1e-9)
    assert fig.series_deg["estimated (touch odometry)"][rot][-1] < 0
    assert fig.goal_deg == GAMMA_DEG
    # the band is the success criterion's 80-120 % of gamma, whatever gamma's sign
    assert fig.band_deg == pytest.approx((1.2 * GAMMA_DEG, 0.8 * GAMMA_DEG))
    assert fig.off_axis_limit_deg == SUCCESS_OFF_AXIS_DEG == 10.0
    assert fig.judged_at_s == pytest.approx(negative.recorder.column("t")[rot][-1])
    # the title names the run
    for part in ("allegro", "cube_50", "axis u = (1, 1, 0),", "gamma = -3 deg"):
        assert part in fig.title, part
    # what was drawn is what the figure data says
    assert plot_rotation(fig, tmp_path / "r.png") is fig


def test_success_band_is_ordered_low_to_high_for_either_sign() -> None:
    assert success_band_deg(35.0) == pytest.approx((28.0, 42.0))
    assert success_band_deg(-20.0) == pytest.approx((-24.0, -16.0))


def test_forces_figure_shows_each_finger_its_own_target(negative: TrialOutcome) -> None:
    fig = forces_figure(negative)
    assert set(fig.targets_n) == set(fig.forces_n) == {"index", "middle", "ring", "thumb"}
    assert fig.f_nominal_n == CONFIG.controller.keeping.f_desired_n
    rot = np.array(negative.recorder.strings("phase")) == "rotate"
    # balanced targets differ from the nominal f_d (the thumb opposes three fingers)
    thumb = np.nanmean(fig.targets_n["thumb"][rot])
    index = np.nanmean(fig.targets_n["index"][rot])
    assert thumb > fig.f_nominal_n > index
    assert [p for p, _ in fig.phases] == ["grasp", "settle", "rotate", "hold"]


def test_the_rows_carry_one_unit_per_quantity_and_no_angle_before_the_rotation(
    negative: TrialOutcome, tmp_path: Path
) -> None:
    assert write_outputs(negative, tmp_path) == ["trajectory.npz", "forces.png", "rotation.png"]
    with np.load(tmp_path / "trajectory.npz") as npz:
        keys = set(npz.files)
        phase = npz["phase"]
        achieved = npz["achieved_deg"]
        before = np.isin(phase, ["grasp", "settle"])
        assert np.all(np.isnan(achieved[before])) and np.all(np.isnan(npz["off_axis_deg"][before]))
        assert np.all(np.isfinite(achieved[~before]))
        rot = phase == "rotate"
        # the estimate and the command are in degrees like the truth beside them
        assert abs(npz["commanded_angle_deg"][rot][-1] - GAMMA_DEG) < 0.1
    assert not {k for k in keys if k.endswith("_rad") and "angle" in k}
    assert {"q_command_rad", "q_measured_rad", "estimated_off_axis_deg"} <= keys
    m = negative.result.metrics
    assert m["achieved_angle_end_of_rotation_deg"] == m["achieved_angle_deg"]
    assert m["achieved_angle_deg"] == pytest.approx(float(achieved[rot][-1]))
    assert m["achieved_angle_after_hold_deg"] == pytest.approx(float(achieved[-1]))


def _metrics(achieved: float, off_axis: float, dropped: bool = False) -> ReorientMetrics:
    nan = float("nan")
    return ReorientMetrics(
        commanded_angle_deg=35.0, achieved_angle_deg=achieved,
        achieved_angle_end_of_rotation_deg=achieved, achieved_angle_after_hold_deg=achieved,
        off_axis_deg=off_axis, off_axis_after_hold_deg=off_axis, dropped=dropped, broken=False,
        force_rms_error_n=nan, force_rms_error_nominal_n=nan, estimated_angle_deg=nan,
        odometry_angle_deg=nan, surface_normal_angle_deg=nan, estimate_flagged=False,
        rotation_rate_deg_s=nan, peak_force_n=nan, max_slip_mm=nan, sim_time_s=nan,
        wall_time_s=nan, rotation_time_s=nan, controller_status="done", grasp_settled=True,
        achieved_fraction=achieved / 35.0, success=False,
    )  # fmt: skip


def test_goal_missed_names_the_limit_broken_and_the_ones_kept() -> None:
    assert goal_missed_reason(_metrics(35.8, 13.4)) == (
        "goal missed: off-axis 13.4 deg > 10 deg (achieved 35.8 of 35 deg, within 80-120 %)"
    )
    assert goal_missed_reason(_metrics(20.0, 2.0)) == (
        "goal missed: achieved 20.0 of 35 deg = 57 %, outside 80-120 % (off-axis 2.0 deg <= 10 deg)"
    )
    both = goal_missed_reason(_metrics(20.0, 12.0, dropped=True))
    assert both.startswith("goal missed: achieved 20.0 of 35 deg = 57 %, outside 80-120 %; ")
    assert "off-axis 12.0 deg > 10 deg" in both and "dropped" in both and "(" not in both


def test_the_run_reports_the_goal_missed_reason(negative: TrialOutcome) -> None:
    """The short trial turns less than 80 % of gamma: its outcome (what results.json and the
    terminal say) names that limit, not just "criteria missed"."""
    from inhand.experiments.reorient.experiment import trial_outcome

    m = negative.result.metrics
    assert not m["success"] and m["achieved_fraction"] < 0.8
    reason = trial_outcome(negative).failure_reason
    assert reason == goal_missed_reason(negative.metrics)  # type: ignore[arg-type]
    assert reason.startswith(f"goal missed: achieved {m['achieved_angle_deg']:.1f} of -3 deg")
    assert "outside 80-120 %" in reason
