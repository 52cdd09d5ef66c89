"""A sweep's pieces without a simulator: settings by dotted name, values parsed to their types,
the grid, success rates with Wilson intervals, the streamed table and what the figure draws."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from inhand.control.circular_reorientation import FeedbackMode
from inhand.errors import ConfigError
from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.results import wilson_interval
from inhand.experiments.sweep.fields import field_hint, leaf_fields, parse_value, replace_path
from inhand.experiments.sweep.figure import sweep_figure
from inhand.experiments.sweep.grid import (
    MAX_GRID_POINTS,
    SweepParam,
    grid_points,
    marginal_rates,
    split_param_option,
    success_rate,
)
from inhand.experiments.sweep.tables import RowFiles, parquet_available
from inhand.viz.sweep import draw_sweep

CFG = ReorientExperimentConfig


def test_a_nested_setting_is_found_by_its_dotted_name_with_its_type() -> None:
    assert field_hint(CFG, "controller.speed.step_deg") is float
    assert field_hint(CFG, "controller.feedback") is FeedbackMode
    assert "controller.stopping.reach_patience_ticks" in leaf_fields(CFG)
    assert "controller" not in leaf_fields(CFG)  # groups are expanded


@pytest.mark.parametrize(
    ("path", "words"),
    [
        ("controller.nosuch", ["ReorientConfig", "'nosuch'", "orientation_weight"]),
        ("controller.speed", ["group", "controller.speed.step_deg"]),
        ("angle_deg.x", ["'angle_deg' is one setting"]),
    ],
)
def test_a_wrong_setting_name_says_what_exists(path: str, words: list[str]) -> None:
    with pytest.raises(ConfigError) as err:
        field_hint(CFG, path)
    for word in words:
        assert word in str(err.value)


@pytest.mark.parametrize(
    ("text", "path", "value"),
    [
        ("2.5", "angle_deg", 2.5),
        ("7", "controller.stopping.reach_patience_ticks", 7),
        ("no", "controller.rolling_compensation", False),
        ("TRUE", "controller.rolling_compensation", True),
        ("tactile", "fingertip_sensor", "tactile"),
        ("none", "controller.feedback", FeedbackMode.NONE),
        ("0.1:0:0.03", "point_W", (0.1, 0.0, 0.03)),
        ("none", "point_W", None),
        ("4", "rotation_time_limit_s", 4.0),
    ],
)
def test_values_are_parsed_to_the_settings_type(text: str, path: str, value: object) -> None:
    got = parse_value(text, field_hint(CFG, path), path)
    assert got == value and type(got) is type(value)


@pytest.mark.parametrize(
    ("text", "path", "word"),
    [
        ("fast", "angle_deg", "'fast' is not a number"),
        ("inf", "angle_deg", "'inf' is not a finite"),
        ("2.5", "controller.stopping.reach_patience_ticks", "'2.5' is not an integer"),
        ("maybe", "controller.rolling_compensation", "'maybe' is not one of"),
        ("camera", "fingertip_sensor", "'camera' is not one of force, tactile"),
        ("1:2", "point_W", "'1:2' is not 3 numbers"),
    ],
)
def test_a_bad_value_is_named(text: str, path: str, word: str) -> None:
    with pytest.raises(ConfigError, match=word):
        parse_value(text, field_hint(CFG, path), path)


def test_replacing_a_nested_setting_rebuilds_and_checks_each_group() -> None:
    cfg = replace_path(CFG(), "controller.speed.step_deg", 0.1)
    assert cfg.controller.speed.step_deg == 0.1
    assert cfg.controller.speed.ramp_s == CFG().controller.speed.ramp_s  # the rest is kept
    with pytest.raises(ConfigError, match="step_deg"):
        replace_path(CFG(), "controller.speed.step_deg", -1.0)


@pytest.mark.parametrize("text", ["speed", "=1,2", "speed=", "speed=1,,2"])
def test_a_param_option_without_name_or_values_is_refused(text: str) -> None:
    with pytest.raises(ConfigError, match="NAME=V1,V2"):
        split_param_option(text)


def _param(name: str, *values: object) -> SweepParam:
    return SweepParam(name=name, labels=tuple(str(v) for v in values), values=values)


def test_the_grid_is_the_product_first_parameter_slowest() -> None:
    a, b = _param("a", 1.0, 2.0, 3.0), _param("b", "x", "y")
    assert grid_points([a, b]) == [(0, 0), (0, 1), (1, 0), (1, 1), (2, 0), (2, 1)]
    assert grid_points([b]) == [(0,), (1,)]
    big = _param("c", *range(MAX_GRID_POINTS // 2 + 1))
    with pytest.raises(ConfigError, match=f"{MAX_GRID_POINTS + 2} grid points"):
        grid_points([big, b])


def test_a_value_given_twice_is_refused() -> None:
    with pytest.raises(ConfigError, match="given twice"):
        SweepParam(name="a", labels=("2", "2.0"), values=(2.0, 2.0))


def _rows() -> list[dict[str, object]]:
    # a: 1.0 -> 3 of 4; 2.0 -> 1 of 4; b: x -> 2 of 4, y -> 2 of 4
    plan = {(1.0, "x"): [1, 1], (1.0, "y"): [1, 0], (2.0, "x"): [0, 0], (2.0, "y"): [0, 1]}
    return [
        {"a": a, "b": b, "success": bool(s), "x": float(i)}
        for (a, b), ss in plan.items()
        for i, s in enumerate(ss)
    ]


def test_marginal_rates_pool_the_other_parameters() -> None:
    rows = _rows()
    m = marginal_rates(rows, [_param("a", 1.0, 2.0), _param("b", "x", "y")])
    assert [(c["value"], c["successes"], c["trials"]) for c in m["a"]] == [(1.0, 3, 4), (2.0, 1, 4)]
    assert [c["success_rate"] for c in m["b"]] == [0.5, 0.5]
    lo, hi = wilson_interval(3, 4)
    assert (m["a"][0]["wilson95_low"], m["a"][0]["wilson95_high"]) == (lo, hi)
    assert 0.0 < lo < 0.75 < hi < 1.0
    assert success_rate(rows)["success_rate"] == 0.5


def test_rows_are_streamed_to_csv_and_json_lines(tmp_path) -> None:  # type: ignore[no-untyped-def]
    files = RowFiles(tmp_path, "t")
    rows = [{"k": 0, "v": 1.5, "d": None}, {"k": 1, "v": math.nan, "d": True}]
    files.append(rows[0])
    assert (tmp_path / "t.csv").read_text().splitlines() == ["k,v,d", "0,1.5,"]  # as it goes
    files.append(rows[1])
    with (tmp_path / "t.csv").open() as fh:
        assert [r["v"] for r in csv.DictReader(fh)] == ["1.5", "nan"]
    lines = [json.loads(s) for s in (tmp_path / "t.jsonl").read_text().splitlines()]
    assert lines == [{"k": 0, "v": 1.5, "d": None}, {"k": 1, "v": None, "d": True}]
    with pytest.raises(ConfigError, match="columns"):
        files.append({"k": 2})
    assert files.write_parquet(rows) is parquet_available()
    assert (tmp_path / "t.parquet").exists() is parquet_available()


def test_the_figure_draws_each_values_rate_and_its_wilson_interval() -> None:
    params = [_param("a", 1.0, 2.0), _param("b", "x", "y")]
    data = sweep_figure("sweep of a x b", _rows(), params)
    fig = draw_sweep(data)
    assert fig.get_suptitle() == "sweep of a x b"
    axes = fig.axes
    assert [ax.get_xlabel() for ax in axes] == ["a", "b"]
    expected = {"a": [0.75, 0.25], "b": [0.5, 0.5]}
    for ax, panel in zip(axes, data.panels, strict=True):
        line = ax.lines[0]  # the points
        np.testing.assert_allclose(line.get_ydata(), expected[panel.parameter])
        np.testing.assert_allclose(line.get_xdata(), panel.positions)
        bars = ax.collections[0].get_segments()  # one vertical bar per value
        lows = [min(s[:, 1]) for s in bars]
        highs = [max(s[:, 1]) for s in bars]
        np.testing.assert_allclose(lows, panel.low)
        np.testing.assert_allclose(highs, panel.high)
    assert data.panels[0].x == (1.0, 2.0)  # numbers on a numeric axis
    assert data.panels[1].x is None  # categories at 0, 1 with their labels
    assert [t.get_text() for t in axes[1].get_xticklabels()] == ["x", "y"]
    np.testing.assert_allclose(data.panels[0].low[0], wilson_interval(3, 4)[0])
