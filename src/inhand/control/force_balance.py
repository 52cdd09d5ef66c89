"""Per-finger desired normal forces with a small resultant (beyond s1, which uses one f_d).

Equal desired forces balance only when the contact normals sum to zero; with a thumb opposing
two or three fingers the imbalance is carried by friction and the grasp walks (FACTS, "The s1
method in MuJoCo"). The balanced targets trade closeness to f_d against the resultant:

    f = argmin ||f - f_d 1||^2 + w ||sum_i f_i n_i||^2 = (I + w G)^-1 f_d 1,   G_ij = n_i . n_j,

then clipped to [f_min, f_max]. A finite weight w keeps nearly opposed pairs near f_d (the small
tangential resultant of two slightly skew normals is left to friction) while a thumb opposing
three fingers gets about three times their force.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from inhand.errors import ConfigError

__all__ = ["balanced_forces"]

FloatArray = NDArray[np.float64]


def balanced_forces(
    normals: FloatArray,
    f_desired_n: float,
    f_min_n: float,
    f_max_n: float,
    *,
    weight: float = 10.0,
) -> FloatArray:
    """Normal-force targets (k,), N, for contacts with unit normals ``normals`` (k, 3).

    Args:
        normals: contact normals (any one frame), unit length, shape (k, 3).
        f_desired_n: the nominal force f_d, N.
        f_min_n: lowest target, N.
        f_max_n: highest target, N.
        weight: w, the cost of the resultant relative to the deviation from f_d.
    """
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    if not 0 < f_min_n <= f_desired_n <= f_max_n:
        raise ConfigError(f"need 0 < f_min {f_min_n} <= f_d {f_desired_n} <= f_max {f_max_n}")
    if not weight >= 0:
        raise ConfigError(f"weight must be >= 0, got {weight}")
    k = len(n)
    if k == 0:
        return np.zeros(0)
    rows = n.tolist()
    A = [[(1.0 if i == j else 0.0) + weight * _dot(a, b) for j, b in enumerate(rows)]
         for i, a in enumerate(rows)]  # fmt: skip
    f = _cholesky_solve(A, [float(f_desired_n)] * k)
    return np.array([min(max(x, f_min_n), f_max_n) for x in f])


def _dot(a: list[float], b: list[float]) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cholesky_solve(A: list[list[float]], b: list[float]) -> list[float]:
    """x with A x = b for a symmetric positive definite A (I + w G here), in plain floats:
    A = L L^T, then two triangular solves (a handful of contacts per tick)."""
    k = len(b)
    L: list[list[float]] = []
    for i in range(k):
        row, Ai = [0.0] * (i + 1), A[i]
        for j in range(i + 1):
            acc, Lj = Ai[j], L[j] if j < i else row
            for m in range(j):
                acc -= row[m] * Lj[m]
            row[j] = math.sqrt(acc) if i == j else acc / Lj[j]
        L.append(row)
    y = [0.0] * k
    for i in range(k):
        acc, row = b[i], L[i]
        for m in range(i):
            acc -= row[m] * y[m]
        y[i] = acc / row[i]
    x = [0.0] * k
    for i in range(k - 1, -1, -1):
        acc = y[i]
        for m in range(i + 1, k):
            acc -= L[m][i] * x[m]
        x[i] = acc / L[i][i]
    return x
