"""Touch odometry: the object's twist from rolling fingertip contacts, integrated to a rotation.

Under rolling without slipping, the object's material velocity at each contact equals the
finger's material velocity there (FACTS, "The s1 method in MuJoCo", touch odometry)::

    v_O + omega x (p_i - p_ref) = v_i,     i = 1..k

with v_O the velocity of the object point at p_ref and omega its angular velocity, both in W.
Stacked, A x = b with A_i = [I, -[r_i]x], r_i = p_i - p_ref, x = (v_O, omega): 3k equations, six
unknowns, solved by least squares: in plain floats by splitting off the contacts' centroid
(:func:`~inhand.spatial.twist_fit.rigid_twist_floats`, a 3x3 solve) when three or more contacts
are well spread and the rank is surely 6, by numpy's minimum-norm ``lstsq`` otherwise (the same
minimiser to rounding where both apply). Three non-collinear contacts determine the twist;
two leave the rotation about the line through them unobservable (rank 5) and the minimum-norm
solution sets that spin to zero when p_ref is on that line (choose p_ref near the contacts); one
contact gives rank 3. The residual is the part of the fingertip velocities no rigid motion
explains: slip. It tracked true slip (r ~ 0.9) in the prototype, a usable slip alarm.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError
from inhand.spatial.float_rotations import (
    matmul_floats,
    nearest_rotation_floats,
    so3_exp_floats,
)
from inhand.spatial.twist_fit import rigid_twist_floats

__all__ = [
    "TouchOdometryState",
    "TwistEstimate",
    "initial_touch_odometry",
    "solve_object_twist",
    "update_touch_odometry",
    "update_touch_odometry_floats",
]

FloatArray = NDArray[np.float64]
RCOND = 1e-9
"""Singular values below RCOND x the largest count as zero (rank deficiency)."""


@dataclass(frozen=True)
class TwistEstimate:
    """A least-squares object twist.

    Attributes:
        v_W: velocity of the object point at p_ref, m/s, in W, shape (3,).
        omega_W: angular velocity, rad/s, in W, shape (3,).
        residual_rms_m_s: root-mean-square over contacts of |A_i x - v_i| (weighted mean when
            weights are given), m/s.
        rank: rank of the 3k x 6 system (6 when the twist is fully observable).
    """

    v_W: FloatArray
    omega_W: FloatArray
    residual_rms_m_s: float
    rank: int


def _points(name: str, a: ArrayLike) -> FloatArray:
    arr = np.asarray(a, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ConfigError(f"{name} must have shape (k, 3), got {arr.shape}")
    return arr


def _twist_matrix(r: FloatArray) -> FloatArray:
    """A (3k, 6) with rows [I, -[r_i]x] per contact: v_i = v_O + omega x r_i = A [v_O, omega]."""
    k = r.shape[0]
    A = np.zeros((k, 3, 6))
    A[:, 0, 0] = A[:, 1, 1] = A[:, 2, 2] = 1.0
    rx, ry, rz = r[:, 0], r[:, 1], r[:, 2]
    A[:, 0, 4], A[:, 0, 5] = rz, -ry  # -[r]x = [[0, rz, -ry], [-rz, 0, rx], [ry, -rx, 0]]
    A[:, 1, 3], A[:, 1, 5] = -rz, rx
    A[:, 2, 3], A[:, 2, 4] = ry, -rx
    return A.reshape(3 * k, 6)


def solve_object_twist(
    p_W: ArrayLike, v_W: ArrayLike, p_ref_W: ArrayLike, *, weights: ArrayLike | None = None
) -> TwistEstimate:
    """The object twist (v_O, omega) that best explains the contact velocities.

    Args:
        p_W: contact points, m, in W, shape (k, 3), k >= 1.
        v_W: fingertip material velocities at those points, m/s, in W, shape (k, 3).
        p_ref_W: reference point on the object the linear velocity refers to, m, shape (3,).
        weights: per-contact weights >= 0, shape (k,) (e.g. contact force); all 1 when None.

    Returns:
        The minimum-norm least-squares twist (numpy ``lstsq``, rcond ``RCOND``), its residual
        and the system's rank.

    Raises:
        ConfigError: inconsistent shapes, k = 0, non-finite input or bad weights.
    """
    P, V = _points("p_W", p_W), _points("v_W", v_W)
    k = P.shape[0]
    p_ref = np.asarray(p_ref_W, dtype=float).reshape(-1)
    if V.shape != P.shape or k == 0 or p_ref.shape != (3,):
        raise ConfigError(f"need p_W, v_W (k>=1, 3) alike and p_ref (3,): {P.shape} {V.shape}")
    w = np.ones(k) if weights is None else np.asarray(weights, dtype=float).reshape(-1)
    if w.shape != (k,) or np.any(w < 0.0) or not np.any(w > 0.0):
        raise ConfigError(f"weights must be k={k} values >= 0, not all zero, got {weights!r}")
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(V)) and np.all(np.isfinite(p_ref))):
        raise ConfigError("p_W, v_W and p_ref_W must be finite")
    return _twist(P, V, p_ref, w)


def _twist(P: FloatArray, V: FloatArray, p_ref: FloatArray, w: FloatArray) -> TwistEstimate:
    """:func:`solve_object_twist` on checked input (finite, shapes alike, weights >= 0)."""
    fast = rigid_twist_floats(P.tolist(), V.tolist(), p_ref.tolist(), w.tolist(), rcond=RCOND)
    if fast is None:
        return _lstsq_twist(P, V, p_ref, w)
    v_O, omega, rms = fast
    return TwistEstimate(v_W=np.array(v_O), omega_W=np.array(omega), residual_rms_m_s=rms, rank=6)


def _lstsq_twist(P: FloatArray, V: FloatArray, p_ref: FloatArray, w: FloatArray) -> TwistEstimate:
    """The twist by numpy's minimum-norm ``lstsq`` of the stacked 3k x 6 system (any rank)."""
    k = P.shape[0]
    A = _twist_matrix(P - p_ref)
    b = V.reshape(-1)
    sw = np.repeat(np.sqrt(w), 3)
    x, _, rank, _ = np.linalg.lstsq(A * sw[:, None], b * sw, rcond=RCOND)
    res = (A @ x - b).reshape(k, 3)
    rms = float(np.sqrt(np.sum(w * np.sum(res**2, axis=1)) / np.sum(w)))
    return TwistEstimate(
        v_W=x[:3].copy(), omega_W=x[3:].copy(), residual_rms_m_s=rms, rank=int(rank)
    )


@dataclass(frozen=True)
class TouchOdometryState:
    """Integrated touch odometry.

    Attributes:
        R_WO: object rotation since the start, in W (R_WO = I at start), 3x3.
        slip_m: integral of the residual over time, m (a slip alarm).
        n_contacts: number of valid contacts at the last update.
        residual_rms_m_s: residual of the last solve, m/s (0 when not solved).
        t: time integrated, s.
        updated: whether the last update changed R_WO (False with fewer than 2 contacts).
        rank: rank of the last solve (0 when not solved).
        omega_W: angular velocity of the last solve, rad/s, in W (zero when not solved).
    """

    R_WO: FloatArray = field(default_factory=lambda: np.eye(3))
    slip_m: float = 0.0
    n_contacts: int = 0
    residual_rms_m_s: float = 0.0
    t: float = 0.0
    updated: bool = False
    rank: int = 0
    omega_W: FloatArray = field(default_factory=lambda: np.zeros(3))


def initial_touch_odometry() -> TouchOdometryState:
    """The state at the start: no rotation, no slip, t = 0."""
    return TouchOdometryState()


def update_touch_odometry(
    state: TouchOdometryState,
    p_W: ArrayLike,
    v_W: ArrayLike,
    p_ref_W: ArrayLike,
    dt: float,
    *,
    weights: ArrayLike | None = None,
) -> TouchOdometryState:
    """One odometry step: solve the twist, then R_WO <- exp([omega dt]x) R_WO (pure).

    Contacts whose point or velocity is not finite are dropped. With fewer than two valid
    contacts the rotation is not updated (``updated=False``) and no slip is added; time still
    advances. With two or more, slip_m grows by residual_rms_m_s * dt. R_WO is brought back to
    the nearest rotation after each step (one Newton polar step, so rounding does not drift).

    Args:
        state: the previous state.
        p_W: contact points, m, in W, shape (k, 3) (k may be 0).
        v_W: fingertip material velocities at them, m/s, in W, shape (k, 3).
        p_ref_W: reference point, m, in W (e.g. the rotation centre or the contacts' centroid).
        dt: time step, s, > 0.
        weights: optional per-contact weights, shape (k,).

    Raises:
        ConfigError: dt <= 0 or inconsistent shapes.
    """
    _check_dt(dt)
    P, V = _points("p_W", np.reshape(p_W, (-1, 3))), _points("v_W", np.reshape(v_W, (-1, 3)))
    if P.shape != V.shape:
        raise ConfigError(f"p_W and v_W must have the same shape, got {P.shape} and {V.shape}")
    ok = np.all(np.isfinite(P), axis=1) & np.all(np.isfinite(V), axis=1)
    w = None if weights is None else np.asarray(weights, dtype=float).reshape(-1)
    if w is not None:
        ok &= np.isfinite(w) & (w > 0.0)
    n = int(np.count_nonzero(ok))
    if n < 2:
        return _not_updated(state, n, dt)
    return _advance(
        state, P[ok].tolist(), V[ok].tolist(), _ref(p_ref_W), None if w is None else w[ok], dt
    )


def update_touch_odometry_floats(
    state: TouchOdometryState,
    p_W: Sequence[Sequence[float]],
    v_W: Sequence[Sequence[float]],
    p_ref_W: ArrayLike,
    dt: float,
) -> TouchOdometryState:
    """:func:`update_touch_odometry` (unweighted) on contacts given as float triples.

    The per-tick form of the same step and the same numbers, without the array checks: ``p_W``
    and ``v_W`` are k points (m) and velocities (m/s) in W as (x, y, z) float triples.

    Raises:
        ConfigError: dt <= 0, p_W and v_W of different lengths, or an entry not a triple.
    """
    _check_dt(dt)
    if len(p_W) != len(v_W):
        raise ConfigError(f"p_W and v_W must be as long, got {len(p_W)} and {len(v_W)}")
    P, V = [], []
    try:
        for p, v in zip(p_W, v_W, strict=True):
            (px, py, pz), (vx, vy, vz) = p, v
            # a finite sum has finite terms; an infinite one may be an overflow: check each
            if math.isfinite(px + py + pz + vx + vy + vz) or all(
                map(math.isfinite, (px, py, pz, vx, vy, vz))
            ):
                P.append(p)
                V.append(v)
    except (TypeError, ValueError):
        raise ConfigError("p_W and v_W must be sequences of (x, y, z) floats") from None
    if len(P) < 2:
        return _not_updated(state, len(P), dt)
    return _advance(state, P, V, _ref(p_ref_W), None, dt)


def _check_dt(dt: float) -> None:
    try:
        good = math.isfinite(dt) and dt > 0.0
    except TypeError:
        good = False
    if not good:
        raise ConfigError(f"dt must be finite and > 0 s, got {dt!r}")


def _ref(p_ref_W: ArrayLike) -> list[float]:
    """The reference point as three finite floats."""
    if isinstance(p_ref_W, np.ndarray) and p_ref_W.shape == (3,):
        p: list[float] = p_ref_W.tolist()
    else:
        p = np.asarray(p_ref_W, dtype=float).reshape(-1).tolist()
    if len(p) != 3 or not all(map(math.isfinite, p)):
        raise ConfigError(f"p_ref_W must be a finite 3-vector, got {p_ref_W!r}")
    return p


def _not_updated(state: TouchOdometryState, n: int, dt: float) -> TouchOdometryState:
    """Fewer than two contacts: the rotation and slip stay, time advances."""
    return TouchOdometryState(
        R_WO=state.R_WO.copy(), slip_m=state.slip_m, n_contacts=n, t=state.t + dt
    )


def _advance(
    state: TouchOdometryState,
    P: Sequence[Sequence[float]],
    V: Sequence[Sequence[float]],
    p_ref: list[float],
    w: FloatArray | None,
    dt: float,
) -> TouchOdometryState:
    """The step on k >= 2 finite contacts (weights > 0 or None)."""
    n = len(P)
    fast = rigid_twist_floats(P, V, p_ref, None if w is None else w.tolist(), rcond=RCOND)
    if fast is not None:
        _, (wx, wy, wz), rms = fast
        rank = 6
    else:
        tw = _lstsq_twist(np.array(P), np.array(V), np.array(p_ref),
                          np.ones(n) if w is None else w)  # fmt: skip
        (wx, wy, wz), rms, rank = tw.omega_W.tolist(), tw.residual_rms_m_s, tw.rank
    turn = so3_exp_floats(wx * dt, wy * dt, wz * dt)
    R = nearest_rotation_floats(matmul_floats(turn, state.R_WO.tolist()))
    return TouchOdometryState(
        R_WO=np.array(R),
        slip_m=state.slip_m + rms * dt,
        n_contacts=n,
        residual_rms_m_s=rms,
        t=state.t + dt,
        updated=True,
        rank=rank,
        omega_W=np.array((wx, wy, wz)),
    )
