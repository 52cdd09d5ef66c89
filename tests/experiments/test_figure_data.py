"""The data behind the sensing figures and tables: signs and units that could slip back."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from inhand.experiments.sensing.pose_config import AXES
from inhand.experiments.sensing.pose_filter import _axis_table
from inhand.experiments.sensing.tactile_probe import probe_errors_mm
from inhand.viz.haptic import ESTIMATE_NAMES
from inhand.viz.tactile import MARK_NAMES


def test_pose_filter_table_is_in_mm_and_deg_like_its_plot() -> None:
    one = {k: 0.05 if k.endswith("_cm") else 0.01 for k in AXES}  # 0.05 cm = 0.5 mm
    metrics = {
        "raw_std": one, "filtered_std": {k: v / 4 for k, v in one.items()},
        "reduction": dict.fromkeys(AXES, 4.0), "raw_mean_error": one, "fast_sensor_std": {},
    }  # fmt: skip
    title, header, rows = _axis_table(metrics)
    assert "mm" in title and len(header) == len(rows[0])
    by_axis = {r[0]: r for r in rows}
    assert by_axis["x [mm]"][1] == "0.5"  # raw std, cm -> mm
    assert by_axis["x [mm]"][4] == "0.52"  # s2 Table I's 0.052 cm
    assert by_axis["roll [deg]"][1] == "0.01"  # angles stay in degrees
    assert set(by_axis) == {"x [mm]", "y [mm]", "z [mm]", "roll [deg]", "pitch [deg]", "yaw [deg]"}


def test_probe_errors_are_computed_minus_true_in_mm() -> None:
    true_P = np.array([[0.001, 0.0], [0.002, 0.0]])
    rec = SimpleNamespace(
        true_P=true_P, cog_P={"foam spreading": true_P + np.array([0.0005, 0.003])}
    )
    errors = probe_errors_mm(rec)  # type: ignore[arg-type]  # only the two fields it reads
    assert errors["foam spreading"] == pytest.approx([0.5, 0.5])  # ahead of the probe: positive


def test_every_mark_and_estimate_has_a_name_in_the_legend() -> None:
    assert {"true", "cog"} <= MARK_NAMES.keys()
    assert {"hand1", "hand2", "fused"} <= ESTIMATE_NAMES.keys()
