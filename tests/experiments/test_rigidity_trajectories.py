"""The s3 target paths and the reference that moves along them."""

from __future__ import annotations

import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.experiments.rigidity.trajectories import (
    PathReference,
    cup_path_mm,
    path_error_m,
    path_length_m,
    ral_path_mm,
    square_path_mm,
)


def test_ral_spans_the_letters_and_starts_at_the_origin() -> None:
    p = ral_path_mm()
    assert np.allclose(p[0], 0.0)
    assert np.allclose(p.min(axis=0), [0.0, 0.0])
    assert np.allclose(p.max(axis=0), [34.0, 15.0])
    assert path_length_m(p) == pytest.approx(146.97, abs=0.01)


def test_square_closes_and_cup_paths_have_their_waypoints() -> None:
    s = square_path_mm(20.0)
    assert np.allclose(s[0], s[-1]) and path_length_m(s) == pytest.approx(80.0)
    assert cup_path_mm(2).shape == (3, 2) and cup_path_mm(3).shape == (4, 2)
    with pytest.raises(ConfigError, match="2 or 3"):
        cup_path_mm(4)
    with pytest.raises(ConfigError, match="> 0 mm"):
        square_path_mm(-1.0)


def test_path_error_is_the_distance_to_the_nearest_segment() -> None:
    square = square_path_mm(10.0)
    assert path_error_m([5.0, 0.0], square) == pytest.approx(0.0)
    assert path_error_m([5.0, 1.0], square) == pytest.approx(1.0)  # nearest: the bottom edge
    assert path_error_m([5.0, 5.0], square) == pytest.approx(5.0)  # the centre
    assert path_error_m([-3.0, -4.0], square) == pytest.approx(5.0)  # beyond the corner


def test_reference_moves_at_its_speed_and_rests_at_the_end() -> None:
    ref = PathReference(square_path_mm(10.0), speed=2.0)
    assert ref.duration_s == pytest.approx(20.0)
    assert np.allclose(ref.arrival_s, [0.0, 5.0, 10.0, 15.0, 20.0])
    p, v = ref.at(7.5)
    assert np.allclose(p, [10.0, 5.0]) and np.allclose(v, [0.0, 2.0])
    p, v = ref.at(99.0)
    assert np.allclose(p, [0.0, 0.0]) and np.allclose(v, 0.0)
    p, v = ref.at(-1.0)
    assert np.allclose(p, [0.0, 0.0]) and np.allclose(v, 0.0)
    with pytest.raises(ConfigError, match="speed"):
        PathReference(square_path_mm(), speed=0.0)
