"""The float twist fit: the stacked least squares' minimiser where it is unique, None elsewhere."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from inhand.spatial.twist_fit import MIN_SPREAD, rigid_twist_floats

RCOND = 1e-9


def _stacked(P: np.ndarray, p_ref: np.ndarray, w: np.ndarray) -> np.ndarray:
    """sqrt(W) A with rows [I, -[r_i]x], r_i = p_i - p_ref: v_i = A (v_O, omega)."""
    rows = []
    for (rx, ry, rz), wi in zip(P - p_ref, w, strict=True):
        s = np.sqrt(wi)
        rows += [s * np.array(r) for r in
                 ([1, 0, 0, 0, rz, -ry], [0, 1, 0, -rz, 0, rx], [0, 0, 1, ry, -rx, 0])]  # fmt: skip
    return np.array(rows, dtype=float)


def _lstsq(P: np.ndarray, V: np.ndarray, p_ref: np.ndarray, w: np.ndarray) -> tuple:
    A = _stacked(P, p_ref, w)
    b = (V * np.sqrt(w)[:, None]).reshape(-1)
    x, _, rank, _ = np.linalg.lstsq(A, b, rcond=RCOND)
    res = (_stacked(P, p_ref, np.ones(len(P))) @ x - V.reshape(-1)).reshape(-1, 3)
    rms = float(np.sqrt(np.sum(w * np.sum(res**2, axis=1)) / np.sum(w)))
    return x[:3], x[3:], rms, int(rank)


def _exact_omega(P: np.ndarray, V: np.ndarray, p_ref: np.ndarray, w: np.ndarray) -> np.ndarray:
    """omega of the least squares in exact rational arithmetic (normal equations, Gauss)."""
    rows, b, ww = [], [], []
    for p, v, wi in zip(P.tolist(), V.tolist(), w.tolist(), strict=True):
        rx, ry, rz = (Fraction(a) - Fraction(c) for a, c in zip(p, p_ref.tolist(), strict=True))
        rows += [[1, 0, 0, 0, rz, -ry], [0, 1, 0, -rz, 0, rx], [0, 0, 1, ry, -rx, 0]]
        b += [Fraction(x) for x in v]
        ww += [Fraction(wi)] * 3
    n = len(rows)
    G = [[sum(ww[r] * rows[r][i] * rows[r][j] for r in range(n)) for j in range(6)]
         + [sum(ww[r] * rows[r][i] * b[r] for r in range(n))] for i in range(6)]  # fmt: skip
    for c in range(6):
        pivot = max(range(c, 6), key=lambda r: abs(G[r][c]))
        G[c], G[pivot] = G[pivot], G[c]
        for r in range(6):
            if r != c and G[r][c] != 0:
                f = G[r][c] / G[c][c]
                G[r] = [a - f * e for a, e in zip(G[r], G[c], strict=True)]
    return np.array([float(G[i][6] / G[i][i]) for i in range(3, 6)])


def _contacts(
    rng: np.random.Generator, k: int, *, spread_m: float, squash: float = 1.0, far_m: float = 0.05
) -> tuple[np.ndarray, ...]:
    """k contacts ~spread_m apart (squashed towards a line by ``squash``) around a point
    ~far_m from p_ref, with a random rigid twist's velocities plus some slip."""
    p_ref = rng.normal(size=3) * 0.05
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    X = rng.normal(size=(k, 3)) * spread_m
    X = np.outer(X @ d, d) + squash * (X - np.outer(X @ d, d))
    P = p_ref + rng.normal(size=3) * far_m + X
    V = rng.normal(size=3) * 0.05 + np.cross(rng.normal(size=3) * 2.0, P - p_ref)
    V = V + rng.normal(size=(k, 3)) * 0.01 * rng.uniform()
    w = rng.uniform(0.1, 5.0, size=k) if rng.uniform() < 0.5 else np.ones(k)
    return P, V, p_ref, w


def _fit(P: np.ndarray, V: np.ndarray, p_ref: np.ndarray, w: np.ndarray) -> tuple | None:
    return rigid_twist_floats(P.tolist(), V.tolist(), p_ref.tolist(), w.tolist(), rcond=RCOND)


def _assert_agree(fit: tuple, ref: tuple, rel: float) -> None:
    (v, om, rms), (v_ref, om_ref, rms_ref, _) = fit, ref
    scale_v = np.linalg.norm(v_ref) + np.linalg.norm(om_ref) * 0.1  # m/s over ~0.1 m
    assert np.linalg.norm(np.array(om) - om_ref) <= rel * np.linalg.norm(om_ref)
    assert np.linalg.norm(np.array(v) - v_ref) <= rel * scale_v
    assert abs(rms - rms_ref) <= rel * scale_v


@pytest.mark.parametrize("seed", range(20))
def test_agrees_with_lstsq_on_well_posed_contacts(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for k in (3, 4, 5, 6):
        P, V, p_ref, w = _contacts(rng, k, spread_m=rng.uniform(0.01, 0.05))
        fit, ref = _fit(P, V, p_ref, w), _lstsq(P, V, p_ref, w)
        assert fit is not None and ref[3] == 6
        _assert_agree(fit, ref, 1e-12)


@pytest.mark.parametrize("seed", range(20))
def test_agrees_with_lstsq_near_a_line(seed: int) -> None:
    """Contacts squashed towards a line, just inside the spread the float solve accepts."""
    rng = np.random.default_rng(100 + seed)
    accepted = 0
    for k in (3, 4, 5):
        for squash in (0.2, 0.1, 0.06):
            P, V, p_ref, w = _contacts(rng, k, spread_m=0.03, squash=squash)
            fit = _fit(P, V, p_ref, w)
            if fit is None:
                continue
            accepted += 1
            _assert_agree(fit, _lstsq(P, V, p_ref, w), 1e-12)
    assert accepted >= 5


@pytest.mark.parametrize("seed", range(5))
def test_is_accurate_where_lstsq_is_not(seed: int) -> None:
    """Tiny spreads far from p_ref: the fit stays within 1e-12 of the exact minimiser (lstsq's
    own error grows with the system's condition there)."""
    rng = np.random.default_rng(200 + seed)
    for _ in range(8):
        P, V, p_ref, w = _contacts(rng, int(rng.integers(3, 6)), spread_m=10 ** rng.uniform(-4, -1),
                                   squash=10 ** rng.uniform(-1.4, 0), far_m=1.0)  # fmt: skip
        fit = _fit(P, V, p_ref, w)
        if fit is not None:
            exact = _exact_omega(P, V, p_ref, w)
            assert np.linalg.norm(np.array(fit[1]) - exact) <= 1e-12 * np.linalg.norm(exact)


def test_declines_fewer_than_three_or_collinear_contacts() -> None:
    rng = np.random.default_rng(7)
    P, V, p_ref, w = _contacts(rng, 2, spread_m=0.03)
    assert _fit(P, V, p_ref, w) is None
    d = np.array([0.3, -0.2, 0.9]) / np.linalg.norm([0.3, -0.2, 0.9])
    for k in (3, 4, 6):
        P = np.array([0.01, 0.02, 0.0]) + np.outer(rng.normal(size=k) * 0.03, d)
        V = rng.normal(size=(k, 3)) * 0.01
        for p_ref in (np.zeros(3), P[0]):
            assert _fit(P, V, p_ref, np.ones(k)) is None
            assert _lstsq(P, V, p_ref, np.ones(k))[3] == 5


def test_declines_below_the_spread_bound() -> None:
    """Squashed so far that lambda_min / lambda_max < MIN_SPREAD: lstsq's (rank 6) job."""
    rng = np.random.default_rng(8)
    for _ in range(20):
        P, V, p_ref, w = _contacts(rng, 4, spread_m=0.03, squash=1e-3)
        S = P - np.average(P, axis=0, weights=w)
        M = sum(wi * (s @ s * np.eye(3) - np.outer(s, s)) for s, wi in zip(S, w, strict=True))
        eig = np.linalg.eigvalsh(M)
        assert eig[0] / eig[-1] < MIN_SPREAD
        assert _fit(P, V, p_ref, w) is None
        assert _lstsq(P, V, p_ref, w)[3] == 6


def test_accepts_only_systems_of_rank_six() -> None:
    """Over spreads from 1 nm to 10 cm and p_ref up to 3 m away, an answer means lstsq's rank
    is 6 at RCOND; at a 1 nm spread (rank < 6 for lstsq) the fit declines."""
    rng = np.random.default_rng(9)
    answered = 0
    for _ in range(300):
        spread, squash, far = (
            10 ** rng.uniform(-9, -1),
            10 ** rng.uniform(-2, 0),
            10 ** rng.uniform(-2, 0.5),
        )
        k = int(rng.integers(3, 7))
        P, V, p_ref, w = _contacts(rng, k, spread_m=spread, squash=squash, far_m=far)
        if _fit(P, V, p_ref, w) is not None:
            answered += 1
            assert _lstsq(P, V, p_ref, w)[3] == 6
    assert 50 < answered < 300
    P, V, p_ref, w = _contacts(rng, 4, spread_m=1e-9)
    assert _fit(P, V, p_ref, w) is None and _lstsq(P, V, p_ref, w)[3] < 6


def test_exact_rigid_motion_has_zero_residual() -> None:
    rng = np.random.default_rng(10)
    P = rng.normal(size=(4, 3)) * 0.03
    v_O, omega = np.array([0.01, -0.02, 0.005]), np.array([0.4, -1.2, 0.9])
    p_ref = np.array([0.01, 0.0, 0.02])
    fit = _fit(P, v_O + np.cross(omega, P - p_ref), p_ref, np.ones(4))
    assert fit is not None
    np.testing.assert_allclose(fit[0], v_O, atol=1e-15)
    np.testing.assert_allclose(fit[1], omega, atol=1e-13)
    assert fit[2] < 1e-15
