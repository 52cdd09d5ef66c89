"""Algorithm 1 with its covariance (s5 Eqs. 4, 12-13 + model terms) and Eq. 14, in plain floats.

The per-tick path of :mod:`inhand.estimation.haptic_tracker`: the same math as
:func:`~inhand.estimation.wrench_contact.estimate_circular_contact`,
:func:`~inhand.estimation.haptic_tracking.estimate_object_pose` and
:func:`~inhand.estimation.gaussian_fusion.fuse_hand_estimates` (separate fusion), which take and
check numpy arrays and stay the reference: tests compare the two number for number. Small numpy
arrays cost microseconds per call; one hand's estimate here is a few hundred float operations.
Nothing here validates its inputs: the tracker's configuration does, once.

Poses are ``(x m, y m, theta rad)`` tuples, covariances 3x3 nested lists (m^2, m rad, rad^2).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

from inhand.estimation.wrench_contact import DEFAULT_RATIO_TOL

__all__ = [
    "Cov",
    "HandTrack",
    "Matrix3",
    "Pose",
    "contact_angle",
    "contact_angle_gradient",
    "fuse_separate",
    "hand_estimate",
    "pose_between",
    "quadratic_form",
    "start_covariance",
    "wrap",
]

Pose = tuple[float, float, float]
Matrix3 = tuple[tuple[float, float, float], ...]
Cov = list[list[float]]

_PI, _TWO_PI = math.pi, 2.0 * math.pi
_SINGULAR_RTOL = 1e-12  # as gaussian_fusion: a product of Gaussians needs a regular sum
_TINY = sys.float_info.min


def wrap(a: float) -> float:
    """``float(wrap_angle(a))`` for a Python float, bit for bit: a in (-pi, pi], rad."""
    if -_PI < a <= _PI:
        return a
    w = _PI - (_PI - a) % _TWO_PI
    return _PI if w <= -_PI else w


def pose_between(t0: float, X0: Pose, t1: float, X1: Pose, t_q: float) -> Pose:
    """The pose linearly interpolated at t_q between (t0, X0) and (t1, X1), times in s.

    The angle is unwrapped before and wrapped to (-pi, pi] after; a query outside [t0, t1] is
    clamped to the nearer end (t1 when t1 <= t0).
    """
    s = min(max((t_q - t0) / (t1 - t0), 0.0), 1.0) if t1 > t0 else 1.0
    th1 = X0[2] + wrap(X1[2] - X0[2])
    return (
        X0[0] + s * (X1[0] - X0[0]),
        X0[1] + s * (X1[1] - X0[1]),
        wrap(X0[2] + s * (th1 - X0[2])),
    )


def contact_angle(fx: float, fy: float, tau: float, r0: float, min_force: float) -> float | None:
    """alpha* of Eq. 4 on a circular hand of radius r0 (as estimate_circular_contact), rad;
    None where there is no contact (|f| below min_force N, or the wrench axis misses the rim)."""
    norm = math.hypot(fx, fy)
    if norm < min_force or norm == 0.0:
        return None
    k = tau / (r0 * norm)
    if abs(k) > 1.0 + DEFAULT_RATIO_TOL:
        return None
    return wrap(-math.acos(min(max(k, -1.0), 1.0)) + math.atan2(-fx, fy))


def contact_angle_gradient(fx: float, fy: float, tau: float, r0: float) -> Pose | None:
    """d alpha*/d[f_x, f_y, tau] (rad/N, rad/N, rad/(N m)), as the numpy version; None where
    undefined (a purely tangential force, |tau| >= r0 |f|)."""
    n2 = fx * fx + fy * fy
    norm = math.sqrt(n2)
    k = tau / (r0 * norm)
    s = 1.0 - k * k
    if not s > 0.0:
        return None
    root = math.sqrt(s)
    den = r0 * norm**3 * root
    return (-fy / n2 - tau * fx / den, fx / n2 - tau * fy / den, 1.0 / (r0 * norm * root))


def quadratic_form(g: Pose, S: Matrix3) -> float:
    """g^T S g for a symmetric 3x3 S."""
    return (
        g[0] * (S[0][0] * g[0] + 2.0 * (S[0][1] * g[1] + S[0][2] * g[2]))
        + g[1] * (S[1][1] * g[1] + 2.0 * S[1][2] * g[2])
        + S[2][2] * g[2] * g[2]
    )


@dataclass(frozen=True, kw_only=True)
class HandTrack:
    """One hand's start configuration (Algorithm 1's "Require" line).

    Attributes:
        alpha0_rad: contact angle on the rim at t0 (Eq. 4 on the start window's mean wrench), rad.
        alpha0_var_rad2: its variance, rad^2.
        X_H3_0: object pose in the hand frame at t0 [x m, y m, theta rad] (Phi'_30).
    """

    alpha0_rad: float
    alpha0_var_rad2: float
    X_H3_0: Pose


def _zero() -> Cov:
    return [[0.0] * 3 for _ in range(3)]


def hand_estimate(
    track: HandTrack,
    X_WH: Pose,
    w: Pose,
    S: Matrix3,
    r0: float,
    min_force: float,
    model_var: Pose,
) -> tuple[bool, Pose, Cov, float]:
    """One hand's Algorithm 1 pose and covariance from its wrench w = (f_x, f_y, tau) at X_WH.

    ``cov = (g^T S g) j j^T + var(alpha_h0) j0 j0^T + slip t_W t_W^T + normal n_W n_W^T +
    diag(0, 0, floor)`` with ``model_var = (slip m^2, normal m^2, floor rad^2)``: see
    :func:`~inhand.estimation.haptic_tracking.estimate_object_pose`.

    Returns:
        (valid, pose, cov, rolled angle d); valid False (zeros) without a usable contact.
    """
    fx, fy, tau = w
    alpha = contact_angle(fx, fy, tau, r0, min_force)
    g = None if alpha is None else contact_angle_gradient(fx, fy, tau, r0)
    if alpha is None or g is None:
        return False, (0.0, 0.0, 0.0), _zero(), 0.0
    d = wrap(alpha - track.alpha0_rad)
    ca, sa = math.cos(alpha), math.sin(alpha)  # n = (ca, sa), t = (-sa, ca), Eq. 5
    cd, sd = math.cos(d), math.sin(d)
    px0, py0, th0 = track.X_H3_0
    rpx, rpy = cd * px0 - sd * py0, sd * px0 + cd * py0  # Rot: R(d) p0 about the hand centre
    qx, qy = rpx + r0 * d * sa, rpy - r0 * d * ca  # Trn: back-shift along the tangent
    ch, sh = math.cos(X_WH[2]), math.sin(X_WH[2])
    pose = (ch * qx - sh * qy + X_WH[0], sh * qx + ch * qy + X_WH[1], wrap(X_WH[2] + th0 + d))
    ux, uy = -rpy + r0 * sa, rpx - r0 * ca  # d p'/d d = J R(d) p0 - r0 t
    vx, vy = ux + r0 * d * ca, uy + r0 * d * sa  # d p'/d alpha_t adds r0 d n
    j = (ch * vx - sh * vy, sh * vx + ch * vy, 1.0)  # d pose / d alpha_t
    j0 = (-(ch * ux - sh * uy), -(sh * ux + ch * uy), -1.0)  # d pose / d alpha_h0
    a, b = quadratic_form(g, S), track.alpha0_var_rad2
    cov = [[a * j[r] * j[c] + b * j0[r] * j0[c] for c in range(3)] for r in range(3)]
    tW = (-ch * sa - sh * ca, -sh * sa + ch * ca)  # R_WH t_H
    nW = (ch * ca - sh * sa, sh * ca + ch * sa)  # R_WH n_H
    slip, normal, floor = model_var
    for r in range(2):
        for c in range(2):
            cov[r][c] += slip * tW[r] * tW[c] + normal * nW[r] * nW[c]
    cov[2][2] += floor
    return True, pose, cov, d


def start_covariance(S0: Cov, theta_0: float, theta_t: float) -> Cov:
    """``B S0 B^T`` with ``B = diag(R(theta_t - theta_0), 1)``: a start pose error (covariance
    S0) as it is at t, the object having turned from theta_0 to theta_t (rad)."""
    rot = theta_t - theta_0
    c, s = math.cos(rot), math.sin(rot)
    (a, b, e), (_, d, f), (_, _, g) = S0[0], S0[1], S0[2]  # symmetric: the upper triangle
    xx = c * c * a - 2.0 * c * s * b + s * s * d
    xy = c * s * (a - d) + (c * c - s * s) * b
    yy = s * s * a + 2.0 * c * s * b + c * c * d
    xt, yt = c * e - s * f, s * e + c * f
    return [[xx, xy, xt], [xy, yy, yt], [xt, yt, g]]


def fuse_separate(e1: tuple[Pose, Cov], e2: tuple[Pose, Cov]) -> tuple[Pose, Cov] | None:
    """Eq. 14 on position (2x2) and orientation (1x1, on the circle) apart, in covariance form
    as :func:`~inhand.estimation.gaussian_fusion.fuse_gaussians` (cross terms dropped); None
    where a sum of covariances is singular (the product is then undefined)."""
    (m1, S1), (m2, S2) = e1, e2
    a, b, c = S1[0][0] + S2[0][0], S1[0][1] + S2[0][1], S1[1][1] + S2[1][1]
    mid, rad = 0.5 * (a + c), math.hypot(0.5 * (a - c), b)  # eigenvalues mid -+ rad
    if mid - rad <= _SINGULAR_RTOL * max(mid + rad, _TINY):
        return None
    det = a * c - b * b
    i00, i01, i11 = c / det, -b / det, a / det  # (S1 + S2)^-1
    k00, k01 = S1[0][0] * i00 + S1[0][1] * i01, S1[0][0] * i01 + S1[0][1] * i11
    k10, k11 = S1[1][0] * i00 + S1[1][1] * i01, S1[1][0] * i01 + S1[1][1] * i11  # K = S1 (.)^-1
    dx, dy = m2[0] - m1[0], m2[1] - m1[1]
    x, y = m1[0] + k00 * dx + k01 * dy, m1[1] + k10 * dx + k11 * dy
    p00 = S1[0][0] - (k00 * S1[0][0] + k01 * S1[1][0])
    p01 = S1[0][1] - (k00 * S1[0][1] + k01 * S1[1][1])
    p10 = S1[1][0] - (k10 * S1[0][0] + k11 * S1[1][0])
    p11 = S1[1][1] - (k10 * S1[0][1] + k11 * S1[1][1])
    p01 = p10 = 0.5 * (p01 + p10)
    total = S1[2][2] + S2[2][2]
    if total <= _SINGULAR_RTOL * max(total, _TINY):
        return None
    k = S1[2][2] / total
    th = wrap(m1[2] + k * wrap(m2[2] - m1[2]))
    v = S1[2][2] - k * S1[2][2]
    return (x, y, th), [[p00, p01, 0.0], [p10, p11, 0.0], [0.0, 0.0, v]]
