"""The s3 target paths and the reference that moves along them."""

from __future__ import annotations

import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.experiments.rigidity.trajectories import cup_path_mm, ral_path_mm, square_path_mm
from inhand.spatial.polyline import path_length_m


def test_ral_spans_the_letters_and_starts_at_the_origin() -> None:
    p = ral_path_mm(centred=False)
    assert np.allclose(p[0], 0.0)
    assert np.allclose(p.min(axis=0), [0.0, 0.0])
    assert np.allclose(p.max(axis=0), [34.0, 15.0])
    assert path_length_m(p) == pytest.approx(146.97, abs=0.01)


def test_centred_ral_starts_at_the_letters_centre_with_a_lead_in() -> None:
    p = ral_path_mm()
    assert np.allclose(p[0], 0.0)
    assert np.allclose(p.min(axis=0), [-17.0, -7.5]) and np.allclose(p.max(axis=0), [17.0, 7.5])
    assert np.allclose(p[1], [-17.0, -7.5])  # the foot of the R
    assert path_length_m(p) == pytest.approx(146.97 + np.hypot(17.0, 7.5), abs=0.01)


def test_square_closes_and_cup_paths_have_their_waypoints() -> None:
    s = square_path_mm(20.0)
    assert np.allclose(s[0], s[-1]) and path_length_m(s) == pytest.approx(80.0)
    assert cup_path_mm(2).shape == (3, 2) and cup_path_mm(3).shape == (4, 2)
    c = square_path_mm(10.0, centred=True)
    assert np.allclose(c[0], 0.0) and np.allclose(c[-1], 0.0) and np.allclose(c[1], [-5.0, -5.0])
    assert path_length_m(c) == pytest.approx(40.0 + 2 * np.hypot(5.0, 5.0))
    with pytest.raises(ConfigError, match="2 or 3"):
        cup_path_mm(4)
    with pytest.raises(ConfigError, match="> 0 mm"):
        square_path_mm(-1.0)
