"""The balanced force targets' plain-float solve against numpy's (issue 13 fast path)."""

from __future__ import annotations

import numpy as np
import pytest

from inhand.control.force_balance import balanced_forces


def _reference(normals, f_d, f_min, f_max, weight):
    k = len(normals)
    f = np.linalg.solve(np.eye(k) + weight * normals @ normals.T, np.full(k, f_d))
    return np.clip(f, f_min, f_max)


@pytest.mark.parametrize("weight", [0.0, 10.0, 1e6])
@pytest.mark.parametrize("k", [1, 2, 3, 4, 5])
def test_balanced_forces_equal_the_numpy_solve(k: int, weight: float) -> None:
    rng = np.random.default_rng(k)
    for _ in range(20):
        n = rng.normal(size=(k, 3))
        n /= np.linalg.norm(n, axis=1)[:, None]
        got = balanced_forces(n, 5.0, 0.5, 50.0, weight=weight)
        # the stiff weight (s2's exact balance) is ill-conditioned: both solves agree to ~1e-9
        atol = 1e-8 if weight > 1e3 else 1e-12
        np.testing.assert_allclose(got, _reference(n, 5.0, 0.5, 50.0, weight), rtol=0, atol=atol)


def test_a_thumb_against_three_fingers_gets_about_their_sum() -> None:
    n = np.array([[0, 0, 1.0], [0, 0.1, 0.995], [0, -0.1, 0.995], [0, 0, -1.0]])
    n /= np.linalg.norm(n, axis=1)[:, None]
    f = balanced_forces(n, 5.0, 1.0, 20.0, weight=1e6)
    assert f[3] == pytest.approx(f[0] + (f[1] + f[2]) * 0.995, rel=1e-4)
    assert f[3] > 2.5 * f[0]
