"""Product of Gaussians (s5 Eq. 14) and the consistency statistics of a Gaussian estimate.

Eq. 14 fuses independent Gaussian estimates ``N(m_i, S_i)`` of one quantity in information
form, ``S = (sum S_i^-1)^-1``, ``m = S sum S_i^-1 m_i``. We compute the same product one
estimate at a time in covariance form::

    K = S (S + S_i)^-1,     m <- m + K (m_i - m),     S <- S - K S

which equals Eq. 14 when every S_i is invertible and is also defined when some S_i are
singular, as one hand's pose covariance is (:mod:`inhand.estimation.haptic_tracking`): a
zero-variance direction is then taken as **exact** (the limit of the product), which is why each
hand's covariance should carry a model-error floor. When ``S + S_i`` itself is singular (two
estimates both claiming exactness along one direction) the product is undefined and
:func:`fuse_gaussians` raises a ConfigError rather than guess with a pseudo-inverse.

Angles are fused on the circle: each estimate's angle components are unwrapped to within pi of
the first estimate's before fusing, and the fused angle is wrapped to (-pi, pi].
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import stats

from inhand.errors import ConfigError
from inhand.estimation.haptic_tracking import HandPoseEstimate, check_covariance
from inhand.spatial.se2 import wrap_angle

__all__ = ["chi2_interval", "fuse_gaussians", "fuse_hand_estimates", "nees"]

FloatArray = NDArray[np.float64]

_SINGULAR_RTOL = 1e-12


def _angle_indices(angle_indices: Sequence[int], k: int) -> tuple[int, ...]:
    out = tuple(int(i) for i in angle_indices)
    if len(set(out)) != len(out) or any(not 0 <= i < k for i in out):
        raise ConfigError(
            f"angle_indices must be distinct indices in [0, {k}), got {tuple(angle_indices)!r}"
        )
    return out


def fuse_gaussians(
    means: Sequence[ArrayLike],
    covs: Sequence[ArrayLike],
    *,
    angle_indices: Sequence[int] = (),
) -> tuple[FloatArray, FloatArray]:
    """The product of independent Gaussians N(means[i], covs[i]) (s5 Eq. 14), for any size k.

    Args:
        means: n >= 1 mean vectors, each of shape (k,), in the same units.
        covs: n covariances, each (k, k), symmetric positive semi-definite; singular ones are
            allowed (zero-variance directions are taken as exact, see the module docstring).
        angle_indices: components that are angles in rad: fused on the circle and wrapped to
            (-pi, pi] in the result.

    Returns:
        The fused mean, shape (k,), and covariance, shape (k, k).

    Raises:
        ConfigError: no estimates, mismatched lengths or shapes, non-finite means, a
            non-symmetric or non-PSD covariance, bad angle indices, or two covariances whose
            sum is singular (the product is then undefined: add a floor to the covariances).
    """
    if len(means) == 0 or len(means) != len(covs):
        raise ConfigError(
            f"need n >= 1 means and as many covariances, got {len(means)} means and "
            f"{len(covs)} covariances"
        )
    first = np.asarray(means[0], dtype=float)
    if first.ndim != 1 or first.size == 0:
        raise ConfigError(f"means[0] must be a vector of shape (k,), got {means[0]!r}")
    k = first.size
    angles = list(_angle_indices(angle_indices, k))
    ms: list[FloatArray] = []
    Ss: list[FloatArray] = []
    for i, (m_in, S_in) in enumerate(zip(means, covs, strict=True)):
        m = np.array(m_in, dtype=float)
        if m.shape != (k,) or not np.all(np.isfinite(m)):
            raise ConfigError(f"means[{i}] must be a finite vector of shape ({k},), got {m_in!r}")
        if angles:
            m[angles] = first[angles] + wrap_angle(m[angles] - first[angles])
        ms.append(m)
        Ss.append(check_covariance(S_in, k, f"covs[{i}]"))
    mean, cov = ms[0], Ss[0]
    for i in range(1, len(ms)):
        total = cov + Ss[i]
        eig = np.linalg.eigvalsh(total)
        if eig[0] <= _SINGULAR_RTOL * max(float(eig[-1]), np.finfo(float).tiny):
            raise ConfigError(
                f"covs[{i}] plus the covariance fused so far is singular (eigenvalues "
                f"{eig.tolist()}): the estimates both claim exactness along one direction and "
                "the product of Gaussians is undefined; add a model-error floor"
            )
        K = np.linalg.solve(total, cov).T  # cov @ total^-1 (both symmetric)
        mean = mean + K @ (ms[i] - mean)
        cov = cov - K @ cov
        cov = 0.5 * (cov + cov.T)
    if angles:
        mean[angles] = wrap_angle(mean[angles])
    return mean, cov


def fuse_hand_estimates(
    estimates: Sequence[HandPoseEstimate], *, joint: bool = False
) -> HandPoseEstimate:
    """Fuse the hands' object-pose estimates by the product of Gaussians (Eq. 14).

    ``joint=False`` is s5 as stated: position (2x2 block) and orientation (1x1, on the circle)
    are each fused by Eq. 14 ("similar equations follow"); the cross-covariance between them
    is dropped, so the result's ``cov`` is block diagonal. ``joint=True`` (beyond the paper)
    fuses the whole pose [x, y, theta] with its 3x3 covariances: one hand's position and
    orientation errors both come from its one contact angle, so they are fully correlated, and
    keeping that correlation both weighs the hands better and gives a covariance that matches
    the errors. Invalid estimates are skipped; one valid estimate comes back as it is
    (``joint``) or with its cross terms dropped.

    Returns:
        The fused estimate; ``valid=False`` with zero fields when no estimate is valid.

    Raises:
        ConfigError: as :func:`fuse_gaussians` (e.g. two hands with zero variance along one
            direction: use ``cov_floor`` in :func:`estimate_object_pose`).
    """
    valid = [e for e in estimates if e.valid]
    if not valid:
        return HandPoseEstimate(False, np.zeros(3), np.zeros((3, 3)))
    if joint:
        pose, cov = fuse_gaussians(
            [e.pose for e in valid], [e.cov for e in valid], angle_indices=(2,)
        )
        return HandPoseEstimate(True, pose, cov)
    p, Sp = fuse_gaussians([e.pose[:2] for e in valid], [e.cov[:2, :2] for e in valid])
    th, Sth = fuse_gaussians(
        [e.pose[2:] for e in valid], [e.cov[2:, 2:] for e in valid], angle_indices=(0,)
    )
    cov = np.zeros((3, 3))
    cov[:2, :2] = Sp
    cov[2, 2] = Sth[0, 0]
    return HandPoseEstimate(True, np.append(p, th), cov)


def nees(error: ArrayLike, cov: ArrayLike) -> float:
    """Normalised estimation error squared, ``e^T cov^-1 e`` (dimensionless).

    Wrap angle components of ``error`` to (-pi, pi] before calling. For a consistent estimator
    it is chi-square distributed with k = len(error) degrees of freedom.

    Raises:
        ConfigError: bad shapes, a non-finite error, or a covariance that is not positive
            definite (NEES is undefined along a zero-variance direction).
    """
    e = np.asarray(error, dtype=float)
    if e.ndim != 1 or e.size == 0 or not np.all(np.isfinite(e)):
        raise ConfigError(f"error must be a finite vector of shape (k,), got {error!r}")
    S = check_covariance(cov, e.size, "cov")
    eig = np.linalg.eigvalsh(S)
    if eig[0] <= _SINGULAR_RTOL * max(float(eig[-1]), np.finfo(float).tiny):
        raise ConfigError(f"cov must be positive definite for NEES, got eigenvalues {eig.tolist()}")
    return float(e @ np.linalg.solve(S, e))


def chi2_interval(dof: int, prob: float = 0.95, *, n_samples: int = 1) -> tuple[float, float]:
    """Two-sided ``prob`` interval of the mean of n_samples chi-square(dof) values.

    With ``n_samples = 1`` this is the interval a single NEES value falls in with probability
    ``prob``; for the average NEES over N independent runs use ``n_samples = N`` (the sum is
    chi-square with N dof degrees of freedom).

    Raises:
        ConfigError: dof or n_samples < 1, or prob not in (0, 1).
    """
    if isinstance(dof, bool) or int(dof) != dof or dof < 1:
        raise ConfigError(f"dof must be an integer >= 1, got {dof!r}")
    if isinstance(n_samples, bool) or int(n_samples) != n_samples or n_samples < 1:
        raise ConfigError(f"n_samples must be an integer >= 1, got {n_samples!r}")
    if not (np.isfinite(prob) and 0.0 < prob < 1.0):
        raise ConfigError(f"prob must be in (0, 1), got {prob!r}")
    n = int(dof) * int(n_samples)
    lo, hi = stats.chi2.ppf([(1.0 - prob) / 2.0, (1.0 + prob) / 2.0], n)
    return float(lo) / n_samples, float(hi) / n_samples
