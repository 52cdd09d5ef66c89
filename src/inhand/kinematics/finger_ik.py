"""Closed-form inverse kinematics of an Allegro-like finger (s1 Sec. II.D and III, Paul's method).

A FINGER is a plane joint about z (j0), then flexion joints about y with links along z: j0 sets
the working plane, a planar 3R chain places the point and sets the in-plane angle
phi = q1 + q2 + q3. A THUMB has one leading joint (abduction) before such a plane joint and two
flexion joints: it is solved for position with the leading joint held (s1 Sec. III). The point
p_L is fixed in the distal link frame L; its y offset (along the flexion axes) is absorbed in
the plane angle.

If the wanted phi (FINGER) or the held q0 (THUMB) has no solution inside the limits, a 1-D
search takes the nearest value that has one (candidates, then regula falsi to the boundary). A
target nothing inside the limits reaches gives ``reachable=False`` and the least-error
configuration (bounded Levenberg-Marquardt from q_current and from the best of a joint grid).

:class:`ClosedFormFingerIk` is this closed form as a chain IK solver (the default solver of a
FINGER / THUMB :class:`~inhand.kinematics.hand.FingerKinematics`); :func:`solve_finger_ik` on a
GENERIC finger calls that finger's own solver instead, so controllers run on any hand.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import reduce
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError, ModelError
from inhand.kinematics.chain import SerialChain, forward_kinematics
from inhand.kinematics.finger_kind import FingerKind
from inhand.kinematics.tip_chain import IkResult

if TYPE_CHECKING:
    from inhand.kinematics.hand import FingerKinematics

__all__ = ["ClosedFormFingerIk", "IkResult", "prepare_finger_ik", "solve_finger_ik"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
Vec = tuple[float, ...]  # a 3-vector as floats
_Plane = tuple[float, float, list[tuple[float, float, float, float]]]  # see _finger_plane
_TOL = 1e-9  # rad a closed-form angle may pass a limit (it is then clipped onto it)
_COARSE = 128  # search candidates spread over the parameter's range
_NEAR = np.outer(0.004 * 2.0 ** np.arange(10), [-1.0, 1.0]).ravel()  # rad from the centre
_TABLE = 4  # grid values per joint of the least-error starts


@dataclass(frozen=True)
class _Structure:
    """A finger's chain in the reduced form (derived from its SerialChain).

    P is the plane joint's frame at plane angle 0; R_WP = M0 + sin(q0) M1 + (1 - cos(q0)) M2 and
    p_WP = v0 + sin(q0) v1 + (1 - cos(q0)) v2 (Rodrigues in the THUMB's q0; M1 = M2 = 0 etc. for a
    FINGER). ``table_R``, ``table_p``: X_WL of a joint grid (starts of the least-error search).
    """

    lead: int  # joints before the plane joint: 0 (FINGER) or 1 (THUMB)
    d0: float  # plane-joint origin to the first flexion axis along z, m
    links: tuple[float, ...]  # flexion axis to the next one along z, m
    lower: FloatArray
    upper: FloatArray
    lo: list[float]
    hi: list[float]
    lo_tol: list[float]  # lo - _TOL, hi + _TOL: where a closed-form angle counts as in limits
    hi_tol: list[float]
    M: FloatArray  # (3, 3, 3)
    v: FloatArray  # (3, 3)
    a_W0: FloatArray  # THUMB: the leading joint's axis in {W}
    p_W0: FloatArray  # THUMB: the leading joint's origin in {W}
    table: FloatArray  # (n, dof)
    table_R: FloatArray  # (n, 3, 3)
    table_p: FloatArray  # (n, 3)
    Mf: tuple[tuple[float, ...], ...]  # M as three row-major 9-tuples (the float hot path)
    vf: tuple[tuple[float, ...], ...]  # v as three 3-tuples
    coarse: FloatArray  # (_COARSE,) the search's candidates spread over the parameter's range


_CACHE: dict[tuple[int, FingerKind], tuple[SerialChain, _Structure]] = {}


def _structure(chain: SerialChain, kind: FingerKind) -> _Structure:
    """The reduced form of a finger's chain, memoised per (SerialChain object, kind)."""
    hit = _CACHE.get((id(chain), kind))
    if hit is not None and hit[0] is chain:
        return hit[1]
    if kind is FingerKind.GENERIC:
        raise ModelError(f"finger {chain.name}: a GENERIC finger has no closed-form IK")
    lead, joints = int(kind is FingerKind.THUMB), chain.joints
    ok = len(joints) == 4 and bool(np.allclose(joints[lead].axis_J, [0.0, 0.0, 1.0]))
    for j in joints[lead + 1 :]:
        ok &= bool(np.allclose(j.axis_J, [0, 1, 0]) and np.allclose(j.X_PJ[:3, :3], np.eye(3)))
        ok &= bool(np.allclose(j.X_PJ[:2, 3], 0.0))
    if not ok:
        raise ModelError(f"finger {chain.name}: closed-form IK needs 4 joints: {lead} leading, "
                         "a plane joint about +z, flexion joints about +y along z")  # fmt: skip
    X_W0, X_0P = joints[0].X_PJ, joints[1].X_PJ if lead else np.eye(4)
    u = np.asarray(joints[0].axis_J, dtype=float) * lead
    K = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    A = [X_W0[:3, :3] @ B for B in (np.eye(3), K, K @ K)]
    offsets = [float(j.X_PJ[2, 3]) for j in joints[lead + 1 :]]
    lower, upper = chain.lower, chain.upper
    grid = np.linspace(lower, upper, _TABLE).T
    table = np.stack(np.meshgrid(*grid, indexing="ij"), axis=-1).reshape(-1, 4)
    X = np.stack([forward_kinematics(chain, q) for q in table])
    M = np.stack([Ak @ X_0P[:3, :3] for Ak in A])
    v = np.stack([Ak @ X_0P[:3, 3] for Ak in A]) + np.outer([1.0, 0.0, 0.0], X_W0[:3, 3])
    st = _Structure(
        lead=lead, d0=offsets[0], links=tuple(offsets[1:]), lower=lower, upper=upper,
        lo=lower.tolist(), hi=upper.tolist(), M=M, v=v,
        lo_tol=[x - _TOL for x in lower.tolist()], hi_tol=[x + _TOL for x in upper.tolist()],
        a_W0=X_W0[:3, :3] @ u, p_W0=X_W0[:3, 3].copy(),
        table=table, table_R=X[:, :3, :3], table_p=X[:, :3, 3],
        Mf=tuple(tuple(Mk.ravel().tolist()) for Mk in M), vf=tuple(tuple(vk.tolist()) for vk in v),
        coarse=np.linspace(*_range(lead, lower.tolist(), upper.tolist()), _COARSE),
    )  # fmt: skip
    _CACHE[(id(chain), kind)] = (chain, st)
    return st


def _range(lead: int, lo: list[float], hi: list[float]) -> tuple[float, float]:
    """The search parameter's range: q0's limits (THUMB), or the sums of the flexion limits."""
    return (lo[0], hi[0]) if lead else (sum(lo[1:]), sum(hi[1:]))


def _wrap(a: Any) -> Any:
    """Angles (floats or arrays) wrapped into [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


_SCALAR = SimpleNamespace(maximum=max)
"""What :func:`_violation` needs of numpy, on floats."""


def _plane_frame(st: _Structure, q0: Any) -> tuple[FloatArray, FloatArray]:
    """R_WP (3, 3), p_WP (3,) at the leading angle q0; (N, 3, 3), (N, 3) for an array q0."""
    if not st.lead:
        return st.M[0], st.v[0]
    if isinstance(q0, float):
        s, c1 = math.sin(q0), 1.0 - math.cos(q0)
        return st.M[0] + s * st.M[1] + c1 * st.M[2], st.v[0] + s * st.v[1] + c1 * st.v[2]
    w = np.stack([np.ones_like(q0), np.sin(q0), 1.0 - np.cos(q0)], axis=-1)
    return np.einsum("nk,kij->nij", w, st.M), w @ st.v


def _plane_f(st: _Structure, q0: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """:func:`_plane_frame` in floats: R_WP row-major (9,), p_WP (3,), at the float q0."""
    (M0, M1, M2), (v0, v1, v2) = st.Mf, st.vf
    if not st.lead:
        return M0, v0
    s, c1 = math.sin(q0), 1.0 - math.cos(q0)
    R = tuple([a + s * b + c1 * c for a, b, c in zip(M0, M1, M2, strict=True)])
    return R, tuple([a + s * b + c1 * c for a, b, c in zip(v0, v1, v2, strict=True)])


def _in_plane(st: _Structure, q0: float, t_W: Vec) -> Vec:
    """The point t_W ({W}, floats) in the plane frame P at the leading angle q0: R^T (t - p)."""
    R, p = _plane_f(st, q0)
    dx, dy, dz = t_W[0] - p[0], t_W[1] - p[1], t_W[2] - p[2]
    return (
        R[0] * dx + R[3] * dy + R[6] * dz,
        R[1] * dx + R[4] * dy + R[7] * dz,
        R[2] * dx + R[5] * dy + R[8] * dz,
    )


def _branches_f(
    st: _Structure, t_W: Vec, p_L: Any, s: Any, only: int | None = None, in_plane: bool = False
) -> list[tuple[int, list[float], float]]:
    """Branches k = 2 side + elbow of the closed form at the float parameter s (all four, or
    ``only``; with ``in_plane``, those of a side whose plane angle is within its limits).

    ``s`` is (phi on side +, phi on side -) for a FINGER, q0 for a THUMB. Returns per branch
    (k, angles of the finger, excess): the branch exists where excess <= 0 (out-of-range cos of
    the elbow, or the plane offset); the limits are not checked. :func:`_branches_batched` is
    the same on arrays of candidates (a test holds the two equal).
    """
    tx, ty, tz = _in_plane(st, s if st.lead else 0.0, t_W)
    px, py, pz = p_L
    tz, disc = tz - st.d0, tx * tx + ty * ty - py * py
    x_abs, l1 = math.sqrt(max(disc, 0.0)), st.links[0]
    lead = st.lead
    # THUMB: p_L rides on the last link: a 2R chain (l1, |p_L in x-z|) with an angle offset
    l2, offset = (math.hypot(px, pz), math.atan2(px, pz)) if lead else (st.links[1], 0.0)
    two_l1l2, l1l1, l2l2 = 2.0 * l1 * l2, l1 * l1, l2 * l2
    heading = math.atan2(ty, tx)
    atan2, cos, sin, pi, tau = math.atan2, math.cos, math.sin, math.pi, 2.0 * math.pi
    out = []
    for i in (0, 1) if only is None else (only // 2,):
        xP = (1.0 - 2.0 * i) * x_abs
        theta = (heading - atan2(py, xP) + pi) % tau - pi
        if in_plane and not st.lo_tol[lead] <= theta <= st.hi_tol[lead]:
            continue
        wx, wz = xP, tz
        if not lead:
            c, sn = cos(s[i]), sin(s[i])
            wx, wz = xP - (px * c + pz * sn), tz - (pz * c - px * sn)
        cos2 = (wx * wx + wz * wz - l1l1 - l2l2) / two_l1l2
        excess = max(abs(cos2) - 1.0, -disc)
        b_abs = math.acos(min(max(cos2, -1.0), 1.0))
        reach = atan2(wx, wz)
        for e in (0, 1) if only is None else (only % 2,):
            b = (1.0 - 2.0 * e) * b_abs
            a1 = (reach - atan2(l2 * sin(b), l1 + l2 * cos(b)) + pi) % tau - pi
            if lead:
                angles = [s, theta, a1, (b - offset + pi) % tau - pi]
            else:
                angles = [theta, a1, b, (s[i] - a1 - b + pi) % tau - pi]
            out.append((2 * i + e, angles, excess))
    return out


def _violation(xp: Any, st: _Structure, angles: Any, excess: Any) -> list[Any]:
    """Constraints of a branch, feasible where all <= _TOL: 1e3 x the reach excess (the elbow
    then ends ~1e-6 rad from straight), then max(lower - q, q - upper) per joint, rad."""
    over = [xp.maximum(lo - x, x - hi) for x, lo, hi in zip(angles, st.lo, st.hi, strict=True)]
    return [1e3 * excess, *over]


def _branch(st: _Structure, t_W: Vec, p_L: Any, s: float, k: int) -> Any:
    """Branch k at the float parameter s: (its constraints, its angles)."""
    return _branch_fn(st, t_W, p_L, k)(s)


def _branch_fn(st: _Structure, t_W: Vec, p_L: Any, k: int, plane: _Plane | None = None) -> Any:
    """Branch k as a function of the float parameter s, s -> (its constraints, its angles):
    :func:`_branch` with a FINGER's plane work (:func:`_finger_plane`, or ``plane``) done once."""
    if st.lead:

        def thumb(s: float) -> Any:
            ((_, a, excess),) = _branches_f(st, t_W, p_L, s, k)
            return _violation(_SCALAR, st, a, excess), a

        return thumb
    pl = _finger_plane(st, t_W, p_L) if plane is None else plane
    side, rows = k // 2, [k]
    v0 = pl[2][side][3]

    def finger(s: float) -> Any:
        ((e3, a),) = _finger_side(st, p_L, pl, side, s, rows)
        return _constraints(st, e3, v0, a), a

    return finger


def _finger_plane(st: _Structure, t_W: Vec, p_L: Any) -> _Plane:
    """A FINGER's target in its plane, which phi does not move: tz (from the first flexion
    axis), the plane offset's discriminant and per side (xP, the plane angle before and after
    wrapping, its constraint), in :func:`_branches_f`'s arithmetic."""
    tx, ty, tz = _in_plane(st, 0.0, t_W)
    py = p_L[1]
    disc = tx * tx + ty * ty - py * py
    x_abs, heading = math.sqrt(max(disc, 0.0)), math.atan2(ty, tx)
    lo, hi, pi = st.lo[0], st.hi[0], math.pi
    sides = []
    for sign in (1.0, -1.0):
        xP = sign * x_abs
        raw = heading - math.atan2(py, xP)
        theta = (raw + pi) % (2.0 * pi) - pi
        sides.append((xP, raw, theta, max(lo - theta, theta - hi)))
    return tz - st.d0, disc, sides


def _finger_side(
    st: _Structure, p_L: Any, plane: _Plane, side: int, s: float, rows: list[int]
) -> list[tuple[float, list[float]]]:
    """A FINGER's branches ``rows`` of one side at phi = s, from its :func:`_finger_plane`: per
    row (1e3 x its reach excess, its angles), the arithmetic of :func:`_branches_f` (and so of
    :func:`_branches_batched`: a test holds them equal)."""
    tz, disc, sides = plane
    xP, theta = sides[side][0], sides[side][2]
    (px, _, pz), (l1, l2) = p_L, st.links
    atan2, cos, sin, pi, tau = math.atan2, math.cos, math.sin, math.pi, 2.0 * math.pi
    c, sn = cos(s), sin(s)
    wx, wz = xP - (px * c + pz * sn), tz - (pz * c - px * sn)
    cos2 = (wx * wx + wz * wz - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    e3 = 1e3 * max(abs(cos2) - 1.0, -disc)
    b_abs, reach, out = math.acos(min(max(cos2, -1.0), 1.0)), atan2(wx, wz), []
    for k in rows:
        b = (1.0 - 2.0 * (k % 2)) * b_abs
        a1 = (reach - atan2(l2 * sin(b), l1 + l2 * cos(b)) + pi) % tau - pi
        out.append((e3, [theta, a1, b, (s - a1 - b + pi) % tau - pi]))
    return out


def _constraints(st: _Structure, e3: float, v0: float, a: list[float]) -> list[float]:
    """:func:`_violation` on floats, of a FINGER branch: 1e3 x excess, then per joint
    max(lo - x, x - hi), spelt out (as max: the first unless the second exceeds it)."""
    (_, lo1, lo2, lo3), (_, hi1, hi2, hi3), (_, a1, b, a3) = st.lo, st.hi, a
    u1, w1, u2, w2, u3, w3 = lo1 - a1, a1 - hi1, lo2 - b, b - hi2, lo3 - a3, a3 - hi3
    return [e3, v0, w1 if w1 > u1 else u1, w2 if w2 > u2 else u2, w3 if w3 > u3 else u3]


def _in_limits(
    st: _Structure, t_W: Vec, p_L: Any, s: Any, plane: _Plane | None = None
) -> list[list[float]]:
    """The in-limit solutions (dof,) of all branches at the float parameter s, clipped onto the
    limits (the hot path: :func:`_violation`'s test, short-circuited; a FINGER's branches from
    its :func:`_finger_plane`, or ``plane``)."""
    (l0, l1, l2, l3), (h0, h1, h2, h3) = st.lo_tol, st.hi_tol
    if st.lead:
        rows = [(1e3 * excess, a) for _, a, excess in _branches_f(st, t_W, p_L, s, in_plane=True)]
    else:  # a side whose plane angle is out of limits has no solution
        pl = _finger_plane(st, t_W, p_L) if plane is None else plane
        rows = []
        for i in (0, 1):
            if l0 <= pl[2][i][2] <= h0:
                rows += _finger_side(st, p_L, pl, i, s[i], [2 * i, 2 * i + 1])
    out = []
    for e3, a in rows:
        x0, x1, x2, x3 = a
        if e3 <= _TOL and l0 <= x0 <= h0 and l1 <= x1 <= h1 and l2 <= x2 <= h2 and l3 <= x3 <= h3:
            out.append(_clip_f(a, st.lo, st.hi))
    return out


def _clip_f(x: Any, lo: list[float], hi: list[float]) -> list[float]:
    """min(max(x, lo), hi) per entry, spelt out (as max and min: the first unless passed)."""
    out = []
    for v, a, b in zip(x, lo, hi, strict=True):
        m = a if a > v else v
        out.append(b if b < m else m)
    return out


_RANKS = 4  # FINGER search: candidates per side tried nearest-first, in floats, for every branch
_SURVIVORS = 24  # then at most as many per branch passing its reach and elbow test, else the grid


def _search(st: _Structure, t_W: FloatArray, p_L: Any, centre: Any, window: float) -> Any:
    """:func:`_search_grid`'s solution, for a FINGER without the full grid where it can.

    A branch's pick is its feasible candidate nearest the centre (the first on ties), so the
    candidates are tried in that order (:func:`_nearest_feasible`). The full grid answers when
    that cannot tell a pick cheaply, and when no branch has a pick (its candidate nearest to
    feasible is then wanted).

    The candidates are evaluated in plain floats (``math``) here and as numpy arrays in the
    full grid: the two give the same solution bit for bit where numpy's float64 sin, cos,
    arccos and arctan2 are libm's (its scalar loops, as on the development VM); with numpy's
    AVX-512 versions they may differ in the last bit, and a candidate exactly at a limit may
    then be judged differently (tests/kinematics/test_fast_paths.py checks which holds).

    Returns (the solution or None, the candidate nearest to feasible, clipped; None with a
    solution).
    """
    if st.lead:
        return _search_grid(st, t_W, p_L, centre, window)
    t_f = _vec3(t_W)
    plane = _finger_plane(st, t_f, p_L)
    cen, n = np.array(centre)[:, None], len(st.coarse)  # (2, 1)
    grid = np.empty((2, n + len(_NEAR)))  # _search_grid's candidates, side by side
    grid[:, :n], grid[:, n:] = st.coarse, cen + _NEAR
    to_c = _wrap(cen - grid)
    dist = np.abs(to_c)
    inside = (dist <= window).sum(axis=1).tolist()  # per side: sorted, they lead
    order = [o[:m] for o, m in zip(dist.argsort(axis=1, kind="stable"), inside, strict=True)]
    picks = _nearest_feasible(st, p_L, plane, grid, order)
    if picks is None or not any(picks):
        return _search_grid(st, t_W, p_L, centre, window)
    best: Any = None
    score = math.inf
    for k, pick in enumerate(picks):
        if pick is not None:
            j, v, q = pick
            a, branch = grid.item(k // 2, j), _branch_fn(st, t_f, p_L, k, plane)
            x, q = _to_boundary(st, t_f, p_L, k, a, a + to_c.item(k // 2, j), q, branch, v)
            if abs(_wrap(centre[k // 2] - x)) < score:
                best, score = q, abs(_wrap(centre[k // 2] - x))
    return np.clip(best, st.lower, st.upper), None


def _nearest_feasible(
    st: _Structure, p_L: Any, plane: _Plane, grid: FloatArray, order: list[IntArray]
) -> list[Any] | None:
    """Per FINGER branch its first feasible candidate in ``order`` (its side's): (its index,
    constraints, angles), or None where it has none; None where that was not told cheaply.

    A side whose plane angle is out of limits has none (phi does not move it); the first
    _RANKS candidates are tried for every branch, then those passing the branch's reach and
    elbow-limit tests (:func:`_reach_and_elbow`) if no more than _SURVIVORS do.
    """
    todo = [1e3 * -plane[1] <= _TOL and plane[2][k // 2][3] <= _TOL for k in range(4)]
    picks: list[Any] = [None] * 4
    for i in (0, 1):
        head, rows = order[i][:_RANKS].tolist(), [k for k in (2 * i, 2 * i + 1) if todo[k]]
        for j in head:
            if not rows:
                break
            for k, v, q in _finger_rows(st, p_L, plane, i, grid.item(i, j), rows):
                if max(v) <= _TOL:
                    picks[k] = (j, v, q)
            rows = [k for k in rows if picks[k] is None]
        rest = order[i][_RANKS:]
        for k in rows:
            tail = rest[_reach_and_elbow(st, p_L, plane, i, grid[i], k)[rest]].tolist()
            if len(tail) > _SURVIVORS:
                return None
            for j in tail:
                ((_, v, q),) = _finger_rows(st, p_L, plane, i, grid.item(i, j), [k])
                if max(v) <= _TOL:
                    picks[k] = (j, v, q)
                    break
    return picks


def _finger_rows(
    st: _Structure, p_L: Any, plane: _Plane, side: int, s: float, rows: list[int]
) -> list[tuple[int, list[float], list[float]]]:
    """(k, constraints, angles) of a FINGER's branches ``rows`` of one side at phi = s."""
    v0, found = plane[2][side][3], _finger_side(st, p_L, plane, side, s, rows)
    return [(k, _constraints(st, e3, v0, a), a) for k, (e3, a) in zip(rows, found, strict=True)]


def _reach_and_elbow(
    st: _Structure, p_L: Any, plane: _Plane, side: int, s: FloatArray, k: int
) -> NDArray[np.bool_]:
    """Where FINGER branch k of a side passes the reach and elbow-limit constraints at the
    candidates s (n,): :func:`_branches_batched`'s arithmetic, so a candidate failing here
    fails there."""
    tz, disc, sides = plane
    (px, _, pz), (l1, l2), xP = p_L, st.links, sides[side][0]
    c, sn = np.cos(s), np.sin(s)
    wx, wz = xP - (px * c + pz * sn), tz - (pz * c - px * sn)
    cos2 = (wx * wx + wz * wz - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    b = (1.0 - 2.0 * (k % 2)) * np.arccos(np.clip(cos2, -1.0, 1.0))
    ok = 1e3 * np.maximum(np.abs(cos2) - 1.0, -disc) <= _TOL
    return ok & (st.lo[2] - b <= _TOL) & (b - st.hi[2] <= _TOL)


def _search_grid(st: _Structure, t_W: FloatArray, p_L: Any, centre: Any, window: float) -> Any:
    """The in-limit solution whose parameter (phi per side for a FINGER, q0 for a THUMB) is
    nearest ``centre`` within ``window``: candidates spread over the range and at geometric
    distances from the centre, then, per branch, regula falsi to the feasible boundary.

    Returns (the solution or None, the candidate nearest to feasible, clipped: an LM start).
    """
    grids = [np.concatenate([st.coarse, c + _NEAR]) for c in centre]
    n, t_f = len(grids[0]), _vec3(t_W)
    branches = _branches_batched(st, t_W, p_L, grids)  # (4, n) per angle: branch k = row k
    side = [0, 0, 1, 1]
    params = np.stack([grids[i] for i in side])
    to_c = _wrap(np.array([centre[i] for i in side])[:, None] - params)
    angles_all, excess = branches
    viol = reduce(np.maximum, _violation(np, st, angles_all, excess))
    near = int(np.argmin(viol))  # the first least violation, branch by branch
    near_miss = [float(a[near // n, near % n]) for a in angles_all]
    ok = (viol <= _TOL) & (np.abs(to_c) <= window)
    pick = np.argmin(np.where(ok, np.abs(to_c), np.inf), axis=1).tolist()
    best, score = None, np.inf
    for row in np.flatnonzero(ok.any(axis=1)).tolist():
        i = pick[row]
        a = float(params[row, i])
        q = [float(x[row, i]) for x in angles_all]
        x, q = _to_boundary(st, t_f, p_L, row, a, a + float(to_c[row, i]), q)
        if abs(_wrap(centre[side[row]] - x)) < score:
            best, score = q, abs(_wrap(centre[side[row]] - x))
    clip = np.clip(near_miss, st.lower, st.upper)
    return (None if best is None else np.clip(best, st.lower, st.upper)), clip


def _branches_batched(
    st: _Structure, t_W: FloatArray, p_L: Any, grids: list[FloatArray]
) -> tuple[list[FloatArray], FloatArray]:
    """:func:`_branches_f` on every candidate of both sides at once: per joint angle a (4, n)
    array whose row k is branch k (side k // 2, elbow k % 2), and the reach excess (4, n).

    ``grids`` holds the candidate parameters per side (phi for a FINGER; for a THUMB the q0
    grid, the same on both sides).
    """
    n = len(grids[0])
    if st.lead:
        R, p = _plane_frame(st, grids[0])
        tx, ty, tz = np.einsum("...ji,...j->i...", R, t_W - p)  # (n,) each
    else:
        tx, ty, tz = (np.full(n, v) for v in _in_plane(st, 0.0, _vec3(t_W)))
    px, py, pz = p_L
    tz, disc = tz - st.d0, tx * tx + ty * ty - py * py
    x_abs, l1 = np.sqrt(np.maximum(disc, 0.0)), st.links[0]
    l2, offset = (math.hypot(px, pz), math.atan2(px, pz)) if st.lead else (st.links[1], 0.0)
    sign = np.array([[1.0], [1.0], [-1.0], [-1.0]])  # the side of each branch row
    elbow = np.array([[1.0], [-1.0], [1.0], [-1.0]])
    xP = sign * x_abs  # (4, n)
    theta = _wrap(np.arctan2(ty, tx) - np.arctan2(py, xP))
    wx, wz = xP, np.broadcast_to(tz, (4, n))
    s = np.stack([grids[0], grids[0], grids[1], grids[1]])
    if not st.lead:
        c, sn = np.cos(s), np.sin(s)
        wx, wz = xP - (px * c + pz * sn), tz - (pz * c - px * sn)
    cos2 = (wx * wx + wz * wz - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    excess = np.maximum(np.abs(cos2) - 1.0, -disc)
    b = elbow * np.arccos(np.clip(cos2, -1.0, 1.0))
    a1 = _wrap(np.arctan2(wx, wz) - np.arctan2(l2 * np.sin(b), l1 + l2 * np.cos(b)))
    if st.lead:
        return [s, theta, a1, _wrap(b - offset)], excess
    return [theta, a1, b, _wrap(s - a1 - b)], excess


def _to_boundary(
    st: _Structure,
    t_W: Any,
    p_L: Any,
    k: int,
    a: float,
    b: float,
    q: Any,
    branch: Any = None,
    va: Any = None,
) -> Any:
    """Regula falsi (Illinois) on branch k from a feasible a toward an infeasible b: the
    feasible parameter nearest b found and its angles (given: :func:`_branch_fn`'s ``branch``
    and the constraints ``va`` at a, else they are found)."""
    branch = _branch_fn(st, t_W, p_L, k) if branch is None else branch
    va, vb = branch(a)[0] if va is None else va, branch(b)[0]
    j = _argmax(vb)  # the binding constraint
    fa, fb, last = va[j], vb[j], 0
    for _ in range(30):
        x = (a * fb - b * fa) / (fb - fa) if fb != fa else 0.5 * (a + b)
        x = x if min(a, b) < x < max(a, b) else 0.5 * (a + b)
        vx, qx = branch(x)
        if max(vx) <= _TOL:
            a, va, q = x, vx, qx
            if max(vx) >= -_TOL:
                break
            fa, fb, last = vx[j], (fb * 0.5 if last == -1 else fb), -1
        else:
            b, j = x, _argmax(vx)
            fa, fb, last = (va[j] * 0.5 if last == 1 else va[j]), vx[j], 1
        if abs(b - a) < 1e-12:
            break
    return a, q


def _argmax(values: list[float]) -> int:
    """Index of the first largest value (``np.argmax`` on a short list, without numpy)."""
    return max(range(len(values)), key=values.__getitem__)


def _slide(st: _Structure, t_W: Vec, p_L: Any, q: FloatArray, centre: Any) -> Any:
    """From an in-limit solution q on a closed-form branch, its branch's solution nearest the
    centre (by regula falsi toward it); q itself if q is no exact solution."""
    x = float(q[0]) if st.lead else float(np.sum(q[1:]))
    for k in range(4):
        v, a = _branch(st, t_W, p_L, x, k)
        if max(v) <= _TOL and np.allclose(a, q, atol=1e-6):
            b = x + _wrap(centre[k // 2] - x)
            return np.clip(_to_boundary(st, t_W, p_L, k, x, b, a)[1], st.lower, st.upper)
    return q


def _point_jacobian(st: _Structure, q: FloatArray, p_L: Any) -> tuple[FloatArray, FloatArray]:
    """p_W (3,) of p_L at q and its Jacobian (3, dof) in {W}."""
    (px, py, pz), ql = p_L, q.tolist()
    n, x, z, c = len(ql) - st.lead - 1, 0.0, st.d0, 0.0
    d_cum = np.empty((3, n))  # d(x, y, z) / d(cumulative flexion angle k), before the plane turn
    for k, a in enumerate(ql[st.lead + 1 :]):
        c += a
        cc, sc = math.cos(c), math.sin(c)
        if k < n - 1:
            x, z = x + st.links[k] * sc, z + st.links[k] * cc
            d_cum[:, k] = (st.links[k] * cc, 0.0, -st.links[k] * sc)
        else:
            x, z = x + px * cc + pz * sc, z + pz * cc - px * sc
            d_cum[:, k] = (pz * cc - px * sc, 0.0, -pz * sc - px * cc)
    ct, stt = math.cos(ql[st.lead]), math.sin(ql[st.lead])
    Rz = np.array([[ct, -stt, 0.0], [stt, ct, 0.0], [0.0, 0.0, 1.0]])
    p_P = Rz @ np.array([x, py, z])
    R, o = _plane_frame(st, ql[0] if st.lead else 0.0)
    J = np.empty((3, len(ql)))
    J[:, st.lead] = R @ np.array([-p_P[1], p_P[0], 0.0])
    J[:, st.lead + 1 :] = R @ Rz @ np.cumsum(d_cum[:, ::-1], axis=1)[:, ::-1]
    p_W = R @ p_P + o
    if st.lead:
        J[:, 0] = np.cross(st.a_W0, p_W - st.p_W0)
    return p_W, J


def _point_f(st: _Structure, q: list[float], p_L: Any) -> Vec:
    """p_W of p_L at q (floats): :func:`_point_jacobian`'s point without its Jacobian."""
    (px, py, pz), x, z, c = p_L, 0.0, st.d0, 0.0
    cos, sin = math.cos, math.sin
    *flex, last = q[st.lead + 1 :]
    for length, a in zip(st.links, flex, strict=True):
        c += a
        x, z = x + length * sin(c), z + length * cos(c)
    c += last
    cc, sc = cos(c), sin(c)
    x, z = x + px * cc + pz * sc, z + pz * cc - px * sc
    ct, stt = cos(q[st.lead]), sin(q[st.lead])
    x_P, y_P = ct * x - stt * py, stt * x + ct * py
    R, o = _plane_f(st, q[0] if st.lead else 0.0)
    return (
        R[0] * x_P + R[1] * y_P + R[2] * z + o[0],
        R[3] * x_P + R[4] * y_P + R[5] * z + o[1],
        R[6] * x_P + R[7] * y_P + R[8] * z + o[2],
    )


def _lm(st: _Structure, q: FloatArray, t_W: FloatArray, p_L: Any) -> tuple[FloatArray, float]:
    """Bounded Levenberg-Marquardt (active set on the limits) from q: (q, error m)."""
    p, J = _point_jacobian(st, q, p_L)
    e = t_W - p
    err, lam = float(np.linalg.norm(e)), 1e-3 * float(np.sum(J * J))
    for _ in range(25):
        g = J.T @ e
        free = ~(((q <= st.lower + 1e-12) & (g < 0)) | ((q >= st.upper - 1e-12) & (g > 0)))
        if err < 1e-12 or not free.any():
            break
        Jf, step = J[:, free], np.zeros_like(q)
        step[free] = np.linalg.solve(Jf.T @ Jf + lam * np.eye(int(free.sum())), Jf.T @ e)
        q_new = np.clip(q + step, st.lower, st.upper)
        p_new, J_new = _point_jacobian(st, q_new, p_L)
        err_new = float(np.linalg.norm(t_W - p_new))
        if err_new >= err:
            lam *= 4.0
            continue
        gain = err - err_new
        q, e, err, J, lam = q_new, t_W - p_new, err_new, J_new, lam * 0.3
        if gain < 1e-7 and gain < 0.1 * err:  # slow: a residual problem has converged
            break
    return q, err


def _least_error(st: _Structure, starts: list[Any], t_W: FloatArray, p_L: FloatArray) -> Any:
    """Least position error inside the limits: LM from every start (q_cur, the search's nearest
    to feasible candidate), and from the best grid entry if it is nearer than their result."""
    runs = [_lm(st, s, t_W, p_L) for s in starts if s is not None]
    q, err = min(runs, key=lambda r: r[1])
    errs = np.linalg.norm(st.table_R @ p_L + st.table_p - t_W, axis=1)
    if float(np.min(errs)) < err:
        q, err = min(
            (q, err), _lm(st, st.table[int(np.argmin(errs))], t_W, p_L), key=lambda r: r[1]
        )
    return q


def _z_in_plane(st: _Structure, z_W: Vec, lead: float) -> Vec:
    """The direction z_W ({W}, floats) in the plane frame P at the leading angle lead."""
    R = _plane_f(st, lead)[0]
    zx, zy, zz = z_W
    return (
        R[0] * zx + R[3] * zy + R[6] * zz,
        R[1] * zx + R[4] * zy + R[7] * zz,
        R[2] * zx + R[5] * zy + R[8] * zz,
    )


def _phi_of(z_P: Vec, theta: float, default: float) -> float:
    """In-plane angle of the direction z_P (in P, :func:`_z_in_plane`) in the working plane at
    the plane angle theta (default if normal to it)."""
    x = math.cos(theta) * z_P[0] + math.sin(theta) * z_P[1]
    return math.atan2(x, z_P[2]) if math.hypot(x, z_P[2]) > 1e-9 else default


def _vec3(a: FloatArray) -> Vec:
    x, y, z = a.tolist()
    return (x, y, z)


def _floats(value: Any, n: int, name: str) -> tuple[float, ...]:
    """``value`` as n finite floats; ConfigError naming it otherwise (the per-tick check)."""
    if type(value) is tuple and len(value) == n:
        try:  # the controller's own floats, as they are (nan for any inf or nan)
            if math.isfinite(sum(value) * 0.0) and type(value[0] * 1.0) is float:
                return value
        except TypeError:  # not numbers: the checks below name them
            pass
    if isinstance(value, np.ndarray) and value.shape == (n,):
        x = tuple(value.tolist())
    else:
        try:
            a = np.asarray(value, dtype=float)
        except (TypeError, ValueError):  # not numbers
            a = np.zeros(0)
        x = tuple(a.tolist()) if a.shape == (n,) else ()
    if len(x) != n or not math.isfinite(sum(x) * 0.0):  # nan for any inf or nan
        raise ConfigError(f"{name} must be a finite array of shape {(n,)}, got {value!r}")
    return x


def _vector(value: Any, shape: tuple[int, ...], name: str) -> FloatArray:
    a = np.asarray(value, dtype=float)
    if a.shape != shape or not math.isfinite(float(a @ a)):
        raise ConfigError(f"{name} must be a finite array of shape {shape}, got {value!r}")
    return a


def prepare_finger_ik(finger: FingerKinematics) -> None:
    """Build the finger's reduced form now (its joint-grid table takes milliseconds), so the
    first control tick does not pay for it; nothing to do for a GENERIC finger."""
    if finger.kind is not FingerKind.GENERIC:
        _structure(finger.chain, finger.kind)


def solve_finger_ik(
    finger: FingerKinematics,
    p_W_target: ArrayLike,
    p_L: ArrayLike,
    q_current: ArrayLike,
    *,
    z_W_target: ArrayLike | None = None,
    tol_m: float = 1e-5,
    orientation_window_rad: float = math.pi,
) -> IkResult:
    """Joint angles placing the point p_L of the distal link at p_W_target (s1 Sec. II.D).

    FINGER: the plane joint from the target's direction, then the planar 3R chain for the
    position and phi = q1+q2+q3: phi of ``z_W_target`` projected into the working plane, or the
    current phi without one; if that phi has no in-limit solution, the nearest phi that has one
    (searched within ``orientation_window_rad``; beyond it the position is solved with phi as it
    falls). THUMB: q0 held, plane joint + planar 2R for the position; if that fails, the
    nearest q0 that works; ``z_W_target`` only enters the reported orientation error. Of several
    solutions the one nearest q_current wins. Cost on one core (measured 2026-12-17 on the
    development VM, docs/performance.md): ~25 us when the wanted phi / q0 works, ~0.1 ms with
    a FINGER's search (~0.4 ms with a THUMB's, or where the nearest feasible phi is far), a
    few ms when out of reach. The search can miss a feasible phi / q0 window narrower than its
    candidate spacing (~0.04 rad) and then takes a farther one.

    Args:
        finger: the finger (kind FINGER or THUMB; a GENERIC one is solved by its own
            ``ik_solver``, for position only: ``z_W_target`` and ``orientation_window_rad`` do
            not apply and ``reachable`` is its error below ``tol_m``).
        p_W_target: target of the point in {W}, m, shape (3,).
        p_L: the point in the distal link frame L, m, shape (3,) (e.g. ``finger.tip_center_L``).
        q_current: the finger's current joint angles, rad, shape (dof,).
        z_W_target: wanted direction of L's z axis in {W}, shape (3,), non-zero.
        tol_m: position error below which the target counts as reached, m.
        orientation_window_rad: how far the phi search may move from the wanted phi, rad.

    Returns:
        The IkResult; out of reach: ``reachable=False`` and the least-error in-limit q.

    Raises:
        ConfigError: malformed input (shapes, non-finite values, zero z_W_target, tol_m <= 0).
        ModelError: a FINGER / THUMB chain without the closed form's structure.
    """
    if finger.kind is FingerKind.GENERIC:
        return _own_solver(finger, p_W_target, p_L, q_current, tol_m)
    return _closed_form(
        _structure(finger.chain, finger.kind),
        p_W_target,
        p_L,
        q_current,
        z_W_target=z_W_target,
        tol_m=tol_m,
        orientation_window_rad=orientation_window_rad,
    )


def _own_solver(
    finger: FingerKinematics, p_W_target: ArrayLike, p_L: ArrayLike, q: ArrayLike, tol_m: float
) -> IkResult:
    """A GENERIC finger's own IK, its reachability judged at ``tol_m``."""
    if finger.ik_solver is None:
        raise ConfigError(f"finger {finger.name} is GENERIC but has no ik_solver")
    if not tol_m > 0:
        raise ConfigError(f"need tol_m > 0, got {tol_m!r}")
    t_W, p = _vector(p_W_target, (3,), "p_W_target"), _vector(p_L, (3,), "p_L")
    r = finger.ik_solver(finger.chain, p, t_W, _vector(q, (finger.chain.dof,), "q_current"))
    return dataclasses.replace(r, reachable=r.position_error_m < tol_m)


def _closed_form(
    st: _Structure,
    p_W_target: ArrayLike,
    p_L: ArrayLike,
    q_current: ArrayLike,
    *,
    z_W_target: ArrayLike | None,
    tol_m: float,
    orientation_window_rad: float,
) -> IkResult:
    """:func:`solve_finger_ik` on a chain's reduced form."""
    t_f = _floats(p_W_target, 3, "p_W_target")
    pl = list(_floats(p_L, 3, "p_L"))
    ql = _clip_f(_floats(q_current, len(st.lo), "q_current"), st.lo, st.hi)
    z_f = None if z_W_target is None else _floats(z_W_target, 3, "z_W_target")
    if z_f is not None and not z_f[0] * z_f[0] + z_f[1] * z_f[1] + z_f[2] * z_f[2] > 1e-24:
        raise ConfigError(f"z_W_target must be non-zero, got {z_W_target!r}")
    if not (tol_m > 0 and orientation_window_rad >= 0):
        raise ConfigError(f"need tol_m > 0 and orientation_window_rad >= 0, got {tol_m!r}, "
                          f"{orientation_window_rad!r}")  # fmt: skip
    phi_cur = sum(ql[st.lead + 1 :])
    z_P = None if z_f is None or st.lead else _z_in_plane(st, z_f, 0.0)  # a FINGER's P is fixed
    if st.lead:
        centre = (ql[0], ql[0])
        found = _in_limits(st, t_f, pl, ql[0])
    else:
        plane = _finger_plane(st, t_f, pl)
        centre = (phi_cur, phi_cur)
        if z_P is not None:  # the wanted phi depends on the branch's plane side
            centre = (_phi_of(z_P, plane[2][0][1], phi_cur), _phi_of(z_P, plane[2][1][1], phi_cur))
        found = _in_limits(st, t_f, pl, centre, plane)
    if found:
        qf = found[0] if len(found) == 1 else min(found, key=lambda x: sum(
            (a - b) * (a - b) for a, b in zip(x, ql, strict=True)))  # fmt: skip
        q = np.array(qf)
    else:  # the search (arrays from here on: a slower, rarer path)
        t_W, p, q_cur = np.array(t_f), np.array(pl), np.array(ql)
        hit, miss = _search(st, t_W, pl, centre, orientation_window_rad)
        if hit is None:  # least error; if exact, slide to the phi / q0 the candidates missed
            hit = _slide(st, t_f, pl, _least_error(st, [q_cur, miss], t_W, p), centre)
        q = hit
        qf = q.tolist()
    err = math.dist(_point_f(st, qf, pl), t_f)
    ori = 0.0
    if z_f is not None:
        z_q = z_P if z_P is not None else _z_in_plane(st, z_f, qf[0])  # THUMB: P moves with q0
        phi = sum(qf[st.lead + 1 :])
        ori = abs(_wrap(phi - _phi_of(z_q, qf[st.lead], phi)))
    return IkResult(q=q, reachable=err < tol_m, position_error_m=err, orientation_error_rad=ori)


@dataclass(frozen=True, kw_only=True)
class ClosedFormFingerIk:
    """The Allegro closed form (:func:`solve_finger_ik`, position only) as a chain IK solver.

    Attributes:
        kind: the finger's structure, FINGER or THUMB.
        tol_m: position error below which the target counts as reached, m.
    """

    kind: FingerKind
    tol_m: float = 1e-5

    def __post_init__(self) -> None:
        if self.kind is FingerKind.GENERIC:
            raise ConfigError("ClosedFormFingerIk needs kind FINGER or THUMB, got GENERIC")
        check_fields(self, positive=("tol_m",))

    def __call__(
        self, chain: SerialChain, p_L: FloatArray, p_B_target: FloatArray, q0: FloatArray
    ) -> IkResult:
        """Joint angles placing p_L (m, in L) at p_B_target (m, in the palm frame), near q0."""
        st = _structure(chain, self.kind)
        return _closed_form(
            st,
            p_B_target,
            p_L,
            q0,
            z_W_target=None,
            tol_m=self.tol_m,
            orientation_window_rad=math.pi,
        )
