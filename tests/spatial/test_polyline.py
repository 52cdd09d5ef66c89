"""Polylines: distance from a path and the constant-speed reference along it."""

from __future__ import annotations

import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.spatial.polyline import PathReference, path_error_m

SQUARE_10 = np.array([(0, 0), (10, 0), (10, 10), (0, 10), (0, 0)], dtype=float)


def test_path_error_is_the_distance_to_the_nearest_segment() -> None:
    assert path_error_m([5.0, 0.0], SQUARE_10) == pytest.approx(0.0)
    assert path_error_m([5.0, 1.0], SQUARE_10) == pytest.approx(1.0)  # nearest: the bottom edge
    assert path_error_m([5.0, 5.0], SQUARE_10) == pytest.approx(5.0)  # the centre
    assert path_error_m([-3.0, -4.0], SQUARE_10) == pytest.approx(5.0)  # beyond the corner


def test_reference_moves_at_its_speed_and_rests_at_the_end() -> None:
    ref = PathReference(SQUARE_10, speed=2.0)
    assert ref.duration_s == pytest.approx(20.0)
    assert np.allclose(ref.arrival_s, [0.0, 5.0, 10.0, 15.0, 20.0])
    p, v = ref.at(7.5)
    assert np.allclose(p, [10.0, 5.0]) and np.allclose(v, [0.0, 2.0])
    p, v = ref.at(99.0)
    assert np.allclose(p, [0.0, 0.0]) and np.allclose(v, 0.0)
    p, v = ref.at(-1.0)
    assert np.allclose(p, [0.0, 0.0]) and np.allclose(v, 0.0)
    with pytest.raises(ConfigError, match="speed"):
        PathReference(SQUARE_10, speed=0.0)


def test_reference_rests_at_each_waypoint_for_its_dwell() -> None:
    ref = PathReference(SQUARE_10, speed=2.0, dwell=1.0)
    assert np.allclose(ref.arrival_s, [0.0, 5.0, 11.0, 17.0, 23.0])
    p, v = ref.at(5.5)  # resting at the first corner
    assert np.allclose(p, [10.0, 0.0]) and np.allclose(v, 0.0)
    p, v = ref.at(8.5)  # half way up the second edge (left the corner at 6 s)
    assert np.allclose(p, [10.0, 5.0]) and np.allclose(v, [0.0, 2.0])
    with pytest.raises(ConfigError, match="dwell"):
        PathReference(SQUARE_10, speed=2.0, dwell=-1.0)
