"""The terminal tables print what a person reads, never a Python repr."""

import numpy as np
import pytest

from inhand.experiments.table import format_cell, format_table, unit_of


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (True, "yes"),
        (False, "no"),
        (None, "-"),
        (4.0, "4"),
        (np.float64(4.0), "4"),
        (0.7071067811865475, "0.7071"),
        (37.951, "37.95"),
        (1234.56, "1235"),
        (123456.7, "123457"),
        (0.000123456, "1.235e-04"),
        (-2.5, "-2.5"),
        (float("nan"), "nan"),
        ((0.7071067811865475, 0.7071067811865475, 0.0), "(0.7071, 0.7071, 0)"),
        (np.array([1.0, 2.5]), "(1, 2.5)"),
        (np.bool_(False), "no"),
        ({"lo": 0.8, "hi": 1.2}, "lo 0.8, hi 1.2"),
        ("cube_50", "cube_50"),
    ],
)
def test_cells_are_readable(value, text):
    assert format_cell(value) == text


@pytest.mark.parametrize(
    ("name", "unit"),
    [
        ("max_slip_mm", "mm"),
        ("force_rms_error_n", "N"),
        ("slip_speed_mm_s", "mm/s"),
        ("achieved_angle_deg", "deg"),
        ("wall_time_s", "s"),
        ("tick_p50_us", "us"),
        ("steps_done", ""),
        ("contact_stiffness_est_n_per_m", "N/m"),
        ("k_mm_per_n", "mm/N"),
    ],
)
def test_units_come_from_the_name(name, unit):
    assert unit_of(name) == unit


def test_table_aligns_without_trailing_spaces():
    text = format_table(["a", "bb"], [[1.0, None], ["long", True]])
    assert text.splitlines() == ["a     bb", "----  ---", "1     -", "long  yes"]
