"""The rigid twist that best explains point velocities, in plain floats (the well-posed case).

Points p_i of a rigid body move at v_i = v_O + omega x (p_i - p_ref). Given k measured (p_i, v_i)
and weights w_i > 0, the least-squares twist minimises sum w_i |v_O + omega x r_i - v_i|^2 with
r_i = p_i - p_ref. With the weighted centroids r_c, v_c and s_i = r_i - r_c, u_i = v_i - v_c the
cost splits: the velocity at the centroid is v_c, so v_O = v_c - omega x r_c, and omega solves
the 3x3 normal equations

    M omega = sum w_i s_i x u_i,    M = sum w_i (|s_i|^2 I - s_i s_i^T),

M being the points' inertia about their centroid (positive definite unless the points lie on a
line). This is the same minimiser as the stacked 3k x 6 least squares, at a few microseconds
instead of a numpy ``lstsq``; it declines (returns None) where that minimiser is not unique
beyond doubt, so a caller keeps ``lstsq``'s minimum-norm answer for those cases.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from inhand.spatial.float_rotations import Vec

__all__ = ["MIN_SPREAD", "rigid_twist_floats"]

MIN_SPREAD = 1e-3
"""Default least eigenvalue ratio of M for the float solve (its error is ~1e-16 / ratio)."""
_RANK_MARGIN = 1e3
"""The stacked system's singular value ratio must exceed this x rcond."""


def rigid_twist_floats(
    P: Sequence[Sequence[float]],
    V: Sequence[Sequence[float]],
    p_ref: Sequence[float],
    weights: Sequence[float] | None = None,
    *,
    rcond: float,
    min_spread: float = MIN_SPREAD,
) -> tuple[Vec, Vec, float] | None:
    """The least-squares twist (v_O, omega) of k finite point velocities, or None.

    Args:
        P: the points p_i, m, k (x, y, z) triples.
        V: their velocities v_i, m/s, k triples.
        p_ref: the point v_O refers to, m.
        weights: w_i > 0 per point (all 1 when None).
        rcond: the rank cut-off of the stacked 3k x 6 system sqrt(W) A (singular values below
            rcond x the largest count as zero, as numpy ``lstsq``).
        min_spread: least lambda_min / lambda_max of M to solve in floats.

    Returns:
        (v_O (m/s), omega (rad/s), residual_rms (m/s): sqrt(sum w_i |e_i|^2 / sum w_i) with e_i
        the velocity no rigid motion explains), or None when k < 3, when 4 det M / tr(M)^3
        (<= lambda_min / lambda_max) is under ``min_spread`` (the points near a line), or when
        the stacked system's rank might be below 6 at ``rcond``: sqrt(W) A = Q D T with
        D = diag(sqrt(sum w) I, M^1/2) and T = [[I, -[r_c]x], [0, I]], |T| and |T^-1| <= 1 +
        |r_c|, so its singular value ratio is at least sqrt(min(sum w, lambda_min) / max(sum w,
        lambda_max)) / (1 + |r_c|)^2, which must exceed 1000 rcond.
    """
    k = len(P)
    if k < 3:
        return None
    ox, oy, oz = p_ref
    ws = [1.0] * k if weights is None else list(weights)
    sw = rx = ry = rz = vx = vy = vz = 0.0
    for (px, py, pz), (qx, qy, qz), wi in zip(P, V, ws, strict=True):
        sw += wi
        rx, ry, rz = rx + wi * (px - ox), ry + wi * (py - oy), rz + wi * (pz - oz)
        vx, vy, vz = vx + wi * qx, vy + wi * qy, vz + wi * qz
    rx, ry, rz, vx, vy, vz = rx / sw, ry / sw, rz / sw, vx / sw, vy / sw, vz / sw
    cx, cy, cz = ox + rx, oy + ry, oz + rz  # the centroid, m
    xx = yy = zz = xy = xz = yz = bx = by = bz = 0.0
    S = []
    for (px, py, pz), (qx, qy, qz), wi in zip(P, V, ws, strict=True):
        sx, sy, sz, ux, uy, uz = px - cx, py - cy, pz - cz, qx - vx, qy - vy, qz - vz
        S.append((sx, sy, sz, ux, uy, uz))
        xx, yy, zz = xx + wi * sx * sx, yy + wi * sy * sy, zz + wi * sz * sz
        xy, xz, yz = xy + wi * sx * sy, xz + wi * sx * sz, yz + wi * sy * sz
        bx, by, bz = (
            bx + wi * (sy * uz - sz * uy),
            by + wi * (sz * ux - sx * uz),
            bz + wi * (sx * uy - sy * ux),
        )
    m00, m11, m22, m01, m02, m12 = yy + zz, xx + zz, xx + yy, -xy, -xz, -yz
    c00, c11, c22 = m11 * m22 - m12 * m12, m00 * m22 - m02 * m02, m00 * m11 - m01 * m01
    c01, c02, c12 = m02 * m12 - m01 * m22, m01 * m12 - m02 * m11, m01 * m02 - m00 * m12
    det = m00 * c00 + m01 * c01 + m02 * c02
    tr = m00 + m11 + m22
    lam_min = 4.0 * det / (tr * tr) if tr > 0.0 else 0.0  # <= M's smallest eigenvalue
    grow = 1.0 + math.sqrt(rx * rx + ry * ry + rz * rz)
    if not (
        lam_min >= min_spread * tr
        and min(sw, lam_min) > (_RANK_MARGIN * rcond * grow * grow) ** 2 * max(sw, tr)
    ):
        return None
    wx = (c00 * bx + c01 * by + c02 * bz) / det
    wy = (c01 * bx + c11 * by + c12 * bz) / det
    wz = (c02 * bx + c12 * by + c22 * bz) / det
    e2 = 0.0  # sum w_i |omega x s_i - u_i|^2, the residual at each contact
    for (sx, sy, sz, ux, uy, uz), wi in zip(S, ws, strict=True):
        ex, ey, ez = wy * sz - wz * sy - ux, wz * sx - wx * sz - uy, wx * sy - wy * sx - uz
        e2 += wi * (ex * ex + ey * ey + ez * ez)
    v_O = (vx - (wy * rz - wz * ry), vy - (wz * rx - wx * rz), vz - (wx * ry - wy * rx))
    return v_O, (wx, wy, wz), math.sqrt(e2 / sw)
