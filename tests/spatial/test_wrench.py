"""The wrench axis (s5 Eqs. 1-2): every point on it reproduces the torque; no force, no axis."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from inhand.errors import ConfigError
from inhand.spatial.wrench import moment_2d, moment_3d, wrench_axis, wrench_axis_2d

coord = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)
vec3 = st.tuples(coord, coord, coord).map(np.array)
vec2 = st.tuples(coord, coord).map(np.array)


@given(vec3, vec3, st.floats(-3.0, 3.0))
def test_3d_axis_through_the_application_point(d: np.ndarray, f: np.ndarray, s: float) -> None:
    assume(np.linalg.norm(f) > 1e-2)
    tau = moment_3d(d, f)
    axis = wrench_axis(f, tau)
    assert axis.valid
    assert axis.pitch_m == pytest.approx(0.0, abs=1e-9)
    assert np.allclose(axis.direction, f / np.linalg.norm(f))
    # the application point lies on the line, and any point on it gives the same torque
    off = d - axis.point
    assert np.linalg.norm(off - (off @ axis.direction) * axis.direction) < 1e-9
    assert np.allclose(moment_3d(axis.point + s * axis.direction, f), tau, atol=1e-9)
    assert axis.point @ axis.direction == pytest.approx(0.0, abs=1e-9)  # closest to origin


def test_3d_pitch_of_a_screw() -> None:
    f = np.array([0.0, 0.0, 2.0])
    tau = moment_3d([1.0, 0.0, 0.0], f) + 0.3 * f  # plus a torque along f
    axis = wrench_axis(f, tau)
    assert axis.pitch_m == pytest.approx(0.3)
    assert np.allclose(axis.point, [1.0, 0.0, 0.0])


@given(vec2, vec2, st.floats(-3.0, 3.0))
def test_2d_axis_eq_2(d: np.ndarray, f: np.ndarray, s: float) -> None:
    assume(np.linalg.norm(f) > 1e-2)
    tau = moment_2d(d, f)
    assert tau == pytest.approx(d[0] * f[1] - d[1] * f[0])
    assert tau == pytest.approx(np.cross(np.append(d, 0.0), np.append(f, 0.0))[2])
    axis = wrench_axis_2d(f, tau)
    assert axis.valid and axis.point.shape == (2,)
    assert moment_2d(axis.point + s * axis.direction, f) == pytest.approx(tau, abs=1e-9)
    off = d - axis.point
    assert abs(off[0] * axis.direction[1] - off[1] * axis.direction[0]) < 1e-9


def test_no_force_is_flagged_not_nan() -> None:
    for axis in (
        wrench_axis(np.zeros(3), [0.0, 0.0, 1.0]),
        wrench_axis_2d([1e-6, 0.0], 1.0, min_force_n=1e-3),
    ):
        assert not axis.valid
        assert np.all(axis.point == 0.0) and np.all(axis.direction == 0.0)
    assert not wrench_axis_2d([0.0, 0.0], 0.0, min_force_n=0.0).valid


@pytest.mark.parametrize(
    "call",
    [
        lambda: wrench_axis([1.0, 2.0], [0.0, 0.0, 0.0]),
        lambda: wrench_axis([1.0, 2.0, np.nan], [0.0, 0.0, 0.0]),
        lambda: wrench_axis_2d([1.0, 2.0], np.inf),
        lambda: wrench_axis_2d([1.0, 2.0], 0.1, min_force_n=-1.0),
        lambda: moment_2d([1.0, 2.0, 3.0], [1.0, 0.0]),
    ],
)
def test_bad_inputs_raise(call: object) -> None:
    with pytest.raises(ConfigError):
        call()  # type: ignore[operator]
