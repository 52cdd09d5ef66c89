"""s3's penetration coefficients k (D = diag(k) f) fitted from press data."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.estimation.tip_stiffness import fit_tip_stiffness


def test_a_diagonal_k_is_recovered_exactly_from_noiseless_presses() -> None:
    rng = np.random.default_rng(0)
    k = np.array([3e-3, 3e-3, 9e-3])  # the paper's egg values read as mm/N
    f = rng.uniform(0.1, 1.0, (12, 3)) * rng.choice([-1, 1], (12, 3))
    fit = fit_tip_stiffness(f * k, f)
    np.testing.assert_allclose(fit.k_m_per_n, k, rtol=1e-12)
    assert fit.identified.all() and not fit.isotropic and fit.n_samples == 12
    assert fit.r_squared == pytest.approx(1.0) and fit.rms_residual_m < 1e-15
    np.testing.assert_allclose(fit.displacement_m([1.0, -0.5, 0.2]), k * [1.0, -0.5, 0.2])
    np.testing.assert_allclose(fit.force_n(k * [1.0, -0.5, 0.2]), [1.0, -0.5, 0.2])


def test_the_isotropic_fit_is_the_least_squares_scalar_and_its_quality_drops_with_anisotropy() -> (
    None
):
    rng = np.random.default_rng(1)
    f = rng.normal(0.0, 1.0, (30, 3))
    iso = fit_tip_stiffness(2e-3 * f, f, isotropic=True)
    assert iso.k_m_per_n == pytest.approx([2e-3] * 3) and iso.r_squared == pytest.approx(1.0)
    d = f * [2e-3, 2e-3, 8e-3]
    aniso = fit_tip_stiffness(d, f, isotropic=True)
    k_ls = np.sum(d * f) / np.sum(f * f)
    assert aniso.k_m_per_n[0] == pytest.approx(k_ls)
    assert aniso.r_squared < 0.9 and aniso.rms_residual_m > 1e-3


def test_an_axis_the_press_did_not_displace_is_not_identified_though_friction_loads_it() -> None:
    """A press along z: the target moves only along z, friction puts force on x."""
    depth = np.array([1e-3, 2e-3, 3e-3])
    d = np.column_stack([np.zeros(3), np.zeros(3), depth])
    f = np.column_stack([0.3 * depth / 1.6e-3, np.zeros(3), depth / 1.6e-3])
    fit = fit_tip_stiffness(d, f)
    assert fit.identified.tolist() == [False, False, True]
    assert math.isnan(fit.k_m_per_n[0]) and math.isnan(fit.k_m_per_n[1])
    assert fit.k_m_per_n[2] == pytest.approx(1.6e-3)
    assert fit.force_n([0.0, 0.0, 4e-3])[2] == pytest.approx(2.5)


def test_wrong_signs_shapes_and_unloaded_data_are_refused() -> None:
    f = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 2.0]])
    with pytest.raises(ConfigError, match="not positive"):
        fit_tip_stiffness(-1e-3 * f, f)  # the force on the tip instead of its push
    with pytest.raises(ConfigError, match=r"\(n, 3\)"):
        fit_tip_stiffness(np.zeros((2, 2)), np.zeros((2, 2)))
    with pytest.raises(ConfigError, match="no axis was loaded"):
        fit_tip_stiffness(1e-3 * f, 0.01 * f)
    with pytest.raises(ConfigError, match="finite"):
        fit_tip_stiffness(np.full((2, 3), np.nan), f)
