"""The surface-normal cue: how far the touched surfaces' normals turned about the task axis."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from inhand.errors import ConfigError
from inhand.estimation.surface_normal_cue import SurfaceNormalCue


def _unit(v: list[float]) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    return a / np.linalg.norm(a)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_face_normals_turned_about_the_axis_read_the_turn(seed: int) -> None:
    rng = np.random.default_rng(seed)
    u = _unit(rng.normal(size=3).tolist())
    theta = rng.uniform(-0.6, 0.6)
    R = Rotation.from_rotvec(theta * u).as_matrix()
    normals = {f: _unit(rng.normal(size=3).tolist()) for f in ("index", "middle", "thumb")}
    cue = SurfaceNormalCue(u * 3.0)  # any length
    cue.start(normals)
    reading = cue.read({f: R @ n for f, n in normals.items()})
    assert reading.valid
    assert reading.angle_rad == pytest.approx(theta, abs=1e-12)
    # the weight: each normal's part perpendicular to u, squared (it keeps its length)
    expected = sum(1.0 - float(n @ u) ** 2 for n in normals.values())
    assert reading.weight == pytest.approx(expected, rel=1e-12)


def test_a_normal_along_the_axis_says_nothing_and_missing_fingers_are_skipped() -> None:
    u = np.array([0.0, 0.0, 1.0])
    cue = SurfaceNormalCue(u)
    cue.start({"index": u, "thumb": np.array([1.0, 0.0, 0.0]), "ring": None})
    assert cue.started
    # only the index, whose normal lies along u: no weight, so no reading
    alone = cue.read({"index": u, "thumb": None, "ring": np.array([0.0, 1.0, 0.0])})
    assert not alone.valid and math.isnan(alone.angle_rad) and alone.weight == 0.0
    turned = cue.read({"index": u, "thumb": np.array([0.0, 1.0, 0.0])})
    assert turned.valid and turned.angle_rad == pytest.approx(math.pi / 2)


def test_weights_below_the_minimum_give_no_reading() -> None:
    u = np.array([0.0, 0.0, 1.0])
    tilted = _unit([0.1, 0.0, 1.0])  # 0.0099 of weight
    cue = SurfaceNormalCue(u, min_weight=0.5)
    cue.start({"index": tilted})
    assert not cue.read({"index": tilted}).valid
    assert not SurfaceNormalCue(u).started


@pytest.mark.parametrize("axis", [[0.0, 0.0, 0.0], [np.nan, 0.0, 1.0], [1.0, 0.0]])
def test_a_bad_axis_is_a_config_error(axis: list[float]) -> None:
    with pytest.raises(ConfigError, match="axis_W"):
        SurfaceNormalCue(axis)
    with pytest.raises(ConfigError, match="min_weight"):
        SurfaceNormalCue([0.0, 0.0, 1.0], min_weight=0.0)
